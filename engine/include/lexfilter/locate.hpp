// Point location in a tetrahedralization after the fact (seeds given once
// the triangulation exists, as Reconstructor's repeated calls need), with
// the rules of lexfilter/geometry/_locate.py, so that a query on a shared
// face, edge or vertex (markers on a grid) gets the same tetrahedron.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lexfilter/delaunay.hpp"

namespace lexfilter {

// Walk from a tetrahedron of the query's nearest vertex: at each step test
// the faces in the order (k + tet + step) mod 4 and cross the first that
// separates the query from the opposite vertex (floating-point orientation;
// a face whose opposite vertex is on its plane tells nothing), until none
// does (found) or the walk leaves the hull (-1). After 20 t^(1/3) + 1000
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
