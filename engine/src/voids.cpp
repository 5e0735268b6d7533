#include "lexfilter/voids.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <tuple>
#include <utility>

#include "parallel.hpp"
#include "pipelined_pass.hpp"
#include "radix_sort.hpp"

namespace lexfilter {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// circumcentre of triangle abc and its squared radius (inf if flat)
inline void circumcenter3(const double* p, Index a, Index b, Index c, double out[3],
                          double& r2) {
  const double* pa = p + 3 * std::size_t(a);
  const double* pb = p + 3 * std::size_t(b);
  const double* pc = p + 3 * std::size_t(c);
  const double ux = pb[0] - pa[0], uy = pb[1] - pa[1], uz = pb[2] - pa[2];
  const double vx = pc[0] - pa[0], vy = pc[1] - pa[1], vz = pc[2] - pa[2];
  const double wx = uy * vz - uz * vy, wy = uz * vx - ux * vz, wz = ux * vy - uy * vx;
  const double w2 = wx * wx + wy * wy + wz * wz;
  if (w2 == 0.0) {
    out[0] = out[1] = out[2] = 0.0;
    r2 = kInf;
    return;
  }
  const double u2 = ux * ux + uy * uy + uz * uz;
  const double v2 = vx * vx + vy * vy + vz * vz;
  // (|u|^2 v - |v|^2 u) x w / (2 |w|^2)
  const double sx = u2 * vx - v2 * ux, sy = u2 * vy - v2 * uy, sz = u2 * vz - v2 * uz;
  const double cx = (sy * wz - sz * wy) / (2.0 * w2);
  const double cy = (sz * wx - sx * wz) / (2.0 * w2);
  const double cz = (sx * wy - sy * wx) / (2.0 * w2);
  out[0] = pa[0] + cx;
  out[1] = pa[1] + cy;
  out[2] = pa[2] + cz;
  r2 = cx * cx + cy * cy + cz * cz;
}

inline double sq(const double* p, Index d, const double c[3]) {
  const double* q = p + 3 * std::size_t(d);
  const double dx = q[0] - c[0], dy = q[1] - c[1], dz = q[2] - c[2];
  return dx * dx + dy * dy + dz * dz;
}

double tet_value(const double* p, const Index* t) {
  const Index a = t[0], b = t[1], c = t[2], d = t[3];
  const double* pa = p + 3 * std::size_t(a);
  const double* pb = p + 3 * std::size_t(b);
  const double* pc = p + 3 * std::size_t(c);
  const double* pd = p + 3 * std::size_t(d);
  const double ux = pb[0] - pa[0], uy = pb[1] - pa[1], uz = pb[2] - pa[2];
  const double vx = pc[0] - pa[0], vy = pc[1] - pa[1], vz = pc[2] - pa[2];
  const double wx = pd[0] - pa[0], wy = pd[1] - pa[1], wz = pd[2] - pa[2];
  const double det =
      ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
  const double u2 = ux * ux + uy * uy + uz * uz;
  const double v2 = vx * vx + vy * vy + vz * vz;
  const double w2 = wx * wx + wy * wy + wz * wz;
  const double scale = std::sqrt(u2 * v2 * w2);
  if (std::fabs(det) > 1e-12 * scale) {
    // Cramer on 2 q.x = |q|^2 for q in {u, v, w}
    const double cx =
        (u2 * (vy * wz - vz * wy) - uy * (v2 * wz - vz * w2) + uz * (v2 * wy - vy * w2)) /
        (2 * det);
    const double cy =
        (ux * (v2 * wz - vz * w2) - u2 * (vx * wz - vz * wx) + uz * (vx * w2 - v2 * wx)) /
        (2 * det);
    const double cz =
        (ux * (vy * w2 - v2 * wy) - uy * (vx * w2 - v2 * wx) + u2 * (vx * wy - vy * wx)) /
        (2 * det);
    return std::sqrt(cx * cx + cy * cy + cz * cz);
  }
  // flat: finite only if the fourth point is on the circle of the others
  double centre[3], r2;
  circumcenter3(p, a, b, c, centre, r2);
  if (!std::isfinite(r2)) circumcenter3(p, a, b, d, centre, r2);
  if (std::isfinite(r2)) {
    const double e2 = sq(p, d, centre), f2 = sq(p, c, centre);
    if (std::fabs(e2 - r2) <= 1e-9 * r2 && std::fabs(f2 - r2) <= 1e-9 * r2)
      return std::sqrt(r2);
  }
  return kInf;
}

// volume of tetrahedron i (inf for the infinite vertex): breaks equal births
double fatness(const double* p, const Index* tets, std::size_t n_tets, Index i) {
  if (std::size_t(i) >= n_tets) return kInf;
  const Index* t = tets + 4 * std::size_t(i);
  const double* pa = p + 3 * std::size_t(t[0]);
  const double* pb = p + 3 * std::size_t(t[1]);
  const double* pc = p + 3 * std::size_t(t[2]);
  const double* pd = p + 3 * std::size_t(t[3]);
  const double ux = pb[0] - pa[0], uy = pb[1] - pa[1], uz = pb[2] - pa[2];
  const double vx = pc[0] - pa[0], vy = pc[1] - pa[1], vz = pc[2] - pa[2];
  const double wx = pd[0] - pa[0], wy = pd[1] - pa[1], wz = pd[2] - pa[2];
  return std::fabs(ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) +
                   uz * (vx * wy - vy * wx)) /
         6.0;
}

