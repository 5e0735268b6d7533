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
#include <cstdint>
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

// Face codes: the triangles of a tetrahedralization named without a
// triangle array. Code 4 i + k is the face of tetrahedron i opposite its
// vertex k; every triangle is listed once, by its smaller tetrahedron (by
// its only one on the convex hull), i ascending then k ascending: the order
// of dual_graph's rows, so row r of dual_graph is the r-th code.
// The dual edge of code c joins c / 4 to neighbors[c] (n_tets when -1).
using FaceCode = std::uint32_t;
constexpr std::size_t kMaxFaceCodeTets = std::size_t(1) << 30;  // 4 t codes fit 32 bits

// The number of face codes: the faces the tetrahedra list (towards a larger
// neighbour or the hull). O(n_tets), ranges of tetrahedra on the threads.
std::size_t count_listed_faces(const Index* neighbors, std::size_t n_tets, int threads = 1);

// The vertices of face code c, as `tetrahedra` lists them (not sorted).
inline void face_vertices(const Index* tetrahedra, FaceCode c, Index out[3]) {
  const Index* tet = tetrahedra + 4 * std::size_t(c >> 2);
  const int k = int(c & 3);
  out[0] = tet[(k + 1) & 3];
  out[1] = tet[(k + 2) & 3];
  out[2] = tet[(k + 3) & 3];
}

}  // namespace lexfilter
