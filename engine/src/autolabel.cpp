// Inside/outside labelling of the Delaunay tetrahedra (autolabel.hpp):
// balls -> constraints (ball intersections, pole pairs) -> greedy signed
// union-find on the strong ones -> signed-Laplacian vote on the clusters it
// left apart -> confidence, seeds, island filter.
//
// Speed: every pass reads the tetrahedra in order, and the random accesses
// (to neighbours and vertices) are what costs at 1M points. Hence: a point's
// pole-search state in one cache line, the balls in 32 bytes, the ball
// intersections kept per (tetrahedron, face) slot with no (u, v) arrays,
// fused passes (balls with the farthest centres, ball intersections with
// the opposite poles), and a sort-free greedy pass for the strongest
// constraints. Results do not depend on the thread count: the parallel
// passes write only their own slots, or keep per-thread farthest centres
// merged by an order-free rule (largest distance, then smallest index), or
// unite ranges of tetrahedra where only the partition matters, or gather
// per range what a pass in constraint order then adds up.
#include "lexfilter/autolabel.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "lexfilter/errors.hpp"
#include "lexfilter/threads.hpp"
#include "noise_labels.hpp"
#include "parallel.hpp"

namespace lexfilter {

namespace {

using Clock = std::chrono::steady_clock;

struct Timer {
  std::vector<std::pair<std::string, double>>& out;
  Clock::time_point t0 = Clock::now();
  void lap(const char* name) {
    const auto now = Clock::now();
    out.emplace_back(name, std::chrono::duration<double>(now - t0).count());
    t0 = now;
  }
};

inline void sub(const double* a, const double* b, double* out) {
  out[0] = a[0] - b[0];
  out[1] = a[1] - b[1];
  out[2] = a[2] - b[2];
}
inline void cross(const double* u, const double* v, double* out) {
  out[0] = u[1] * v[2] - u[2] * v[1];
  out[1] = u[2] * v[0] - u[0] * v[2];
  out[2] = u[0] * v[1] - u[1] * v[0];
}
inline double dot(const double* u, const double* v) {
  return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
}

// The passes read the tetrahedra in order but their vertices' and
// neighbours' data at random: asking for those a few tetrahedra ahead lets
// the memory fetch them in parallel (results do not change).
constexpr std::size_t kAhead = 16;
inline void prefetch(const void* address) {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(address);
#else
  (void)address;
#endif
}

// A circumscribed ball: one 32-byte read for a neighbour.
struct alignas(32) Ball {
  double centre[3];
  double radius;  // +inf when the tetrahedron is flat
};

// Circumcentre and radius of tetrahedron abcd; radius +inf when it is flat
// (|det| below 1e-12 of its scale cubed: such balls carry no information).
void circumsphere(const double* a, const double* b, const double* c, const double* d,
                  Ball* ball) {
  double u[3], v[3], w[3], vw[3], wu[3], uv[3];
  sub(b, a, u);
  sub(c, a, v);
  sub(d, a, w);
  cross(v, w, vw);
  cross(w, u, wu);
  cross(u, v, uv);
  const double det = dot(u, vw);
  double scale = 0.0;
  for (int k = 0; k < 3; ++k)
    scale = std::max({scale, std::abs(u[k]), std::abs(v[k]), std::abs(w[k])});
  if (!(std::abs(det) > 1e-12 * scale * scale * scale)) {
    ball->centre[0] = a[0];
    ball->centre[1] = a[1];
    ball->centre[2] = a[2];
    ball->radius = std::numeric_limits<double>::infinity();
    return;
  }
  const double uu = dot(u, u), vv = dot(v, v), ww = dot(w, w);
  double off[3];
  for (int k = 0; k < 3; ++k) off[k] = (uu * vw[k] + vv * wu[k] + ww * uv[k]) / (2.0 * det);
  for (int k = 0; k < 3; ++k) ball->centre[k] = a[k] + off[k];
  ball->radius = std::sqrt(dot(off, off));
}

// Unit normal of hull triangle k of tetrahedron q (the face opposite q[k]),
// pointing away from q[k]; its corners in abc.
void hull_normal(const double* points, const Index* q, int k, Index* abc, double* nrm) {
  abc[0] = q[(k + 1) & 3];
  abc[1] = q[(k + 2) & 3];
  abc[2] = q[(k + 3) & 3];
  const double* pa = points + 3 * std::size_t(abc[0]);
  double e1[3], e2[3], off[3];
  sub(points + 3 * std::size_t(abc[1]), pa, e1);
  sub(points + 3 * std::size_t(abc[2]), pa, e2);
  cross(e1, e2, nrm);
  const double len = std::sqrt(dot(nrm, nrm));
  if (len > 0)
    for (int m = 0; m < 3; ++m) nrm[m] /= len;
  sub(points + 3 * std::size_t(q[k]), pa, off);
  if (dot(off, nrm) > 0)
    for (int m = 0; m < 3; ++m) nrm[m] = -nrm[m];
}

// Union-find with the parity of each element relative to its root, one
// 32-bit word per element, so that a find touches one array: parent << 1 |
// parity, or for a root kRoot - its rank. Which element is a root does not
// matter to the labelling: a cluster's parities relative to another root
// are all flipped, and so is its unknown in the vote (exactly: a sign
// change), so the labels and confidences are the same.
class ParityDisjointSets {
 public:
  static constexpr std::uint32_t kRoot = 0xFFFFFFFFu;
  static constexpr std::uint32_t kRootMin = kRoot - 63;  // ranks stay below log2(n) + 1
  static constexpr std::size_t kMaxSize = (std::size_t(kRootMin) >> 1);

