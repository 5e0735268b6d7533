// Inside/outside labelling of the Delaunay tetrahedra (autolabel.hpp):
// balls -> constraints (ball intersections, pole pairs) -> greedy signed
// union-find on the strong ones -> signed-Laplacian vote on the clusters it
// left apart -> confidence, seeds, island filter.
#include "lexfilter/autolabel.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <algorithm>
#include <iterator>
#include <chrono>
#include <cmath>
#include <cstdint>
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

// Circumcentre and radius of tetrahedron abcd; radius +inf when it is flat
// (|det| below 1e-12 of its scale cubed: such balls carry no information).
void circumsphere(const double* a, const double* b, const double* c, const double* d,
                  double* centre, double* radius) {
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
    centre[0] = a[0];
    centre[1] = a[1];
    centre[2] = a[2];
    *radius = std::numeric_limits<double>::infinity();
    return;
  }
  const double uu = dot(u, u), vv = dot(v, v), ww = dot(w, w);
  double off[3];
  for (int k = 0; k < 3; ++k) off[k] = (uu * vw[k] + vv * wu[k] + ww * uv[k]) / (2.0 * det);
  for (int k = 0; k < 3; ++k) centre[k] = a[k] + off[k];
  *radius = std::sqrt(dot(off, off));
}

// Union-find with the parity of each element relative to its root.
class ParityDisjointSets {
 public:
  explicit ParityDisjointSets(std::size_t n) : parent_(n), parity_(n, 0), rank_(n, 0) {
    for (std::size_t i = 0; i < n; ++i) parent_[i] = Index(i);
  }
  // root of x and x's parity relative to it (path compression)
  std::pair<Index, std::uint8_t> find(Index x) {
    Index r = x;
    std::uint8_t p = 0;
    while (parent_[r] != r) {
      p ^= parity_[r];
      r = parent_[r];
    }
    // second walk: point every node at the root with its own parity
    std::uint8_t acc = p;
    Index q = x;
    while (parent_[q] != q) {
      const Index next = parent_[q];
      const std::uint8_t old = parity_[q];
      parent_[q] = r;
      parity_[q] = acc;
      acc ^= old;
      q = next;
    }
    return {r, p};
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
    if (rank_[ru] < rank_[rv]) std::swap(ru, rv);
    parent_[rv] = ru;
    parity_[rv] = std::uint8_t(pu ^ pv ^ s);
    if (rank_[ru] == rank_[rv]) ++rank_[ru];
    return true;
  }

 private:
  std::vector<Index> parent_;
  std::vector<std::uint8_t> parity_;
  std::vector<std::uint8_t> rank_;
};

