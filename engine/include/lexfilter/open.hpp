// The open-patch pipeline: points + a boundary cycle -> the lexicographically
// minimal triangulated patch spanning it (lexfilter.reconstruct_open).
//
// This header is the seam between the engine and its front ends (the Python
// binding, the MeshLab plugins), as closed.hpp is for the closed pipeline:
// they fill OpenInput from their own data and read OpenResult back.
//
// Delaunay variant (default): the lex-min 2-chain Γ with ∂Γ = A in the
// Delaunay complex, a triangulated 3-ball, so every 1-cycle bounds; computed
// by co-tree filling (shared/DESIGN.md §4 Fact 2, cotree.hpp) after the
// triangle order of §1. Čech variant (the paper's §6.2): the triangles whose
// smallest enclosing ball has radius <= `radius`, solved exactly by Alg 4
// (a chain with boundary A) then Alg 3 (the lex-minimal one).
//
// Boundaries (shared/DESIGN.md §6): ordered closed polylines, an unordered
// vertex set (ordered by order_boundary_vertices) or an edge list. A polyline
// segment that is not an edge of the complex is replaced by the shortest path
// (Euclidean length) through the complex's 1-skeleton, searched no farther
// than 4x the segment's length; every such replacement is reported.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "lexfilter/closed.hpp"  // Progress, Topology