inline Index find(std::vector<Index>& parent, Index x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

// The triangles in value order, visited from the largest (the end of
// `order`): pipelined_pass.hpp's edge source, so that the rows, values and
// parents of the triangles ahead are loaded while one is linked
struct ValueOrderEdges {
  const Index* order;
  const Index* dual_edges;
  const double* values;
  std::uint64_t edge_at(std::int64_t p) const { return std::uint64_t(order[p]); }
  void prefetch_row(std::uint64_t e) const {
    __builtin_prefetch(dual_edges + 2 * e);
    __builtin_prefetch(values + e);
  }
  void ends(std::uint64_t e, std::int32_t& u, std::int32_t& v) const {
    u = dual_edges[2 * e];
    v = dual_edges[2 * e + 1];
  }
};

// the forest and the births its links read, for the pass's prefetches
struct ElderForest {
  const Index* parent;
  const double* birth;
  void prefetch(std::int32_t x) const { __builtin_prefetch(parent + x); }
  void prefetch_parent(std::int32_t x) const {
    const Index up = parent[x];
    __builtin_prefetch(parent + up);
    __builtin_prefetch(birth + up);
  }
};


}  // namespace

void delaunay_radius_values(const double* p, const Index* tets, std::size_t t,
                            const DualGraph& dual, std::vector<double>& tv,
                            std::vector<double>& fv, int threads) {
  tv.resize(t);
  detail::for_each_index(threads, t, [&](std::size_t i) { tv[i] = tet_value(p, tets + 4 * i); });
  const std::size_t f = dual.n_triangles();
  fv.resize(f);
  const Index n_tets = dual.n_tets;
  detail::for_each_index(threads, f, [&](std::size_t e) {
    const Index* tri = dual.triangles.data() + 3 * e;
    double centre[3], r2;
    circumcenter3(p, tri[0], tri[1], tri[2], centre, r2);
    bool attached = !std::isfinite(r2);
    if (!attached)
      for (int s = 0; s < 2; ++s) {
        const Index d = dual.opposite[2 * e + s];
        if (d >= 0 && sq(p, d, centre) < r2) attached = true;
      }
    if (attached) {
      const Index u = dual.dual_edges[2 * e], v = dual.dual_edges[2 * e + 1];
      const double a = tv[std::size_t(u)];
      const double b = v == n_tets ? kInf : tv[std::size_t(v)];
      fv[e] = b < a ? b : a;
    } else {
      fv[e] = std::sqrt(r2);
    }
  });
}