// Constraints: "u and v on the same side" (w > 0) or "on opposite sides"
// (w < 0), strength |w| <= 1. v == t is the infinite vertex.
struct Constraints {
  std::vector<Index> u, v;
  std::vector<float> w;
  std::size_t n_faces = 0;  // the first n_faces are triangles (dual edges), then pole pairs
  void add(Index a, Index b, float weight) {
    u.push_back(a);
    v.push_back(b);
    w.push_back(weight);
  }
  std::size_t size() const { return w.size(); }
};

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
  if (t >= std::size_t(std::numeric_limits<Index>::max()) - 1)
    throw InvalidInputError("too many tetrahedra for int32 indices");
  if (!(opt.tau > 0.0 && opt.tau < 1.0))
    throw InvalidInputError("`tau` must lie in (0, 1), got " + std::to_string(opt.tau));
  check_triangulation(tets, nbrs, n, t);
  AutoLabels out;
  Timer timer{out.timings};
  const int threads = stage_threads(opt.threads, t);
  const Index inf = Index(t);

  // 1. circumscribed balls
  std::vector<double> centre(3 * t), radius(t);
  detail::for_each_index(threads, t, [&](std::size_t i) {
    const Index* q = tets + 4 * i;
    circumsphere(points + 3 * std::size_t(q[0]), points + 3 * std::size_t(q[1]),
                 points + 3 * std::size_t(q[2]), points + 3 * std::size_t(q[3]),
                 centre.data() + 3 * i, radius.data() + i);
  });
  timer.lap("balls");

  // 2. one constraint per triangle: the angle at which the balls meet
  Constraints cons;
  cons.u.reserve(2 * t + n + 8);
  cons.v.reserve(2 * t + n + 8);
  cons.w.reserve(2 * t + n + 8);
  std::vector<double> hull_dir(3 * n, 0.0);  // sum of the outward hull normals at each point
  std::vector<std::uint8_t> on_hull(n, 0);
  for (std::size_t i = 0; i < t; ++i) {
    const double ri = radius[i];
    const double* ci = centre.data() + 3 * i;
    for (int k = 0; k < 4; ++k) {
      const Index j = nbrs[4 * i + k];
      if (j >= 0 && std::size_t(j) < i) continue;  // listed from the smaller one
      float w = 0.0f;
      if (j >= 0) {
        const double rj = radius[j];
        if (std::isfinite(ri) && std::isfinite(rj)) {
          double d[3];
          sub(ci, centre.data() + 3 * std::size_t(j), d);
          const double c = (ri * ri + rj * rj - dot(d, d)) / (2.0 * ri * rj);
          w = float(std::clamp(c, -1.0, 1.0));
        }
        cons.add(Index(i), j, w);
        continue;
      }
      // hull triangle: plane through it, normal away from the opposite vertex
      const Index* q = tets + 4 * i;
      const Index a = q[(k + 1) & 3], b = q[(k + 2) & 3], c = q[(k + 3) & 3];
      const double* pa = points + 3 * std::size_t(a);
      double e1[3], e2[3], nrm[3], off[3];
      sub(points + 3 * std::size_t(b), pa, e1);
      sub(points + 3 * std::size_t(c), pa, e2);
      cross(e1, e2, nrm);
      const double len = std::sqrt(dot(nrm, nrm));
      if (len > 0)
        for (double& x : nrm) x /= len;
      sub(points + 3 * std::size_t(q[k]), pa, off);
      if (dot(off, nrm) > 0)
        for (double& x : nrm) x = -x;
      for (Index p : {a, b, c}) {
        on_hull[p] = 1;
        for (int m = 0; m < 3; ++m) hull_dir[3 * std::size_t(p) + m] += nrm[m];
      }
      if (std::isfinite(ri)) {
        sub(ci, pa, off);
        w = float(std::clamp(dot(off, nrm) / ri, -1.0, 1.0));
      }
      cons.add(Index(i), inf, w);
    }
  }
  cons.n_faces = cons.size();
  timer.lap("ball_intersections");

  // 3. Power Crust's pole pairs: the farthest incident circumcentre (the
  // outside on the hull) and the farthest one on the other side. Two passes
  // over the tetrahedra in order (sequential reads of the balls; a point
  // keeps the first maximum, so ties go to the smaller tetrahedron)
  std::vector<Index> plus(n, -1), minus(n, -1);
  std::vector<std::uint8_t> is_vertex(n, 0);
  for (std::size_t i = 0; i < 4 * t; ++i) is_vertex[tets[i]] = 1;
  if (opt.pole_weight > 0) {
    std::vector<double> dir(3 * n, 0.0), best(n, -1.0);
    std::vector<std::uint8_t> hinted(n, 0);
    for (std::size_t p = 0; p < n; ++p) {
      if (on_hull[p]) {
        plus[p] = inf;
        for (int m = 0; m < 3; ++m) dir[3 * p + m] = hull_dir[3 * p + m];
      } else if (opt.normals != nullptr) {
        const double* nn = opt.normals + 3 * p;
        const double len2 = dot(nn, nn);
        if (std::isfinite(len2) && len2 > 0) {
          hinted[p] = 1;  // the farthest centre along +normal is p+
          for (int m = 0; m < 3; ++m) dir[3 * p + m] = nn[m];
        }
      }
    }
    // pass 1: p+ of the points not on the hull
    for (std::size_t i = 0; i < t; ++i) {
      if (!std::isfinite(radius[i])) continue;
      const double* ci = centre.data() + 3 * i;
      for (int k = 0; k < 4; ++k) {
        const Index p = tets[4 * i + k];
        if (on_hull[p]) continue;
        double e[3];
        sub(ci, points + 3 * std::size_t(p), e);
        if (hinted[p] && dot(e, dir.data() + 3 * std::size_t(p)) <= 0) continue;
        const double d2 = dot(e, e);
        if (d2 > best[p]) {
          best[p] = d2;
          plus[p] = Index(i);
        }
      }
    }
    for (std::size_t p = 0; p < n; ++p) {
      if (on_hull[p] || hinted[p] || plus[p] < 0) continue;
      sub(centre.data() + 3 * std::size_t(plus[p]), points + 3 * p, dir.data() + 3 * p);
    }
    // pass 2: p-, the farthest centre on the other side of p+
    std::fill(best.begin(), best.end(), -1.0);
    for (std::size_t i = 0; i < t; ++i) {
      if (!std::isfinite(radius[i])) continue;
      const double* ci = centre.data() + 3 * i;
      for (int k = 0; k < 4; ++k) {
        const Index p = tets[4 * i + k];
        if (plus[p] < 0) continue;
        double e[3];
        sub(ci, points + 3 * std::size_t(p), e);
        if (dot(e, dir.data() + 3 * std::size_t(p)) >= 0) continue;
        const double d2 = dot(e, e);
        if (d2 > best[p]) {
          best[p] = d2;
          minus[p] = Index(i);
        }
      }
    }
    for (std::size_t p = 0; p < n; ++p)
      if (plus[p] >= 0 && minus[p] >= 0 && plus[p] != minus[p]) {
        cons.add(std::min(plus[p], minus[p]), std::max(plus[p], minus[p]),
                 -float(opt.pole_weight));
        ++out.pole_pairs;
      }
  }
  timer.lap("poles");

  // 4. greedy pass on the strong constraints, strongest first: a counting
  // sort on |w| in 2^16 buckets over [tau, 1] (ties within a bucket in
  // constraint order), then the signed union-find
  const std::size_t c_total = cons.size();
  constexpr int kBuckets = 1 << 16;
  const double tau = opt.tau;
  const double to_bucket = (kBuckets - 1) / (1.0 - tau);
  std::vector<std::int32_t> bucket_start(kBuckets + 1, 0);
  auto bucket_of = [&](float w) {
    const double a = std::abs(double(w));
    return a < tau ? -1 : std::min(kBuckets - 1, int((a - tau) * to_bucket));
  };
  for (std::size_t e = 0; e < c_total; ++e) {
    const int b = bucket_of(cons.w[e]);
    if (b >= 0) ++bucket_start[kBuckets - b];  // highest bucket first
  }
  for (int b = 0; b < kBuckets; ++b) bucket_start[b + 1] += bucket_start[b];
  std::vector<Index> strong(static_cast<std::size_t>(bucket_start[kBuckets]));
  {
    std::vector<std::int32_t> fill(bucket_start.begin(), bucket_start.end() - 1);
    for (std::size_t e = 0; e < c_total; ++e) {
      const int b = bucket_of(cons.w[e]);
      if (b >= 0) strong[std::size_t(fill[kBuckets - 1 - b]++)] = Index(e);
    }
  }
  ParityDisjointSets sets(t + 1);
  for (Index e : strong) {
    bool contradiction = false;
    sets.unite(cons.u[e], cons.v[e], cons.w[e] < 0 ? 1 : 0, &contradiction);
    out.conflicts += contradiction;
  }
  std::vector<Index>().swap(strong);
  std::vector<Index> root(t + 1);
  std::vector<std::uint8_t> parity(t + 1);
  for (std::size_t x = 0; x <= t; ++x) {
    const auto rp = sets.find(Index(x));
    root[x] = rp.first;
    parity[x] = rp.second;
  }
  timer.lap("greedy");

  // 5. the vote: one unknown per cluster other than the outside's; value
  // of a tetrahedron = x[cluster] * (+1 or -1 by its parity); inside +1
  const Index outside_root = root[inf];
  const double outside_x = parity[inf] ? 1.0 : -1.0;  // the infinite vertex's value is -1
  std::vector<Index> unknown(t + 1, -1);
  Index m = 0;
  for (std::size_t x = 0; x <= t; ++x) {
    const Index r = root[x];
    if (r != outside_root && unknown[r] < 0) unknown[r] = m++;
  }
  out.clusters_voted = m;
  std::vector<double> x(std::size_t(m), 0.0);
  if (m > 0) {
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(3 * std::size_t(m) + 16);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m);
    std::vector<double> diag(std::size_t(m), 0.0);
    for (std::size_t e = 0; e < c_total; ++e) {
      const Index ru = root[cons.u[e]], rv = root[cons.v[e]];
      if (ru == rv || cons.w[e] == 0.0f) continue;
      const double a = std::abs(double(cons.w[e]));
      const double sigma = ((cons.w[e] < 0) != (parity[cons.u[e]] != parity[cons.v[e]]))
                               ? -1.0 : 1.0;
      // a (x_u - sigma x_v)^2, x of the outside cluster fixed
      if (ru == outside_root) {
        diag[unknown[rv]] += a;
        rhs[unknown[rv]] += a * sigma * outside_x;
      } else if (rv == outside_root) {
        diag[unknown[ru]] += a;
        rhs[unknown[ru]] += a * sigma * outside_x;
      } else {
        diag[unknown[ru]] += a;
        diag[unknown[rv]] += a;
        entries.emplace_back(unknown[ru], unknown[rv], -a * sigma);
        entries.emplace_back(unknown[rv], unknown[ru], -a * sigma);
      }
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
  for (std::size_t i = 0; i <= t; ++i) {
    const double sign = parity[i] ? -1.0 : 1.0;
    const double value = root[i] == outside_root ? outside_x * sign : x[unknown[root[i]]] * sign;
    out.labels[i] = value > 0 ? 1 : 0;
    out.confidence[i] = float(std::min(1.0, std::abs(value)));
    out.seed[i] = out.confidence[i] >= opt.min_confidence;
  }
  out.labels[t] = 0;
  out.confidence[t] = 1.0f;
  out.seed[t] = 1;
  // islands: connected sets of seeds with one label (through triangles)
  {
    ParityDisjointSets islands(t + 1);
    bool unused = false;
    for (std::size_t e = 0; e < cons.n_faces; ++e) {
      const Index a = cons.u[e], b = cons.v[e];
      if (out.seed[a] && out.seed[b] && out.labels[a] == out.labels[b])
        islands.unite(a, b, 0, &unused);
    }
    std::vector<Index> island(t + 1);
    std::vector<std::int64_t> size(t + 1, 0);
    for (std::size_t i = 0; i <= t; ++i) {
      island[i] = islands.find(Index(i)).first;
      if (out.seed[i]) ++size[island[i]];
    }
    std::int64_t largest[2] = {0, 0};
    for (std::size_t i = 0; i <= t; ++i)
      if (out.seed[i] && island[i] == Index(i))
        largest[out.labels[i]] = std::max(largest[out.labels[i]], size[i]);
    for (std::size_t i = 0; i < t; ++i) {
      if (!out.seed[i] || island[i] == island[t]) continue;
      const double sz = double(size[island[i]]);
      if (sz < double(opt.min_island_tets) || sz < opt.min_island_share * largest[out.labels[i]]) {
        out.seed[i] = 0;
        ++out.island_tets_dropped;
      }
    }
  }
  for (std::size_t i = 0; i < t; ++i) {
    if (!out.seed[i]) ++out.uncertain;
    else if (out.labels[i]) ++out.inside_seeds;
    else ++out.outside_seeds;
  }
  // points with a seed on each side (the hull counts as an outside seed)
  {
    std::vector<std::uint8_t> sides(n, 0);  // bit 0: an outside seed, bit 1: an inside one
    for (std::size_t p = 0; p < n; ++p) sides[p] = on_hull[p] ? 1 : 0;
    for (std::size_t i = 0; i < t; ++i) {
      if (!out.seed[i]) continue;
      const std::uint8_t bit = out.labels[i] ? 2 : 1;
      for (int k = 0; k < 4; ++k) sides[tets[4 * i + k]] |= bit;
    }
    std::int64_t two_sided = 0, vertices = 0;
    for (std::size_t p = 0; p < n; ++p) {
      vertices += is_vertex[p];
      two_sided += is_vertex[p] && sides[p] == 3;
    }
    out.two_sided_share = vertices ? double(two_sided) / double(vertices) : 0.0;
  }
  timer.lap("seeds");
  // noise wider than the sampling: scale-aware seeds where these contradict
  // the enclosed big balls (noise_labels.hpp)
  detail::apply_noise_labels(points, n, tets, nbrs, t, centre, radius, opt.min_confidence,
                             threads, out);
  return out;
}

