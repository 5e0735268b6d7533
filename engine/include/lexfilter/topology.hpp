// Topology of a triangle mesh given as vertex-index triples
// (lexfilter/reconstruction/_topology.py: SurfaceTopology, pinches).
//
// `surface_topology` itself (the counts) is declared in closed.hpp, next to
// the Topology struct it fills; this header adds where the pinches are, for
// the clean-ups (manifold.hpp) and for the tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lexfilter/closed.hpp"

namespace lexfilter {

// Everything one pass over the corners finds.
struct SurfaceAnalysis {
  std::int64_t n = 0;          // largest vertex + 1 (vertex numbers are 0 .. n - 1)
  std::int64_t n_edges = 0;
  std::int64_t boundary = 0;   // edges in exactly one face
  std::int64_t n_used = 0;     // vertices in a face
  std::int64_t nm_vertices = 0;  // vertices in two or more fans not on an edge in three or more
  std::int64_t components = -1;  // face-connected components (-1 unless asked for)
  std::int64_t loops = -1;       // boundary components (-1 unless asked for)
  bool oriented = true;
  // keys a * n + b (a < b) of the edges in three or more faces, increasing
  std::vector<std::int64_t> nm_keys;
  // `vertices`: the vertex numbers of `fans` / `on_nm` entries, ascending;
  // empty when they are indexed by the vertex itself (0 .. n - 1)
  std::vector<std::int64_t> vertices;
  std::vector<std::int64_t> fans;    // corner fans around each vertex
  std::vector<std::uint8_t> on_nm;   // on an edge in three or more faces
  // per edge in key order, the face of its first directed edge d = k * f + face
  std::vector<std::int64_t> edge_face;
  // (f,) a representative face of each face's component (its own root); empty
  // unless components were asked for
  std::vector<std::int64_t> face_root;
};

// One counting sort of the 3 m corners by vertex (two levels: buckets of
// 1024 vertices, then each bucket in a buffer that stays in cache) and one
// pass over the vertices; union-finds over faces (components) and boundary
// vertices (loops) only when `components`. Faces that repeat a vertex go
// through a pass over the directed edges sorted by key instead (today's
// rules for them). A few faces spread over far wider vertex numbers are
// renumbered first (monotone, so every order is kept): O(m log m) then.
// `threads` as stage_threads(threads, m): the sort's chunks of faces, the
// ranges of buckets of the vertex pass and the face unions run on them;
// the result is the same for every count.
// Throws InvalidInputError for a negative vertex index. O(m + n) otherwise.
SurfaceAnalysis analyse_surface(const std::int64_t* faces, std::size_t m, bool components,
                                int threads = 0);
SurfaceAnalysis analyse_surface(const std::int32_t* faces, std::size_t m, bool components,
                                int threads = 0);

// The counts of SurfaceTopology (the int32 overload is in closed.hpp): the
// pass of analyse_surface without its per-vertex and per-edge arrays.
Topology surface_topology(const std::int64_t* faces, std::size_t m, int threads = 0);

// Non-manifold edges (k, 2) (a < b, increasing) and the pinched vertices not
// on them (ascending): pinches() of _topology.py.
struct Pinches {
  std::vector<std::int64_t> edges;     // row-major (k, 2)
  std::vector<std::int64_t> vertices;
};
Pinches pinches(const std::int64_t* faces, std::size_t m, int threads = 0);
Pinches pinches(const std::int32_t* faces, std::size_t m, int threads = 0);
Pinches pinches_of(const SurfaceAnalysis& a);

}  // namespace lexfilter