  explicit ParityDisjointSets(std::size_t n) : word_(n, kRoot) {}
  // root of x and x's parity relative to it (path compression)
  std::pair<Index, std::uint8_t> find(Index x) {
    std::uint32_t r = std::uint32_t(x), p = 0;
    for (std::uint32_t w = word_[r]; w < kRootMin; w = word_[r]) {
      p ^= w & 1u;
      r = w >> 1;
    }
    // second walk: point every node at the root with its own parity
    std::uint32_t acc = p, q = std::uint32_t(x);
    for (std::uint32_t w = word_[q]; w < kRootMin && (w >> 1) != r; w = word_[q]) {
      word_[q] = (r << 1) | acc;
      acc ^= w & 1u;
      q = w >> 1;
    }
    return {Index(r), std::uint8_t(p)};
  }
  void prefetch(Index x) const { lexfilter::prefetch(&word_[x]); }
  void prefetch_parent(Index x) const {
    if (word_[x] < kRootMin) lexfilter::prefetch(&word_[word_[x] >> 1]);
  }
  // Adds "parity(u) xor parity(v) == s"; false when it contradicts what is known.
  bool unite(Index u, Index v, std::uint8_t s, bool* contradiction) {
    auto [ru, pu] = find(u);
    auto [rv, pv] = find(v);
    if (ru == rv) {
      *contradiction = (pu ^ pv) != s;
      return false;
    }
    *contradiction = false;
    // the larger rank is the smaller word
    if (word_[ru] > word_[rv]) std::swap(ru, rv);
    if (word_[ru] == word_[rv]) --word_[ru];
    word_[rv] = (std::uint32_t(ru) << 1) | std::uint32_t(pu ^ pv ^ s);
    return true;
  }

 private:
  std::vector<std::uint32_t> word_;
};

// Union-find by size: a root holds minus its set's size, so the islands'
// sizes come with the sets.
class SizedDisjointSets {
 public:
  explicit SizedDisjointSets(std::size_t n) : parent_(n, -1) {}
  Index find(Index x) {
    Index r = x;
    while (parent_[r] >= 0) r = parent_[r];
    while (parent_[x] >= 0 && parent_[x] != r) {
      const Index next = parent_[x];
      parent_[x] = r;
      x = next;
    }
    return r;
  }
  void unite(Index a, Index b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (parent_[a] > parent_[b]) std::swap(a, b);  // a: the larger set
    parent_[a] += parent_[b];
    parent_[b] = a;
  }
  // the root of x, without compressing its path (concurrent calls are safe)
  Index root(Index x) const {
    while (parent_[x] >= 0) x = parent_[x];
    return x;
  }
  bool is_root(Index x) const { return parent_[x] < 0; }
  void prefetch(Index x) const { lexfilter::prefetch(&parent_[x]); }
  void prefetch_parent(Index x) const {
    if (parent_[x] >= 0) lexfilter::prefetch(&parent_[parent_[x]]);
  }
  std::int64_t size_of_root(Index r) const { return -std::int64_t(parent_[r]); }