std::string add_labelling_seeds(const double* points, std::size_t n,
                                const Tetrahedralization& tt, int threads,
                                std::vector<Index>& inside, std::vector<Index>& outside) {
  const std::size_t t = tt.n_tetrahedra();
  AutoLabelOptions options;
  options.threads = threads;
  const AutoLabels labels =
      auto_label(points, n, tt.tetrahedra.data(), tt.neighbors.data(), t, options);
  const std::size_t inside_before = inside.size();
  for (std::size_t i = 0; i <= t; ++i)
    if (labels.seed[i]) (labels.labels[i] ? inside : outside).push_back(Index(i));
  for (auto* v : {&inside, &outside}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  std::vector<Index> kept;  // outside markers win over an inside label
  std::set_difference(inside.begin(), inside.end(), outside.begin(), outside.end(),
                      std::back_inserter(kept));
  inside.swap(kept);
  if (inside.size() == inside_before)
    throw SeedError(
        "no enclosed volume found: the inside/outside labelling has no confident inside "
        "tetrahedron; the cloud is probably an open surface — use the open patch "
        "(reconstruct_open / 'Lexicographic open patch') or give inside seeds");
  return "inside/outside labelling: " + std::to_string(labels.inside_seeds) + " inside / " +
         std::to_string(labels.outside_seeds) + " outside seed tetrahedra, " +
         std::to_string(labels.uncertain) + " uncertain (of " + std::to_string(t) + "), " +
         std::to_string(labels.conflicts) + " conflicts" +
         (labels.noise_mode
              ? "; noise wider than the sampling: scale-aware seeds (" +
                    std::to_string(labels.enclosed_components) +
                    " enclosed components of big balls, " + std::to_string(labels.outliers) +
                    " outliers)"
              : std::string());
}

}  // namespace lexfilter