namespace lexfilter {

enum class OpenComplex { delaunay, cech };

struct OpenInput {
  const double* points = nullptr;  // (n, 3), row-major
  std::size_t n_points = 0;
  // The boundary, exactly one of the three non-empty (InvalidInputError
  // otherwise, with the Python API's message). Indices are input rows.
  // - closed polylines, each [a, b, c, ..., a] (first vertex repeated):
  std::vector<std::vector<std::int64_t>> boundary;
  // - an unordered vertex set, ordered by order_boundary_vertices:
  std::vector<std::int64_t> boundary_vertices;
  // - (r, 2) edges, row-major (e.g. a MeshLab edge layer); must form cycles:
  std::vector<std::int64_t> boundary_edges;
  OpenComplex complex = OpenComplex::delaunay;
  double radius = 0.0;             // Čech only: radius (input units), > 0
  bool make_manifold = false;      // Delaunay only (not in the engine yet: Error)
  int threads = 0;                 // 0 = the engine's default (threads.hpp)
  // Optional: a Delaunay tetrahedralisation of the points computed elsewhere
  // (another backend, or one kept for many reconstructions), in the input
  // numbering: (t, 4) vertex rows and (t, 4) neighbours, -1 across the hull
  // (delaunay.hpp's layout; rows need not be oriented). Trusted to be
  // Delaunay; checked: index ranges, symmetric neighbours, and (for the
  // filling) one closed hull surface, each hull edge on two hull faces (no
  // cavity: InvalidInputError). When null, the engine triangulates (CGAL).
  const std::int32_t* tetrahedra = nullptr;
  const std::int32_t* neighbors = nullptr;
  std::size_t n_tetrahedra = 0;
  // Delaunay only: also return `chain` (which triangles of the complex form
  // the patch), e.g. for a clean-up run by the caller.
  bool keep_chain = false;
  // Delaunay with `tetrahedra` given: the triangle order as face codes
  // (dual.hpp), as an earlier call returned it in OpenResult::order for the
  // same points and tetrahedra (checked: a permutation of the listed codes),
  // so that many patches on one triangulation sort its triangles once.
  const std::uint32_t* order = nullptr;
  std::size_t n_order = 0;
  bool keep_order = false;  // Delaunay: return the order (OpenResult::order)
};

// A polyline segment (a, b) that was not an edge of the complex, and the
// vertex path a .. b through the 1-skeleton that replaced it.
struct RoutedSegment {
  std::int64_t a = 0;
  std::int64_t b = 0;
  std::vector<std::int64_t> path;  // starts with a, ends with b
};

struct OpenResult {
  // (m, 3) indices into the input points, in the triangle order (smallest
  // first), each row rotated so its smallest vertex comes first. Each
  // face-connected component is coherently oriented and runs the requested
  // boundary in the direction of the given polyline(s) (majority of its
  // boundary edges; a non-orientable component keeps the orientation of its
  // traversal, as the Python pipeline did).
  std::vector<std::int32_t> faces;
  // (r, 2) the boundary actually used, after routing, as directed edges in
  // the order of the polylines (input rows).
  std::vector<std::int64_t> boundary_edges;
  std::vector<RoutedSegment> routed;
  std::int64_t points_used = 0;      // input points on a face
  std::int64_t points_dropped = 0;   // duplicates the triangulation merged
  std::vector<std::int32_t> dropped_points;  // input rows that are not vertices, ascending
  std::int64_t n_tetrahedra = 0;     // finite Delaunay tetrahedra
  std::int64_t n_triangles = 0;      // triangles of the complex (Delaunay or Čech)
  // the mean of the input rows (summed in row order, as NumPy's mean over
  // axis 0), subtracted before triangulating
  double centroid[3] = {0.0, 0.0, 0.0};
  Topology topology;
  bool filling_fallback = false;     // Delaunay: the co-tree peeling stalled (exact core)
  // with keep_chain: per triangle of the dual graph (dual.hpp's listing of
  // the tetrahedralisation, tetrahedron by tetrahedron), 1 iff in the patch
  std::vector<std::uint8_t> chain;
  // with keep_order: the triangle order, face codes smallest first
  std::vector<std::uint32_t> order;
  std::string message;               // one line for the log: complex, faces, boundary, routing
  std::vector<std::pair<std::string, double>> timings;  // seconds per stage, in run order
};

// Orders an unordered set of vertex indices (rows of the (n, 3) points) into
// closed polylines: each vertex is joined to its two nearest neighbours
// within the set, and only mutual choices are kept; the set is accepted when
// every vertex then has exactly two such neighbours (a union of simple
// cycles). Returns the polylines, first vertex repeated at the end, each
// starting at its smallest vertex and going on to the smaller of that
// vertex's two neighbours, in order of their smallest vertex. Duplicates in
// `vertices` count once. What the MeshLab plugin calls on a vertex selection.
//
// Throws InvalidInputError (an index out of [0, n)), BoundaryError (fewer
// than 3 vertices; a vertex without exactly two mutual nearest neighbours:
// "cannot be ordered into a cycle unambiguously", today's message).
// O(k log k) for k vertices (a kd-tree on the set).
std::vector<std::vector<std::int64_t>> order_boundary_vertices(const double* points,
                                                               std::size_t n_points,
                                                               const std::int64_t* vertices,
                                                               std::size_t k);

// Orients a patch as reconstruct_open does: each face-connected component
// (faces joined across the edges they share with exactly one other face) is
// made coherent by one depth-first traversal, then reversed when more of
// its faces run the directed boundary (r edges (a, b), row-major) backwards
// than forwards; each row is then rotated to start at its smallest vertex.
// `faces` (f rows, indices < n, any vertex order) is rewritten in place. O(f + n + r log r).
// `spatial` (optional, f entries): the faces listed in a spatially coherent
// order (a permutation of 0 .. f-1); the result is the same, the traversal
// then reads nearby memory. `threads`: for the loops that allow them (the
// same result for any count). `vertex_rank` (optional, n entries): the
// vertices numbered one to one so that nearby ones are near (the engine's
// Morton numbering); the result is the same, without it the vertices are
// numbered by first appearance along the faces, one pass that no thread shares.
// `spatial_rows` (optional, with `spatial`; 3 f entries): the faces' rows
// already in spatial's order (row p: face spatial[p]); `faces` is then only
// written, not read (what the caller would scatter, and the orientation
// gather back, is not moved twice).
void orient_open_patch(std::int32_t* faces, std::size_t f, const std::int64_t* directed,
                       std::size_t r, std::size_t n, const std::uint32_t* spatial = nullptr,
                       int threads = 1, const std::int32_t* vertex_rank = nullptr,
                       const std::int32_t* spatial_rows = nullptr);

// The open patch. Stages (progress and timings): delaunay (or tetrahedra
// when given: copied and checked), boundary (routing; with the order, as
// face codes, computed meanwhile when threads allow), order, filling
// (co-tree on the face codes: no triangle or dual-edge array is built),
// output, topology; Čech: delaunay (for the points used and
// the dropped duplicates), cech_complex, boundary, order, filling, output,
// topology.
//
// Throws InvalidInputError (NaN/inf points, bad sizes, index out of range,
// not exactly one boundary form, bad radius), DegenerateInputError (fewer
// than 4 points, coplanar), BoundaryError (a polyline not closed, repeating
// a vertex, with fewer than 3 vertices, an edge from a vertex to itself, an
// ambiguous vertex set), NotACycleError (the edges do not form cycles: a
// vertex of odd degree), NotABoundaryError (a segment with no path within 4x
// its length; Čech: no edge, no triangle, or the cycle does not bound at
// this radius). Messages are those of lexfilter/reconstruction/_open.py.
//
// Output is bit-identical for any thread count. Complexity after the
// Delaunay stage: O(F log F) for the order, O(F α(F)) for the filling, a
// bounded Dijkstra per routed segment.
OpenResult reconstruct_open(const OpenInput& input, const Progress& progress = {});

}  // namespace lexfilter