 private:
  std::vector<Index> parent_;
};

// What the pole search needs of a point, in one cache line: its coordinates
// (also read by the balls), the direction its poles are searched in, p+.
struct alignas(64) PointState {
  double p[3];
  double dir[3];
  Index plus = -1;          // p+ (the infinite vertex on the hull), -1: none
  std::uint8_t on_hull = 0;
  std::uint8_t hinted = 0;  // a normal gives dir before p+ is known
};

// The farthest centre found so far for a point. Kept by an order-free rule
// (largest squared distance, then smallest tetrahedron) so that per-thread
// results merge into what one pass in tetrahedron order finds: its first
// maximum.
struct Farthest {
  double d2 = -1.0;
  Index tet = -1;
};
inline void keep_farthest(Farthest& f, double d2, Index tet) {
  if (d2 > f.d2 || (d2 == f.d2 && tet < f.tet)) {
    f.d2 = d2;
    f.tet = tet;
  }
}

using detail::for_each_range;

// The farthest centres of every point over all ranges, into the first.
void merge_farthest(std::vector<std::vector<Farthest>>& per_range) {
  std::vector<Farthest>& all = per_range[0];
  for (std::size_t r = 1; r < per_range.size(); ++r)
    for (std::size_t p = 0; p < all.size(); ++p)
      keep_farthest(all[p], per_range[r][p].d2, per_range[r][p].tet);
}

void check_triangulation(const Index* tets, const Index* nbrs, std::size_t n, std::size_t t) {
  for (std::size_t i = 0; i < 4 * t; ++i) {
    if (tets[i] < 0 || std::size_t(tets[i]) >= n)
      throw InvalidInputError("`tetrahedra` has vertex " + std::to_string(tets[i]) +
                              " outside [0, " + std::to_string(n) + ")");
    if (nbrs[i] < -1 || (nbrs[i] >= 0 && std::size_t(nbrs[i]) >= t))
      throw InvalidInputError("`neighbors` has tetrahedron " + std::to_string(nbrs[i]) +
                              " outside [-1, " + std::to_string(t) + ")");
  }
}

}  // namespace

AutoLabels auto_label(const double* points, std::size_t n, const Index* tets,
                      const Index* nbrs, std::size_t t, const AutoLabelOptions& opt) {
  if (t == 0) throw InvalidInputError("the triangulation has no tetrahedra");
  if (t >= std::min(std::size_t(std::numeric_limits<Index>::max()) - 1,
                    ParityDisjointSets::kMaxSize - 1))
    throw InvalidInputError("too many tetrahedra for int32 indices");
  if (!(opt.tau > 0.0 && opt.tau < 1.0))
    throw InvalidInputError("`tau` must lie in (0, 1), got " + std::to_string(opt.tau));
  check_triangulation(tets, nbrs, n, t);
  AutoLabels out;
  Timer timer{out.timings};
  const int threads = stage_threads(opt.threads, t);
  const Index inf = Index(t);
  const bool poles = opt.pole_weight > 0;

  // 1. the hull: its points (their p+ is the outside) and the sum of the
  // outward normals of the hull triangles at each, in triangle order
  std::vector<PointState> state(n);
  std::vector<std::uint8_t> on_hull(n, 0);
  for (std::size_t p = 0; p < n; ++p)
    for (int m = 0; m < 3; ++m) {
      state[p].p[m] = points[3 * p + m];
      state[p].dir[m] = 0.0;
    }
  for (std::size_t i = 0; i < t; ++i)
    for (int k = 0; k < 4; ++k) {
      if (nbrs[4 * i + k] >= 0) continue;
      Index abc[3];
      double nrm[3];
      hull_normal(points, tets + 4 * i, k, abc, nrm);
      for (Index p : abc) {
        on_hull[p] = 1;
        state[p].on_hull = 1;
        state[p].plus = inf;
        for (int m = 0; m < 3; ++m) state[p].dir[m] += nrm[m];
      }
    }
  if (poles && opt.normals != nullptr)
    for (std::size_t p = 0; p < n; ++p) {
      const double* nn = opt.normals + 3 * p;
      const double len2 = dot(nn, nn);
      if (state[p].on_hull || !(std::isfinite(len2) && len2 > 0)) continue;
      state[p].hinted = 1;  // the farthest centre along +normal is p+
      for (int m = 0; m < 3; ++m) state[p].dir[m] = nn[m];
    }
  timer.lap("hull");

  // 2. circumscribed balls, and Power Crust's p+ of the points off the hull:
  // the farthest incident circumcentre (along the normal when one is given)
  std::vector<Ball> balls(t);
  const int ranges = threads > 1 ? threads : 1;
  std::vector<std::vector<Farthest>> farthest(std::size_t(poles ? ranges : 0),
                                              std::vector<Farthest>(n));
  for_each_range(ranges, t, [&](std::size_t r, std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i) {
      if (i + kAhead < last)
        for (int k = 0; k < 4; ++k) {
          const Index p = tets[4 * (i + kAhead) + k];
          prefetch(&state[p]);
          if (poles) prefetch(&farthest[r][p]);
        }
      const Index* q = tets + 4 * i;
      const PointState* s[4] = {&state[q[0]], &state[q[1]], &state[q[2]], &state[q[3]]};
      Ball& b = balls[i];
      circumsphere(s[0]->p, s[1]->p, s[2]->p, s[3]->p, &b);
      if (!poles || !std::isfinite(b.radius)) continue;
      for (int k = 0; k < 4; ++k) {
        if (s[k]->on_hull) continue;
        double e[3];
        sub(b.centre, s[k]->p, e);
        if (s[k]->hinted && dot(e, s[k]->dir) <= 0) continue;
        keep_farthest(farthest[r][q[k]], dot(e, e), Index(i));
      }
    }
  });
  if (poles) {
    merge_farthest(farthest);
    for (std::size_t p = 0; p < n; ++p) {
      if (p + kAhead < n && farthest[0][p + kAhead].tet >= 0)
        prefetch(&balls[farthest[0][p + kAhead].tet]);
      PointState& sp = state[p];
      if (sp.on_hull) continue;
      sp.plus = farthest[0][p].tet;
      if (!sp.hinted && sp.plus >= 0) sub(balls[sp.plus].centre, sp.p, sp.dir);
    }
    for (auto& f : farthest) std::fill(f.begin(), f.end(), Farthest{});
  }
  timer.lap("balls_and_plus_poles");

