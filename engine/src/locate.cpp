#include "lexfilter/locate.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>

namespace lexfilter {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;

constexpr int kFaces[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};

// orientation determinant of (a, b, c) seen from q, as _locate._orient
inline double orient(const double* p, Index a, Index b, Index c, const double* q) {
  const double* pa = p + 3 * std::size_t(a);
  const double* pb = p + 3 * std::size_t(b);
  const double* pc = p + 3 * std::size_t(c);
  const double ax = pa[0] - q[0], ay = pa[1] - q[1], az = pa[2] - q[2];
  const double bx = pb[0] - q[0], by = pb[1] - q[1], bz = pb[2] - q[2];
  const double cx = pc[0] - q[0], cy = pc[1] - q[1], cz = pc[2] - q[2];
  return ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
}

}  // namespace

void walk_locate(const double* p, const Index* tets, const Index* nbrs, const double* queries,
                 const Index* starts, std::size_t nq, std::int64_t max_steps, std::int64_t* out) {
  for (std::size_t i = 0; i < nq; ++i) {
    const double* q = queries + 3 * i;
    std::int64_t t = starts[i];
    std::int64_t found = -2;  // the walk gave up
    for (std::int64_t step = 0; step < max_steps; ++step) {
      bool moved = false;
      for (int kk = 0; kk < 4; ++kk) {
        const int k = int((kk + t + step) % 4);
        const Index* v = tets + 4 * std::size_t(t);
        const Index a = v[kFaces[k][0]], b = v[kFaces[k][1]], c = v[kFaces[k][2]];
        const double sv = orient(p, a, b, c, p + 3 * std::size_t(v[k]));
        const double sq = orient(p, a, b, c, q);
        if (sv == 0.0) continue;  // flat tetrahedron: this face tells nothing
        if ((sv > 0.0 && sq < 0.0) || (sv < 0.0 && sq > 0.0)) {
          t = nbrs[4 * std::size_t(t) + k];
          moved = true;
          break;
        }
      }
      if (!moved) {
        found = t;
        break;
      }
      if (t < 0) {
        found = -1;
        break;
      }
    }
    out[i] = found;
  }
}

PointLocator::PointLocator(const double* points, std::size_t n, const Index* tetrahedra,
                           const Index* neighbors, std::size_t n_tets)
    : points_(points), n_(n), tets_(tetrahedra), nbrs_(neighbors), n_tets_(n_tets),
      incident_(n, -1) {
  max_steps_ = std::size_t(20 * std::pow(double(n_tets), 1.0 / 3)) + 1000;
  for (std::size_t i = 0; i < 4 * n_tets; ++i) incident_[std::size_t(tets_[i])] = Index(i / 4);
}

Index PointLocator::nearest_vertex(const double* q) const {
  Index best = -1;
  double best_d = INFINITY;
  for (std::size_t v = 0; v < n_; ++v) {
    if (incident_[v] < 0) continue;
    const double* x = points_ + 3 * v;
    const double dx = q[0] - x[0], dy = q[1] - x[1], dz = q[2] - x[2];
    const double d = (dx * dx + dy * dy) + dz * dz;
    if (d < best_d || best < 0) {
      best_d = d;
      best = Index(v);
    }
  }
  return best;
}

Index PointLocator::exhaustive(const double* q) const {
  const Point Q(q[0], q[1], q[2]);
  for (std::size_t i = 0; i < n_tets_; ++i) {
    Point p[4];
    for (int m = 0; m < 4; ++m) {
      const double* x = points_ + 3 * std::size_t(tets_[4 * i + m]);
      p[m] = Point(x[0], x[1], x[2]);
    }
    const auto o = CGAL::orientation(p[0], p[1], p[2], p[3]);
    if (o == CGAL::COPLANAR) continue;
    bool in = true;
    for (int k = 0; k < 4 && in; ++k) {
      Point r[4] = {p[0], p[1], p[2], p[3]};
      r[k] = Q;
      const auto s = CGAL::orientation(r[0], r[1], r[2], r[3]);
      in = s == o || s == CGAL::COPLANAR;
    }
    if (in) return Index(i);
  }
  return -1;
}

Index PointLocator::locate_from(const double* q, Index vertex) const {
  if (n_tets_ == 0 || vertex < 0) return -1;
  Index start = incident_[std::size_t(vertex)];
  if (start < 0) start = 0;
  std::int64_t found = -2;
  walk_locate(points_, tets_, nbrs_, q, &start, 1, std::int64_t(max_steps_), &found);
  return found == -2 ? exhaustive(q) : Index(found);
}

}  // namespace lexfilter
