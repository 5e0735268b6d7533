// Consistent orientation of tetrahedra and of the triangles they bound
// (lexfilter/geometry/_orientation.py): one trusted tetrahedron fixes the
// sign and the rest follows combinatorially across shared faces, exact
// whatever the geometry.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lexfilter/delaunay.hpp"

namespace lexfilter {

// +1 / -1 per tetrahedron: the orientation relative to tetrahedron `start`,
// which gets `start_sign`, propagated breadth first across shared faces
// (two adjacent positively oriented tetrahedra induce opposite orientations
// on their common face). 0 for a tetrahedron not face-connected to `start`.
// tetrahedra, neighbors: (t, 4) as in Tetrahedralization. O(t).
std::vector<std::int8_t> propagate_orientation(const Index* tetrahedra, const Index* neighbors,
                                               std::size_t t, std::size_t start,
                                               std::int8_t start_sign);

// out (m, 3): the face of tet_index[i] opposite its vertex opposite_vertex[i],
// its normal pointing out of that tetrahedron (given its sign), rotated so its
// smallest vertex comes first. O(m).
void outward_faces(const Index* tetrahedra, const std::int8_t* signs, const Index* tet_index,
                   const Index* opposite_vertex, std::size_t m, Index* out);

// out (f,): whether the sorted triangle (a, b, c) of each dual edge faces out
// of its first tetrahedron dual_edges[2 e] (opposite[2 e] the vertex of that
// tetrahedron off the triangle). O(f).
void sorted_faces_outward(const Index* tetrahedra, const std::int8_t* signs,
                          const Index* dual_edges, const Index* opposite, const Index* triangles,
                          std::size_t f, std::uint8_t* out, int threads = 1);

}  // namespace lexfilter