  // 3. one constraint per triangle, kept in its slot 4 i + k of the
  // tetrahedron i with the smaller index (or on the hull): the angle at
  // which the balls meet. With it, p-: the farthest incident centre on the
  // other side of p+
  std::vector<float> face_w(4 * t, 0.0f);
  for_each_range(ranges, t, [&](std::size_t r, std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i) {
      if (i + kAhead < last)
        for (int k = 0; k < 4; ++k) {
          const Index j = nbrs[4 * (i + kAhead) + k];
          if (j > Index(i + kAhead)) prefetch(&balls[j]);
          if (!poles) continue;
          const Index p = tets[4 * (i + kAhead) + k];
          prefetch(&state[p]);
          prefetch(&farthest[r][p]);
        }
      const Ball& bi = balls[i];
      const double ri = bi.radius;
      for (int k = 0; k < 4; ++k) {
        const Index j = nbrs[4 * i + k];
        if (j >= 0 && std::size_t(j) < i) continue;  // listed from the smaller one
        float w = 0.0f;
        if (j >= 0) {
          const Ball& bj = balls[j];
          const double rj = bj.radius;
          if (std::isfinite(ri) && std::isfinite(rj)) {
            double d[3];
            sub(bi.centre, bj.centre, d);
            const double c = (ri * ri + rj * rj - dot(d, d)) / (2.0 * ri * rj);
            w = float(std::clamp(c, -1.0, 1.0));
          }
        } else if (std::isfinite(ri)) {
          // hull triangle: the ball against the outside half-space
          Index abc[3];
          double nrm[3], off[3];
          hull_normal(points, tets + 4 * i, k, abc, nrm);
          sub(bi.centre, points + 3 * std::size_t(abc[0]), off);
          w = float(std::clamp(dot(off, nrm) / ri, -1.0, 1.0));
        }
        face_w[4 * i + k] = w;
      }
      if (!poles || !std::isfinite(ri)) continue;
      const Index* q = tets + 4 * i;
      for (int k = 0; k < 4; ++k) {
        const PointState& sp = state[q[k]];
        if (sp.plus < 0) continue;
        double e[3];
        sub(bi.centre, sp.p, e);
        if (dot(e, sp.dir) >= 0) continue;
        keep_farthest(farthest[r][q[k]], dot(e, e), Index(i));
      }
    }
  });
  // the pole pairs, "opposite" constraints after the triangles, in point order
  std::vector<Index> pole_u, pole_v;
  const float pole_w = -float(opt.pole_weight);
  if (poles) {
    merge_farthest(farthest);
    for (std::size_t p = 0; p < n; ++p) {
      const Index plus = state[p].plus, minus = farthest[0][p].tet;
      if (plus >= 0 && minus >= 0 && plus != minus) {
        pole_u.push_back(std::min(plus, minus));
        pole_v.push_back(std::max(plus, minus));
      }
    }
    out.pole_pairs = std::int64_t(pole_u.size());
  }
  std::vector<std::vector<Farthest>>().swap(farthest);
  std::vector<PointState>().swap(state);
  std::vector<Ball>().swap(balls);
  timer.lap("faces_and_minus_poles");

  // The constraints in order are the triangles by slot, then the pole
  // pairs. f(u, v, w) for the triangles of tetrahedra [first, last) in slot
  // order (v = inf across the hull); ahead(v) is called for the v of the
  // triangles kAhead tetrahedra later, to prefetch what f will read of it.
  // The passes run it on ranges of tetrahedra in parallel.
  auto for_each_face_in = [&](std::size_t first, std::size_t last, auto&& f, auto&& ahead) {
    for (std::size_t i = first; i < last; ++i) {
      if (i + kAhead < last)
        for (int k = 0; k < 4; ++k) {
          const Index j = nbrs[4 * (i + kAhead) + k];
          if (j > Index(i + kAhead)) ahead(j);
        }
      for (int k = 0; k < 4; ++k) {
        const Index j = nbrs[4 * i + k];
        if (j >= 0 && std::size_t(j) < i) continue;  // listed from the smaller one
        f(Index(i), j < 0 ? inf : j, face_w[4 * i + k]);
      }
    }
  };

  // 4. greedy pass on the strong constraints, strongest first: buckets of
  // |w| (2^16 over [tau, 1], ties within a bucket in constraint order) into
  // the signed union-find. The order matters only where a constraint
  // contradicts stronger ones. So the strong constraints go by levels of
  // strength, strongest first, each united in constraint order, unsorted:
  // when a level contradicts neither itself nor the stronger ones, it is
  // consistent with them, which any order would have found, and it leaves
  // the same clusters and relative parities. A level that does contradict is
  // undone (a copy of the union-find taken before it), and it and all the
  // weaker ones are sorted (a counting sort on the bucket) and taken one by one.
  // The first level is united while the constraints are read; when it
  // contradicts itself, everything is read again and sorted.
  constexpr int kBuckets = 1 << 16;
  constexpr double kLevels[] = {0.99, 0.95, 0.9, 0.85};  // lower bounds, strongest first
  const double tau = opt.tau;
  const double to_bucket = (kBuckets - 1) / (1.0 - tau);
  auto bucket_of = [&](float w) {
    const double a = std::abs(double(w));
    return a < tau ? -1 : std::min(kBuckets - 1, int((a - tau) * to_bucket));
  };
  auto first_bucket_at = [&](double strength) {  // of the buckets of |w| >~ strength
    return std::min(kBuckets - 1, int((std::max(tau, strength) - tau) * to_bucket));
  };
  struct Strong {
    Index u, v;
    std::uint8_t opposite;
    std::uint16_t bucket;
  };
  ParityDisjointSets sets(t + 1);
  // the strong constraints of the buckets below `top` in constraint order;
  // the others are united as they come while they are consistent: on the
  // threads, ranges of tetrahedra at once, then the triangles between the
  // ranges and the pole pairs (a consistent set of constraints leaves the
  // same clusters and relative parities in any order, and an inconsistent
  // one shows a contradiction in any order)
  std::vector<Strong> pending;
  bool consistent = true;
  auto collect = [&](int top) {
    // reserved (address space only, no pages touched), the first range's
    // for them all: the others are appended to it
    std::vector<std::vector<Strong>> pending_in(static_cast<std::size_t>(ranges));
    for (std::size_t r = 0; r < pending_in.size(); ++r)
      pending_in[r].reserve(r == 0 ? 2 * t + pole_u.size() + 8 : 2 * (t / pending_in.size()) + 8);
    std::vector<char> consistent_in(static_cast<std::size_t>(ranges), 1);
    auto unite = [&](const Strong& c, char& ok) {
      if (!ok) return;
      bool contradiction = false;
      sets.unite(c.u, c.v, c.opposite, &contradiction);
      ok = !contradiction;
    };
    char across_ok = 1;
    detail::unite_in_ranges<Strong>(ranges, t, [&](std::size_t r, std::size_t first,
                                                  std::size_t last, std::vector<Strong>& across) {
      std::vector<Strong>& mine = pending_in[r];
      for_each_face_in(first, last, [&](Index u, Index v, float w) {
        const int b = bucket_of(w);
        if (b < 0) return;
        const Strong c{u, v, std::uint8_t(w < 0), std::uint16_t(b)};
        if (b < top) mine.push_back(c);
        else if (std::size_t(v) < last) unite(c, consistent_in[r]);
        else across.push_back(c);
      }, [&](Index v) { sets.prefetch(v); });
    }, [&](const Strong& c) { unite(c, across_ok); });
    pending = std::move(pending_in[0]);
    for (std::size_t r = 1; r < pending_in.size(); ++r) {
      pending.insert(pending.end(), pending_in[r].begin(), pending_in[r].end());
      std::vector<Strong>().swap(pending_in[r]);
    }
    consistent = across_ok != 0;
    for (char ok : consistent_in) consistent = consistent && ok;
    char poles_ok = consistent;
    const int pole_bucket = bucket_of(pole_w);
    for (std::size_t e = 0; e < pole_u.size() && pole_bucket >= 0; ++e) {
      const Strong c{pole_u[e], pole_v[e], std::uint8_t(pole_w < 0), std::uint16_t(pole_bucket)};
      if (pole_bucket < top) pending.push_back(c);
      else unite(c, poles_ok);
    }
    consistent = poles_ok != 0;
  };
  collect(first_bucket_at(kLevels[0]));
  if (!consistent) {
    sets = ParityDisjointSets(t + 1);
    collect(kBuckets);
  } else {
    for (std::size_t level = 1; level < std::size(kLevels); ++level) {
      const int from = first_bucket_at(kLevels[level]);
      ParityDisjointSets before = sets;
      bool level_consistent = true;
      for (std::size_t e = 0; e < pending.size() && level_consistent; ++e) {
        if (e + kAhead < pending.size()) {
          sets.prefetch(pending[e + kAhead].u);
          sets.prefetch(pending[e + kAhead].v);
        }
        const Strong& c = pending[e];
        if (c.bucket < from) continue;
        bool contradiction = false;
        sets.unite(c.u, c.v, c.opposite, &contradiction);
        level_consistent = !contradiction;
      }
      if (!level_consistent) {
        sets = std::move(before);
        break;
      }
      pending.erase(std::remove_if(pending.begin(), pending.end(),
                                   [&](const Strong& c) { return c.bucket >= from; }),
                    pending.end());
      if (from == 0) break;
    }
  }
  {
    // strongest bucket first, ties in constraint order: a counting sort on
    // the bucket (stable), the records themselves moved so that the pass
    // below reads them in order
    std::vector<std::size_t> start(kBuckets + 1, 0);
    for (const Strong& c : pending) ++start[std::size_t(kBuckets - 1 - c.bucket) + 1];
    for (std::size_t b = 0; b < std::size_t(kBuckets); ++b) start[b + 1] += start[b];
    std::vector<Strong> sorted(pending.size());
    for (const Strong& c : pending) sorted[start[std::size_t(kBuckets - 1 - c.bucket)]++] = c;
    std::vector<Strong>().swap(pending);
    for (std::size_t e = 0; e < sorted.size(); ++e) {
      if (e + kAhead < sorted.size()) {
        sets.prefetch(sorted[e + kAhead].u);
        sets.prefetch(sorted[e + kAhead].v);
      }
      const Strong& c = sorted[e];
      bool contradiction = false;
      sets.unite(c.u, c.v, c.opposite, &contradiction);
      out.conflicts += contradiction;
    }
  }
  timer.lap("greedy");
  // each tetrahedron's cluster and parity in one word: (unknown + 1) << 1 |
  // parity, unknown + 1 == 0 for the outside's cluster; the other clusters
  // are numbered in the order of their first tetrahedron
  const auto [outside_root, outside_parity] = sets.find(inf);
  const double outside_x = outside_parity ? 1.0 : -1.0;  // the infinite vertex's value is -1
  std::vector<std::uint32_t> code(t + 1);
  Index m = 0;
  {
    std::vector<Index> unknown(t + 1, -1);  // by root
    for (std::size_t x = 0; x <= t; ++x) {
      if (x + kAhead <= t) sets.prefetch_parent(Index(x + kAhead));
      const auto [r, parity] = sets.find(Index(x));
      std::uint32_t cluster = 0;
      if (r != outside_root) {
        if (unknown[r] < 0) unknown[r] = m++;
        cluster = std::uint32_t(unknown[r]) + 1;
      }
      code[x] = (cluster << 1) | parity;
    }
  }
  sets = ParityDisjointSets(0);
  timer.lap("clusters");

  // 5. the vote: one unknown per cluster other than the outside's; value
  // of a tetrahedron = x[cluster] * (+1 or -1 by its parity); inside +1
  out.clusters_voted = m;
  std::vector<double> x(std::size_t(m), 0.0);
  if (m > 0) {
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(3 * std::size_t(m) + 16);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m);
    std::vector<double> diag(std::size_t(m), 0.0);
    // the constraints between clusters (most join tetrahedra of one
    // cluster) found on the threads, over ranges of the tetrahedra and of
    // the pole pairs, then added up in constraint order: the same sums
    struct Between {
      Index ku, kv;
      float w;
      bool flip;  // sigma == -1
    };
    auto between = [&](Index u, Index v, float w, std::vector<Between>& list) {
      const std::uint32_t cu = code[u], cv = code[v];
      if ((cu >> 1) == (cv >> 1) || w == 0.0f) return;
      list.push_back({Index(cu >> 1) - 1, Index(cv >> 1) - 1, w,
                      (w < 0) != (((cu ^ cv) & 1u) != 0)});
    };
    std::vector<std::vector<Between>> lists(2 * static_cast<std::size_t>(ranges));
    for_each_range(ranges, t, [&](std::size_t r, std::size_t first, std::size_t last) {
      for_each_face_in(first, last, [&](Index u, Index v, float w) { between(u, v, w, lists[r]); },
                       [&](Index v) { prefetch(&code[v]); });
    });
    for_each_range(ranges, pole_u.size(), [&](std::size_t r, std::size_t first, std::size_t last) {
      for (std::size_t e = first; e < last; ++e) {
        if (e + kAhead < last) {
          prefetch(&code[pole_u[e + kAhead]]);
          prefetch(&code[pole_v[e + kAhead]]);
        }
        between(pole_u[e], pole_v[e], pole_w, lists[std::size_t(ranges) + r]);
      }
    });
    for (auto& list : lists) {
      for (const Between& c : list) {
        const double a = std::abs(double(c.w));
        const double sigma = c.flip ? -1.0 : 1.0;
        const Index ku = c.ku, kv = c.kv;
        // a (x_u - sigma x_v)^2, x of the outside cluster fixed
        if (ku < 0) {
          diag[kv] += a;
          rhs[kv] += a * sigma * outside_x;
        } else if (kv < 0) {
          diag[ku] += a;
          rhs[ku] += a * sigma * outside_x;
        } else {
          diag[ku] += a;
          diag[kv] += a;
          entries.emplace_back(ku, kv, -a * sigma);
          entries.emplace_back(kv, ku, -a * sigma);
        }
      }
      std::vector<Between>().swap(list);
    }
    // a cluster with no constraint at all: x = 0 (no information)
    for (Index k = 0; k < m; ++k) entries.emplace_back(k, k, diag[k] * (1 + 1e-9) + 1e-12);
    Eigen::SparseMatrix<double> matrix(m, m);
    matrix.setFromTriplets(entries.begin(), entries.end());
    std::vector<Eigen::Triplet<double>>().swap(entries);
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
    cg.setMaxIterations(opt.max_iterations);
    cg.setTolerance(opt.tolerance);
    cg.compute(matrix);
    const Eigen::VectorXd solution = cg.solve(rhs);
    out.vote_iterations = int(cg.iterations());
    for (Index k = 0; k < m; ++k) x[k] = std::isfinite(solution[k]) ? solution[k] : 0.0;
  }
  timer.lap("vote");

  // 6. labels, confidence, seeds
  out.labels.assign(t + 1, 0);
  out.confidence.assign(t + 1, 0.0f);
  out.seed.assign(t + 1, 0);
  detail::for_each_index(threads, t + 1, [&](std::size_t i) {
    const std::uint32_t c = code[i];
    const double sign = (c & 1u) ? -1.0 : 1.0;
    const double value = (c >> 1) == 0 ? outside_x * sign : x[(c >> 1) - 1] * sign;
    out.labels[i] = value > 0 ? 1 : 0;
    out.confidence[i] = float(std::min(1.0, std::abs(value)));
    out.seed[i] = out.confidence[i] >= opt.min_confidence;
  });
  std::vector<std::uint32_t>().swap(code);
  out.labels[t] = 0;
  out.confidence[t] = 1.0f;
  out.seed[t] = 1;
  // islands: connected sets of seeds with one label (through triangles)
  {
    std::vector<std::uint8_t> kind(t + 1);  // 0: no seed, 1 + label
    for (std::size_t i = 0; i <= t; ++i) kind[i] = out.seed[i] ? 1 + out.labels[i] : 0;
    // (which tetrahedron is an island's root does not matter: ranges of
    // tetrahedra united on the threads, then the triangles between them)
    SizedDisjointSets islands(t + 1);
    using Pair = std::pair<Index, Index>;
    detail::unite_in_ranges<Pair>(ranges, t, [&](std::size_t, std::size_t first,
                                                std::size_t last, std::vector<Pair>& across) {
      for_each_face_in(first, last, [&](Index a, Index b, float) {
        if (kind[a] == 0 || kind[a] != kind[b]) return;
        if (std::size_t(b) < last) islands.unite(a, b);
        else across.push_back({a, b});
      }, [&](Index b) {
        prefetch(&kind[b]);
        islands.prefetch(b);
      });
    }, [&](const Pair& e) { islands.unite(e.first, e.second); });
    std::int64_t largest[2] = {0, 0};
    for (std::size_t i = 0; i <= t; ++i)
      if (kind[i] != 0 && islands.is_root(Index(i)))
        largest[kind[i] - 1] = std::max(largest[kind[i] - 1], islands.size_of_root(Index(i)));
    // read-only from here: the roots looked up on the threads
    const Index outside_island = islands.root(inf);
    std::vector<std::int64_t> dropped(static_cast<std::size_t>(ranges), 0);
    for_each_range(ranges, t, [&](std::size_t r, std::size_t first, std::size_t last) {
      for (std::size_t i = first; i < last; ++i) {
        if (i + kAhead < last) islands.prefetch_parent(Index(i + kAhead));
        if (kind[i] == 0) continue;
        const Index island = islands.root(Index(i));
        if (island == outside_island) continue;
        const double sz = double(islands.size_of_root(island));
        if (sz < double(opt.min_island_tets) || sz < opt.min_island_share * largest[kind[i] - 1]) {
          out.seed[i] = 0;
          ++dropped[r];
        }
      }
    });
    for (std::int64_t d : dropped) out.island_tets_dropped += d;
  }
  // points with a seed on each side (the hull counts as an outside seed)
  {
    // bit 0: an outside seed, bit 1: an inside one, bit 2: a vertex
    std::vector<std::uint8_t> sides(std::move(on_hull));
    for (std::size_t i = 0; i < t; ++i) {
      if (i + kAhead < t)
        for (int k = 0; k < 4; ++k) prefetch(&sides[tets[4 * (i + kAhead) + k]]);
      std::uint8_t bits = 4;
      if (!out.seed[i]) ++out.uncertain;
      else if (out.labels[i]) ++out.inside_seeds, bits |= 2;
      else ++out.outside_seeds, bits |= 1;
      for (int k = 0; k < 4; ++k) sides[tets[4 * i + k]] |= bits;
    }
    std::int64_t two_sided = 0, vertices = 0;
    for (std::size_t p = 0; p < n; ++p) {
      vertices += (sides[p] & 4) != 0;
      two_sided += sides[p] == 7;
    }
    out.two_sided_share = vertices ? double(two_sided) / double(vertices) : 0.0;
  }
  timer.lap("seeds");
  // noise wider than the sampling: scale-aware seeds where these contradict
  // the enclosed big balls (noise_labels.hpp)
  const auto ball_of = [&](std::size_t i, double* centre, double* radius) {
    const Index* q = tets + 4 * i;
    Ball b;
    circumsphere(points + 3 * std::size_t(q[0]), points + 3 * std::size_t(q[1]),
                 points + 3 * std::size_t(q[2]), points + 3 * std::size_t(q[3]), &b);
    for (int k = 0; k < 3; ++k) centre[k] = b.centre[k];
    *radius = b.radius;
  };
  if (opt.noise_labels)
    detail::apply_noise_labels(points, n, tets, nbrs, t, ball_of, opt.min_confidence, threads,
                               out);
  return out;
}

}  // namespace lexfilter
