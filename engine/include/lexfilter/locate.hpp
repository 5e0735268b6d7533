// Point location in a tetrahedralization given as arrays, after the CGAL
// structure is gone, with the rules of lexfilter/geometry/_locate.py, so
// that a query on a shared face, edge or vertex (markers on a grid) gets the
// same tetrahedron as the Python reference.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lexfilter/delaunay.hpp"

namespace lexfilter {

// For each query q (row-major (nq, 3)), walk from tetrahedron starts[i]:
// cross a face that separates q from the tetrahedron's opposite vertex (the
// face tried first rotates with the step count, so the walk does not
// cycle; a flat tetrahedron's face is never crossed), until none does.
// out[i] = the tetrahedron reached, -1 when the walk leaves the hull, -2
// when it gave up after max_steps (the caller then decides). Floating-point
// orientation tests, the same expressions as the Python reference, so the
// same tetrahedron is returned; O(steps) per query.
void walk_locate(const double* points, const Index* tetrahedra, const Index* neighbors,
                 const double* queries, const Index* starts, std::size_t nq,
                 std::int64_t max_steps, std::int64_t* out);

// walk_locate from a tetrahedron of the query's nearest vertex, until found
// or the walk leaves the hull (-1). After 20 t^(1/3) + 1000
// steps it tests every tetrahedron (exact predicates) instead.
class PointLocator {
 public:
  // points (n, 3) the tetrahedra index; every point on a tetrahedron is a vertex.
  PointLocator(const double* points, std::size_t n, const Index* tetrahedra,
               const Index* neighbors, std::size_t n_tets);
  // The nearest vertex (smallest index among equally near ones). O(n).
  Index nearest_vertex(const double* q) const;
  // The tetrahedron containing q, starting at a tetrahedron of `vertex`
  // (the largest-numbered one); -1 beyond the hull.
  Index locate_from(const double* q, Index vertex) const;
  Index locate(const double* q) const { return locate_from(q, nearest_vertex(q)); }

 private:
  const double* points_;
  std::size_t n_;
  const Index* tets_;
  const Index* nbrs_;
  std::size_t n_tets_;
  std::size_t max_steps_;
  std::vector<Index> incident_;  // per vertex its largest tetrahedron, -1 for none
  Index exhaustive(const double* q) const;
};

}  // namespace lexfilter
