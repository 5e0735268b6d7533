// Internal pieces of the open pipeline (open.cpp): boundary polylines and
// their routing through a 1-skeleton, the exact filling of the Čech variant,
// the orientation of a patch. Not part of the engine's public API.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lexfilter/open.hpp"

namespace lexfilter::detail {

// Neighbours of a vertex in a 1-skeleton, each at least once (repeats
// allowed): calls visit(w) for every neighbour w of v.
using NeighbourFn = std::function<void(std::int64_t v, const std::function<void(std::int64_t)>&)>;

// The directed segments of the boundary (input rows), checked as
// _open._polylines checks them.
std::vector<std::int64_t> boundary_segments(const OpenInput& input);

// Replaces the segments that are no edges (is_edge false) by shortest paths
// (Dijkstra, Euclidean edge lengths on `points`, bounded by 4x the segment).
// Returns the directed edges; appends the replacements to `routed`.
std::vector<std::int64_t> route_segments(const double* points, std::size_t n,
                                         const std::vector<std::int64_t>& segments,
                                         const std::function<bool(std::int64_t, std::int64_t)>& is_edge,
                                         const NeighbourFn& neighbours,
                                         std::vector<RoutedSegment>& routed);

// Undirected edges (sorted pairs, ascending) of odd multiplicity.
std::vector<std::int64_t> cycle_mod2(const std::vector<std::int64_t>& directed);

// Smallest vertex of odd degree in `edges` (pairs) and that degree, and the
// number of such vertices; count 0 when every degree is even.
struct OddDegree {
  std::int64_t count = 0, vertex = -1, degree = 0;
};
OddDegree odd_degree(const std::vector<std::int64_t>& edges);

// The lex-minimal 2-chain with boundary `cycle` (sorted pairs) among the
// triangles `tri` (rows ascending), columns in `order` (smallest first):
// Alg 1 with V, Alg 4, Alg 3. Returns the chosen triangles in the order.
// Throws NotABoundaryError with lexicographic_minimal_filling's messages.
std::vector<std::int32_t> exact_filling(const std::vector<std::int32_t>& tri,
                                        const std::vector<std::int32_t>& order,
                                        const std::vector<std::int64_t>& cycle);

// _open._orient_patch: coherent orientation per face-connected component,
// each component following the directed boundary by majority, then each row
// rotated to start at its smallest vertex. `faces` rows ascending on entry.
void orient_patch(std::vector<std::int32_t>& faces, const std::vector<std::int64_t>& directed,
                  std::size_t n);

// Python's format(x, ".4g").
std::string format_g4(double x);

}  // namespace lexfilter::detail
