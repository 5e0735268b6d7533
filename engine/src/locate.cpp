#include "lexfilter/locate.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

namespace lexfilter {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
}  // namespace

PointLocator::PointLocator(const double* points, const Index* tetrahedra,
                           const Index* neighbors, std::size_t n_tets,
                           const std::int8_t* signs)
    : points_(points), tets_(tetrahedra), nbrs_(neighbors), n_tets_(n_tets), signs_(signs) {}

// orientation of tetrahedron `tet` with vertex k replaced by q, times the
// row's own sign: -1 when q is strictly beyond face k
int PointLocator::side(Index tet, int k, const double* q) const {
  Point p[4];
  const Index* t = tets_ + 4 * std::size_t(tet);
  for (int m = 0; m < 4; ++m) {
    const double* x = m == k ? q : points_ + 3 * std::size_t(t[m]);
    p[m] = Point(x[0], x[1], x[2]);
  }
  const int s = int(CGAL::orientation(p[0], p[1], p[2], p[3]));
  return signs_ ? s * int(signs_[tet]) : s;
}

Index PointLocator::exhaustive(const double* q) const {
  for (std::size_t i = 0; i < n_tets_; ++i) {
    bool in = true;
    for (int k = 0; k < 4 && in; ++k) in = side(Index(i), k, q) >= 0;
    if (in) return Index(i);
  }
  return -1;
}

Index PointLocator::locate(const double* q, Index start) const {
  if (n_tets_ == 0) return -1;
  Index x = (start >= 0 && std::size_t(start) < n_tets_) ? start : 0;
  const std::size_t limit = 4 * n_tets_ + 16;
  for (std::size_t step = 0; step < limit; ++step) {
    int beyond = -1;
    for (int k = 0; k < 4; ++k)
      if (side(x, k, q) < 0) {
        beyond = k;
        break;
      }
    if (beyond < 0) return x;
    const Index y = nbrs_[4 * std::size_t(x) + beyond];
    if (y < 0) return -1;  // strictly beyond a hull face: outside the convex hull
    x = y;
  }
  return exhaustive(q);
}

}  // namespace lexfilter
