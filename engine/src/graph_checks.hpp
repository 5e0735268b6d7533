// Input checks of the graph passes, with the Python API's messages.
//
// The hot passes check each index as they read it (one predictable branch);
// only when one fails is the whole input examined again here, in the order
// the Python API checks it (edges: negative, then too large; order: the
// same, then not a permutation), so the first problem is the one reported.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "lexfilter/errors.hpp"
#include "lexfilter/lexmincut.hpp"

namespace lexfilter {
namespace detail {

inline void check_vertex_count(std::int64_t n, const char* name = "n_vertices") {
  if (n < 1)
    throw InvalidInputError(std::string("`") + name + "` must be at least 1, got " +
                            std::to_string(n));
  if (n >= (std::int64_t{1} << 31) - 1)
    throw InvalidInputError(std::string("`") + name + "` = " + std::to_string(n) +
                            " exceeds the int32 index range");
}

// `values` must lie in [0, upper): Python's as_index_array messages.
template <class T>
void check_index_range(const T* values, std::size_t count, std::int64_t upper,
                       const char* name) {
  if (count == 0) return;
  const auto [lo, hi] = std::minmax_element(values, values + count);
  if (*lo < 0)
    throw InvalidInputError(std::string("`") + name + "` has a negative index (" +
                            std::to_string(*lo) + ")");
  if (static_cast<std::int64_t>(*hi) >= upper)
    throw InvalidInputError(std::string("`") + name + "` has index " + std::to_string(*hi) +
                            ", out of range for size " + std::to_string(upper));
}

// `order` must be a permutation of 0 .. m-1 (indices already in range).
template <class Rank>
void check_permutation(const Rank* order, std::size_t m, const char* name) {
  std::vector<bool> seen(m, false);
  for (std::size_t i = 0; i < m; ++i) seen[static_cast<std::size_t>(order[i])] = true;
  const auto missing = std::find(seen.begin(), seen.end(), false);
  if (missing != seen.end())
    throw InvalidInputError(std::string("`") + name + "` is not a permutation of range(" +
                            std::to_string(m) + "): index " +
                            std::to_string(missing - seen.begin()) + " is missing");
}

template <class Index, class Rank>
void check_sizes(const OrderedGraph<Index, Rank>& g) {
  check_vertex_count(g.n_vertices);
  if (g.edges.size % 2)
    throw InvalidInputError(std::string("`") + g.edges_name + "` must have shape (m, 2)");
  if (g.order.size != g.n_edges())
    throw InvalidInputError(std::string("`") + g.order_name + "` must rank all " +
                            std::to_string(g.n_edges()) + " simplices, got length " +
                            std::to_string(g.order.size));
}

// Called when a pass met a bad index or a repeated rank: throws the first
// problem of the input, in the Python API's order of checks.
template <class Index, class Rank>
[[noreturn]] __attribute__((noinline, cold)) void throw_graph_error(
    const OrderedGraph<Index, Rank>& g) {
  check_index_range(g.edges.data, g.edges.size, g.n_vertices, g.edges_name);
  check_index_range(g.order.data, g.order.size, static_cast<std::int64_t>(g.order.size),
                    g.order_name);
  check_permutation(g.order.data, g.order.size, g.order_name);
  throw Error("internal error: a graph pass rejected an input its checks accept");
}

}  // namespace detail
}  // namespace lexfilter
