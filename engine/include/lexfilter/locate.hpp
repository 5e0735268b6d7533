// Point location in a tetrahedralization after the fact (seeds given once
// the triangulation exists, as Reconstructor's repeated calls need).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lexfilter/delaunay.hpp"

namespace lexfilter {

// Visibility walk with exact orientation predicates (CGAL's Epick): from a
// start tetrahedron, cross the first face (k = 0..3) that has the query
// strictly beyond it. On a Delaunay triangulation the walk terminates (no
// cycle); after 4 t + 16 steps (a non-Delaunay input, e.g. qhull's on
// degenerate clouds) it falls back to testing every tetrahedron.
//
// `signs` (t entries, +1 or -1) is the orientation of each row; nullptr
// means every row is positively oriented (CGAL's). Returns the tetrahedron
// containing the query (closed: a query on a shared face gets the first
// tetrahedron the walk reaches), -1 when it lies beyond the convex hull.
class PointLocator {
 public:
  PointLocator(const double* points, const Index* tetrahedra, const Index* neighbors,
               std::size_t n_tets, const std::int8_t* signs = nullptr);
  Index locate(const double* q, Index start) const;

 private:
  const double* points_;
  const Index* tets_;
  const Index* nbrs_;
  std::size_t n_tets_;
  const std::int8_t* signs_;
  int side(Index tet, int k, const double* q) const;
  Index exhaustive(const double* q) const;
};

}  // namespace lexfilter
