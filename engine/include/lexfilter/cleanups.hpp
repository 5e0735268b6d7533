// The optional clean-ups of a closed (or open) result, on the Delaunay
// tetrahedralisation and its dual graph (dual.hpp):
//   make_manifold_labels  -- lexfilter/reconstruction/_manifold.py
//   make_manifold_chain   -- the same for an open patch (a triangle mask)
//   insert_skipped_points -- lexfilter/reconstruction/_interpolate.py
// Each returns the same labels (mask) and report as today's Python, element
// for element. Tetrahedra, neighbours and triangles use the layouts of
// delaunay.hpp and dual.hpp; labels are per dual vertex (t + 1 entries, the
// last one the infinite vertex).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lexfilter/delaunay.hpp"

namespace lexfilter {

// The tetrahedralisation as the clean-ups see it (views, no ownership).
struct TetMesh {
  const Index* tetrahedra = nullptr;  // (t, 4)
  const Index* neighbors = nullptr;   // (t, 4), -1 across the hull
  std::size_t n_tets = 0;
  std::size_t n_vertices = 0;         // vertex numbers are below this
  const Index* triangles = nullptr;   // (f, 3) dual.triangles
  const Index* dual_edges = nullptr;  // (f, 2) dual.dual_edges
  std::size_t n_triangles = 0;
};

// CSR (indptr (n + 1), tets (4 t)) of the tetrahedra around each vertex,
// ascending per vertex (a counting sort, on `threads` ranges of tetrahedra;
// the same lists for any count). O(threads n + t).
struct VertexTetrahedra {
  std::vector<std::int64_t> indptr;
  std::vector<Index> tets;
};
VertexTetrahedra vertex_tetrahedra(const Index* tetrahedra, std::size_t t, std::size_t n,
                                   int threads = 1);

struct ManifoldReport {
  std::int64_t rounds = 0;
  std::int64_t tetrahedra_relabelled = 0;
  std::int64_t nonmanifold_edges_before = 0;
  std::int64_t nonmanifold_vertices_before = 0;
  std::int64_t nonmanifold_edges_after = 0;
  std::int64_t nonmanifold_vertices_after = 0;
};

// Relabels tetrahedra around pinched edges and vertices of the cut until the
// surface is a 2-manifold, nothing changes or max_rounds passed: around each
// pinch the minority label (fewer finite tetrahedra; never one already
// relabelled) flips; the labelling with the fewest pinches seen is kept.
// `labels` (t + 1) must hold 0 and 1 only (InvalidInputError with today's
// message otherwise); it is replaced by the result. O(rounds * f).
ManifoldReport make_manifold_labels(const TetMesh& mesh, const VertexTetrahedra& around,
                                    std::vector<std::int32_t>& labels, int max_rounds = 50);

struct ChainReport {
  std::int64_t rounds = 0;
  std::int64_t tetrahedra_toggled = 0;
  std::int64_t nonmanifold_edges_before = 0;
  std::int64_t nonmanifold_edges_after = 0;
};

// Removes non-manifold edges of an open patch (mask (f) over the dual
// triangles) without changing its boundary: around an edge in 2k >= 4 patch
// triangles, the patch cuts the ring of tetrahedra into wedges; adding the
// boundary of the smallest finite wedge whose toggle leaves the patch around
// it with fewer non-manifold edges, no more pinched vertices and no smaller
// Euler characteristic removes two of them. Edges are visited in increasing
// (a, b), rounds repeat while edges are left (at most max_rounds); the mask
// with the fewest non-manifold edges seen replaces `mask`. Needs
// mesh.neighbors. O(rounds * (f + work around the edges)).
ChainReport make_manifold_chain(const TetMesh& mesh, const VertexTetrahedra& around,
                                std::vector<std::uint8_t>& mask, int max_rounds = 20);

// (t, 4): the row in mesh.triangles of the face of each tetrahedron opposite
// its vertex k (the layout of dual.hpp). O(t).
std::vector<std::int64_t> tet_face_triangles(const TetMesh& mesh);

struct InsertionReport {
  std::int64_t points_skipped_before = 0;
  std::int64_t points_inserted = 0;
  std::int64_t points_left = 0;
  std::int64_t passes = 0;
};

// Stellar 1-3 moves putting skipped points (Delaunay vertices on no cut
// triangle) on the surface: for each, in the order of `input_row` (the input
// row of every vertex; nullptr = the vertex numbers themselves), the
// tetrahedron of its star whose face opposite it is on the surface and whose
// three other faces are smallest in the triangle order (ranks largest first,
// lexicographic) takes the label across that face. Passes repeat while a
// move was made (at most max_passes). Tetrahedra in `fixed` (dual vertices,
// the infinite one allowed) keep their labels. `rank` (f) is the position of
// each triangle in the order. `labels` (t + 1, any labels) is replaced by
// the result. O(passes * (f + sum of star sizes)).
InsertionReport insert_skipped_points(const TetMesh& mesh, const VertexTetrahedra& around,
                                      const Index* rank, const Index* input_row,
                                      const Index* fixed, std::size_t n_fixed,
                                      std::vector<std::int32_t>& labels, int max_passes = 100);

}  // namespace lexfilter