std::vector<Void> persistent_voids(const Index* tets, const double* p, std::size_t t,
                                   const DualGraph& dual, const std::vector<double>& tv,
                                   const std::vector<double>& fv, std::size_t top,
                                   int threads) {
  const std::size_t n = t + 1, f = dual.n_triangles();
  const Index infinite = Index(t);
  std::vector<double> birth(n);
  std::copy(tv.begin(), tv.end(), birth.begin());
  birth[t] = kInf;
  std::vector<Index> pre;
  for (std::size_t i = 0; i < t; ++i)
    if (!std::isfinite(tv[i])) {
      pre.push_back(Index(i));
      birth[i] = -kInf;  // never the elder against infinity
    }
  // stable ascending order of the values, visited from the end. Non-negative
  // doubles (-0.0 as 0.0) sort as their bits; the radix passes read only the
  // top 32 (sign, exponent, 20 mantissa bits: two or three passes instead of
  // five or six), then each run of equal top bits (a few triangles) is put
  // in the order of the full bits, stably: the order of a 64-bit sort
  std::vector<std::uint64_t> key(f);
  std::vector<Index> order(f);
  detail::for_each_index(threads, f, [&](std::size_t e) {
    const double v = fv[e] == 0.0 ? 0.0 : fv[e];
    std::memcpy(&key[e], &v, sizeof v);
    order[e] = Index(e);
  }, 1 << 16);
  detail::radix_sort(key, order, 32, threads);  // top 32 bits: runs of equal ones ordered below
  // the runs, in chunks that start where a run starts
  const bool split = threads > 1 && f > (std::size_t(1) << 16);
  const std::size_t chunks = split ? 4 * std::size_t(threads) : 1;
  auto run_start_from = [&](std::size_t i) {
    while (i > 0 && i < f && (key[i] >> 32) == (key[i - 1] >> 32)) ++i;
    return std::min(i, f);
  };
  detail::for_each_index(threads, chunks, [&](std::size_t c) {
    const std::size_t end = run_start_from((c + 1) * f / chunks);
    for (std::size_t i = run_start_from(c * f / chunks); i < end;) {
      std::size_t j = i + 1;
      while (j < f && (key[j] >> 32) == (key[i] >> 32)) ++j;
      if (j - i > 32) {  // a long run (equal values, e.g. of a lattice)
        std::vector<std::pair<std::uint64_t, Index>> run(j - i);
        for (std::size_t a = i; a < j; ++a) run[a - i] = {key[a], order[a]};
        std::stable_sort(run.begin(), run.end(),
                         [](const auto& x, const auto& y) { return x.first < y.first; });
        for (std::size_t a = i; a < j; ++a) std::tie(key[a], order[a]) = run[a - i];
      } else {  // insertion sort, stable
        for (std::size_t a = i + 1; a < j; ++a) {
          const std::uint64_t k = key[a];
          const Index e = order[a];
          std::size_t b = a;
          for (; b > i && key[b - 1] > k; --b) {
            key[b] = key[b - 1];
            order[b] = order[b - 1];
          }
          key[b] = k;
          order[b] = e;
        }
      }
      i = j;
    }
  }, 1);
  std::vector<std::uint64_t>().swap(key);

  std::vector<Index> parent(n);
  for (std::size_t i = 0; i < n; ++i) parent[i] = Index(i);
  // the `top` most persistent deaths so far, a heap whose front is the least
  // of them (persistence descending, then tetrahedron ascending: a strict
  // order, each tetrahedron dies once), instead of every death
  auto better = [](const Void& a, const Void& b) {
    if (a.persistence != b.persistence) return a.persistence > b.persistence;
    return a.tetrahedron < b.tetrahedron;
  };
  std::vector<Void> deaths;
  deaths.reserve(top + 1);
  // the younger root dies and goes under the elder, so a root is its
  // component's eldest vertex
  auto link = [&](Index ru, Index rv, Index e) {
    if (ru == rv) return;
    const double bu = birth[ru], bv = birth[rv];
    bool young_u = bu < bv;
    if (bu == bv) {
      const double fu = fatness(p, tets, t, ru), fw = fatness(p, tets, t, rv);
      young_u = fu < fw || (fu == fw && ru > rv);
    }
    const Index old = young_u ? rv : ru, young = young_u ? ru : rv;
    parent[young] = old;
    const double b = birth[young];
    const double d = e >= 0 ? fv[std::size_t(e)] : kInf;
    if (std::isfinite(b) && d > 0 && top > 0) {
      Void v;
      v.tetrahedron = young;
      v.birth = b;
      v.death = d;
      v.persistence = b / d;
      v.death_triangle = e;
      if (deaths.size() < top) {
        deaths.push_back(v);
        std::push_heap(deaths.begin(), deaths.end(), better);
      } else if (better(v, deaths.front())) {
        std::pop_heap(deaths.begin(), deaths.end(), better);
        deaths.back() = v;
        std::push_heap(deaths.begin(), deaths.end(), better);
      }
    }
  };
  for (Index x : pre) link(find(parent, x), find(parent, infinite), -1);
  const ValueOrderEdges edges{order.data(), dual.dual_edges.data(), fv.data()};
  ElderForest forest{parent.data(), birth.data()};
  auto step = [&](const detail::Slot& s) {
    const Index ru = find(parent, s.u), rv = find(parent, s.v);
    if (ru != rv) link(ru, rv, Index(s.e));
  };
  if (threads >= 2)
    detail::two_thread_pass(edges, std::int64_t(f), forest, [](std::uint64_t) {}, step);
  else
    detail::pipelined_pass(edges, std::int64_t(f), forest, step);
  std::sort_heap(deaths.begin(), deaths.end(), better);
  return deaths;
}

