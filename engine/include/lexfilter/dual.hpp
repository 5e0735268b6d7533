// The Delaunay complex completed to a 3-sphere, seen through its dual graph
// (lexfilter/geometry/_dual.py, same layout).
//
// Dual vertices are the finite tetrahedra 0 .. t-1 plus one infinite vertex
// t standing for everything outside the convex hull. Dual edges are the
// triangles: an interior triangle joins its two tetrahedra, a hull triangle
// joins its tetrahedron to t. A tetrahedron with two or three hull faces has
// parallel dual edges to t: consumers treat edges by index.
#pragma once

#include <cstddef>
#include <vector>

#include "lexfilter/delaunay.hpp"

namespace lexfilter {

struct DualGraph {
  std::vector<Index> triangles;   // (f, 3) vertex indices, each row ascending
  std::vector<Index> dual_edges;  // (f, 2) (u, v), u < v; v == n_tets on the hull
  std::vector<Index> opposite;    // (f, 2) the vertex of u (of v) off the triangle; -1 at infinity
  Index n_tets = 0;               // the infinite dual vertex is n_tets
  std::size_t n_triangles() const { return triangles.size() / 3; }
};

// Triangles listed tetrahedron by tetrahedron: face k of i is kept when i is
// the smaller tetrahedron or the face is on the hull. `neighbors` must be
// symmetric (InvalidInputError naming the first tetrahedron otherwise).
// O(t); the same for any thread count.
DualGraph dual_graph(const Index* tetrahedra, const Index* neighbors, std::size_t n_tets,
                     int threads = 1);

}  // namespace lexfilter