VoidMembers::VoidMembers(const Index* neighbors, std::size_t t, const double* values)
    : neighbors_(neighbors), n_tets_(t), values_(values), start_(t + 1, 0), inside_(t, 0),
      queue_(t) {
  for (std::size_t i = 0; i < t; ++i) {
    int c = 0;
    for (int k = 0; k < 4; ++k) {
      const Index j = neighbors[4 * i + k];
      c += (j < 0 || std::size_t(j) > i);
    }
    start_[i + 1] = start_[i] + c;
  }
}

Index VoidMembers::face_triangle(Index x, int k) const {
  const Index y = neighbors_[4 * std::size_t(x) + k];
  Index owner = x;
  int kk = k;
  if (0 <= y && y < x) {  // listed by the smaller neighbour, at its face towards x
    owner = y;
    for (int m = 0; m < 4; ++m)
      if (neighbors_[4 * std::size_t(y) + m] == x) kk = m;
  }
  std::int64_t e = start_[std::size_t(owner)];
  for (int m = 0; m < kk; ++m) {
    const Index j = neighbors_[4 * std::size_t(owner) + m];
    if (j < 0 || j > owner) ++e;
  }
  return Index(e);
}

std::vector<Index> VoidMembers::operator()(const Void& v) {
  const Index edge = v.death_triangle;
  const double dv = values_[std::size_t(edge)];
  inside_[std::size_t(v.tetrahedron)] = 1;
  queue_[0] = v.tetrahedron;
  std::size_t head = 0, tail = 1;
  while (head < tail) {
    const Index x = queue_[head++];
    for (int k = 0; k < 4; ++k) {
      const Index y = neighbors_[4 * std::size_t(x) + k];
      if (y < 0 || inside_[std::size_t(y)]) continue;
      const Index e = face_triangle(x, k);
      const double w = values_[std::size_t(e)];
      if (w > dv || (w == dv && e > edge)) {
        inside_[std::size_t(y)] = 1;
        queue_[tail++] = y;
      }
    }
  }
  std::vector<Index> members(queue_.begin(), queue_.begin() + std::ptrdiff_t(tail));
  std::sort(members.begin(), members.end());
  for (Index x : members) inside_[std::size_t(x)] = 0;
  return members;
}

}  // namespace lexfilter
