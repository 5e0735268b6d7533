// Co-tree filling (cotree.hpp): spanning tree, edge ids, peeling, exact fallback.
#include "lexfilter/cotree.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "lexfilter/errors.hpp"
#include "lexfilter/large_array.hpp"
#include "graph_checks.hpp"
#include "parallel.hpp"
#include "pipelined_pass.hpp"

namespace lexfilter {
namespace {

constexpr const char* kNotBall = " (is the complex a 3-ball, and the input a cycle?)";

// A co-tree of the whole complex whose boundary map is not injective holds a
// 2-cycle that bounds no set of tetrahedra (H2 != 0, as around a cavity).
// Then the chains with a given boundary are Γ0 + ∂(tetrahedra) + those
// cycles. The lex-minimal one still lies on the co-tree of T* (a T*
// triangle is the largest of its fundamental cut), so the dual-graph route
// takes the least of its solution plus the co-tree's 2-cycles (fill_core,
// given the triangles' ranks); where no ranks are at hand (a search over
// Γ0's coset only), refused, not a silently non-minimal filling.
[[noreturn]] void throw_two_cycle(std::size_t n_triangles) {
  throw InvalidInputError(
      "the complex is not a 3-ball: " + std::to_string(n_triangles) +
      " of its triangles form a closed surface that bounds no set of its tetrahedra (a "
      "cavity), which a filling grown from a region's solution cannot see; the open patch "
      "needs a triangulated 3-ball (a Delaunay triangulation is one), the dual-graph "
      "filling (cotree_filling) and the matrix route (lexicographic_minimal_filling) take "
      "any complex");
}

inline void sort3(std::int32_t& a, std::int32_t& b, std::int32_t& c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
}

std::string pair_text(const std::int64_t* pair) {
  return "[" + std::to_string(pair[0]) + ", " + std::to_string(pair[1]) + "]";
}

// Edge ids of the f rows (`vertices(t, q)`: the three vertices of row t;
// slot 3t + j: (a,b), (a,c), (b,c) of the row's rank-sorted vertices) and of
// the cycle edges (-1 for a pair that is no edge of these rows). Vertices are
// renumbered by their first appearance, and edges are numbered by theirs, in
// one pass over the rows: each vertex keeps the distinct upper ends seen so
// far (with their ids) in a segment sized by its slot count, searched
// linearly (a Delaunay vertex has a few dozen edges at most). Rows that come
// in a spatially coherent order give coherent ranks and edge ids, which is
// what the peeling's speed depends on.
template <class Vertices>
std::int64_t edge_ids(const Vertices& vertices, std::size_t f, std::int64_t n_points,
                      const std::int64_t* cyc, std::size_t r, std::int32_t* eid,
                      std::int64_t* cycle_ids) {
  LargeArray<std::int32_t> rank(static_cast<std::size_t>(n_points), -1);
  LargeArray<std::int32_t> q(3 * f);  // the rows' ranks, sorted
  std::int32_t nr = 0;
  for (std::size_t t = 0; t < f; ++t) {
    std::int32_t row[3];
    vertices(t, row);
    std::int32_t* x = q.data() + 3 * t;
    for (int j = 0; j < 3; ++j) {
      std::int32_t& k = rank[static_cast<std::size_t>(row[j])];
      if (k < 0) k = nr++;
      x[j] = k;
    }
    sort3(x[0], x[1], x[2]);
  }
  // segment of each lower end: as many entries as slots have it as lower end
  LargeArray<std::int64_t> start(static_cast<std::size_t>(nr) + 1, 0);
  for (std::size_t t = 0; t < f; ++t) {
    start[q[3 * t] + 1] += 2;
    start[q[3 * t + 1] + 1] += 1;
  }
  for (std::int32_t v = 0; v < nr; ++v) start[v + 1] += start[v];
  struct Entry {
    std::int32_t upper, id;
  };
  LargeArray<Entry> entry(3 * f);
  LargeArray<std::int32_t> used(static_cast<std::size_t>(nr), 0);
  std::int32_t n_edges = 0;
  auto id_of = [&](std::int32_t lo, std::int32_t hi) {
    Entry* e = entry.data() + start[lo];
    const std::int32_t k = used[lo];
    for (std::int32_t i = 0; i < k; ++i)
      if (e[i].upper == hi) return e[i].id;
    e[k] = Entry{hi, n_edges};
    used[lo] = k + 1;
    return n_edges++;
  };
  for (std::size_t t = 0; t < f; ++t) {
    const std::int32_t a = q[3 * t], b = q[3 * t + 1], c = q[3 * t + 2];
    eid[3 * t] = id_of(a, b);
    eid[3 * t + 1] = id_of(a, c);
    eid[3 * t + 2] = id_of(b, c);
  }
  for (std::size_t j = 0; j < r; ++j) {
    cycle_ids[j] = -1;
    const std::int64_t u = cyc[2 * j], v = cyc[2 * j + 1];
    if (!(u >= 0 && v >= 0 && u < n_points && v < n_points && rank[u] >= 0 && rank[v] >= 0))
      continue;
    const std::int32_t lo = std::min(rank[u], rank[v]), hi = std::max(rank[u], rank[v]);
    const Entry* e = entry.data() + start[lo];
    for (std::int32_t i = 0; i < used[lo]; ++i)
      if (e[i].upper == hi) cycle_ids[j] = e[i].id;
  }
  return n_edges;
}

// Peels the triangles flagged in `alive` (cleared for each one peeled),
// setting chain[t] for those with coefficient 1; `cyc` (per edge) comes in
// as the cycle and leaves as what the peeled triangles do not explain.
// Per edge, in one int32 pair (one cache line per visit): the number of
// alive triangles on it and the current cycle bit, packed as 2 count + bit,
// and the XOR of the alive triangles' ids, so that a free edge (count 1)
// names its triangle without adjacency lists. Returns the number peeled.
std::int64_t peel(const std::int32_t* eid, std::size_t f, std::uint8_t* alive,
                  std::uint8_t* cyc, std::int64_t n_edges, std::int64_t max_steps,
                  std::uint8_t* chain) {
  LargeArray<std::int32_t> state(2 * static_cast<std::size_t>(n_edges));
  for (std::int64_t e = 0; e < n_edges; ++e) {
    state[2 * e] = cyc[e];
    state[2 * e + 1] = 0;
  }
  for (std::size_t t = 0; t < f; ++t) {
    if (!alive[t]) continue;
    for (int k = 0; k < 3; ++k) {
      const std::int32_t e = eid[3 * t + k];
      state[2 * e] += 2;
      state[2 * e + 1] ^= static_cast<std::int32_t>(t);
    }
  }
  // an edge is pushed at most once per time its count drops to 1: at most
  // once in all (counts only decrease), so n_edges entries suffice
  LargeArray<std::int32_t> stack(static_cast<std::size_t>(n_edges));
  std::int64_t sp = 0;
  for (std::int64_t e = 0; e < n_edges; ++e)
    if ((state[2 * e] >> 1) == 1) stack[sp++] = static_cast<std::int32_t>(e);
  std::int64_t steps = 0;
  while (sp > 0 && (max_steps < 0 || steps < max_steps)) {
    const std::int32_t e = stack[--sp];
    if ((state[2 * e] >> 1) != 1) continue;
    const std::int32_t t = state[2 * e + 1];
    ++steps;
    const std::int32_t c = state[2 * e] & 1;
    if (c) chain[t] = 1;
    alive[t] = 0;
    for (int k = 0; k < 3; ++k) {
      const std::int32_t e2 = eid[3 * static_cast<std::size_t>(t) + k];
      const std::int32_t w = (state[2 * e2] - 2) ^ c;
      state[2 * e2] = w;
      state[2 * e2 + 1] ^= t;
      if ((w >> 1) == 1) stack[sp++] = e2;
    }
  }
  for (std::int64_t e = 0; e < n_edges; ++e) cyc[e] = state[2 * e] & 1;
  return steps;
}

// Sorted symmetric difference of two sorted index lists.
void xor_into(std::vector<std::int32_t>& acc, const std::int32_t* b, std::size_t nb,
              std::vector<std::int32_t>& scratch) {
  scratch.clear();
  std::set_symmetric_difference(acc.begin(), acc.end(), b, b + nb, std::back_inserter(scratch));
  acc.swap(scratch);
}

// The place in the triangle order of each co-tree row (k entries), built
// only when a 2-cycle asks for it.
using RowRanks = std::function<std::vector<std::int64_t>()>;

// gamma (over the core columns) replaced by the lex-least of gamma + any sum
// of the 2-cycles: the cycles brought to distinct tops (the column of
// largest rank), then from the highest top down each cycle added where gamma
// holds its top. Adding one changes nothing above its top, so no top is
// left in gamma and any other sum would bring back its highest top.
void least_with_cycles(std::vector<std::vector<std::int32_t>>& cycles,
                       const std::vector<std::int32_t>& core, const std::int64_t* rank,
                       std::vector<std::uint8_t>& gamma, std::vector<std::int32_t>& scratch) {
  const auto top = [&](const std::vector<std::int32_t>& z) {
    return *std::max_element(z.begin(), z.end(), [&](std::int32_t a, std::int32_t b) {
      return rank[core[std::size_t(a)]] < rank[core[std::size_t(b)]];
    });
  };
  std::vector<std::pair<std::int32_t, std::vector<std::int32_t>>> basis;  // (top, cycle)
  for (std::vector<std::int32_t>& z : cycles) {
    for (;;) {
      if (z.empty()) break;
      const std::int32_t t = top(z);
      auto same = std::find_if(basis.begin(), basis.end(),
                               [t](const auto& b) { return b.first == t; });
      if (same == basis.end()) {
        basis.emplace_back(t, std::move(z));
        break;
      }
      xor_into(z, same->second.data(), same->second.size(), scratch);
    }
  }
  std::sort(basis.begin(), basis.end(), [&](const auto& x, const auto& y) {
    return rank[core[std::size_t(x.first)]] > rank[core[std::size_t(y.first)]];
  });
  for (const auto& [t, z] : basis)
    if (gamma[std::size_t(t)])
      for (const std::int32_t j : z) gamma[std::size_t(j)] ^= 1;
}

// The exact finish on the triangles left by peeling (the chain is unique
// there in a 3-ball): the paper's Alg 1 on the core's boundary matrix (rows = the core's
// edges by increasing id, columns = the core triangles by increasing index;
// V tracked), then Alg 4 on the cycle. The same steps, in the same order, as
// lexfilter.core's reduce_boundary_matrix + find_chain_with_boundary.
// whole: the rows are a co-tree of the whole complex, where a column that
// reduces to zero (a 2-cycle among them, its V column) means the complex is
// no 3-ball: with row_ranks the chain becomes the lex-least of itself plus
// those 2-cycles, without them that is refused (throw_two_cycle).
void fill_core(const std::int32_t* eid, std::size_t f, const std::uint8_t* alive,
               const std::uint8_t* cyc, std::int64_t n_edges, bool whole,
               const RowRanks* row_ranks, std::uint8_t* chain) {
  std::vector<std::int32_t> core;
  for (std::size_t t = 0; t < f; ++t)
    if (alive[t]) core.push_back(static_cast<std::int32_t>(t));
  std::vector<std::int32_t> row_of(static_cast<std::size_t>(n_edges), -1);
  for (std::int32_t t : core)
    for (int k = 0; k < 3; ++k) row_of[eid[3 * t + k]] = 0;
  std::int32_t n_rows = 0;
  std::int64_t cycle_total = 0, cycle_on_core = 0;
  for (std::int64_t e = 0; e < n_edges; ++e) {
    cycle_total += cyc[e];
    if (row_of[e] >= 0) {
      row_of[e] = n_rows++;
      cycle_on_core += cyc[e];
    }
  }
  if (cycle_total != cycle_on_core)
    throw NotACycleError("`cycle_edges` does not bound: " +
                         std::to_string(cycle_total - cycle_on_core) +
                         " edge(s) of the cycle are left over outside the unpeeled core" +
                         kNotBall);
  const std::size_t n_cols = core.size();
  // R and V as arenas in column order (columns left of j are final)
  std::vector<std::int64_t> r_ptr(n_cols + 1, 0), v_ptr(n_cols + 1, 0);
  std::vector<std::int32_t> r_buf, v_buf;
  std::vector<std::int32_t> pivot_of_row(static_cast<std::size_t>(n_rows), -1);
  std::vector<std::int32_t> ra, va, scratch;
  std::vector<std::vector<std::int32_t>> two_cycles;  // core columns, ascending
  for (std::size_t j = 0; j < n_cols; ++j) {
    const std::int32_t t = core[j];
    ra = {row_of[eid[3 * t]], row_of[eid[3 * t + 1]], row_of[eid[3 * t + 2]]};
    std::sort(ra.begin(), ra.end());
    va = {static_cast<std::int32_t>(j)};
    while (!ra.empty()) {
      const std::int32_t k = pivot_of_row[ra.back()];
      if (k < 0) break;
      xor_into(ra, r_buf.data() + r_ptr[k], r_ptr[k + 1] - r_ptr[k], scratch);
      xor_into(va, v_buf.data() + v_ptr[k], v_ptr[k + 1] - v_ptr[k], scratch);
    }
    r_buf.insert(r_buf.end(), ra.begin(), ra.end());
    v_buf.insert(v_buf.end(), va.begin(), va.end());
    r_ptr[j + 1] = static_cast<std::int64_t>(r_buf.size());
    v_ptr[j + 1] = static_cast<std::int64_t>(v_buf.size());
    if (!ra.empty()) {
      pivot_of_row[ra.back()] = static_cast<std::int32_t>(j);
    } else if (whole) {  // va: the columns of a 2-cycle
      if (!row_ranks) throw_two_cycle(va.size());
      two_cycles.push_back(va);
    }
  }
  // Alg 4: sweep the cycle from the top row down
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(n_rows), 0);
  for (std::int64_t e = 0; e < n_edges; ++e)
    if (row_of[e] >= 0 && cyc[e]) mask[row_of[e]] = 1;
  std::vector<std::uint8_t> gamma(n_cols, 0);
  for (std::int32_t i = n_rows - 1; i >= 0; --i) {
    if (!mask[i]) continue;
    const std::int32_t k = pivot_of_row[i];
    if (k < 0)
      throw NotACycleError("`cycle_edges` does not bound: the " + std::to_string(cycle_on_core) +
                           " cycle edge(s) left on the unpeeled core of " +
                           std::to_string(n_cols) + " triangles bound no chain there" +
                           kNotBall);
    for (std::int64_t p = r_ptr[k]; p < r_ptr[k + 1]; ++p) mask[r_buf[p]] ^= 1;
    for (std::int64_t p = v_ptr[k]; p < v_ptr[k + 1]; ++p) gamma[v_buf[p]] ^= 1;
  }
  if (!two_cycles.empty())
    least_with_cycles(two_cycles, core, (*row_ranks)().data(), gamma, scratch);
  for (std::size_t j = 0; j < n_cols; ++j)
    if (gamma[j]) chain[core[j]] = 1;
}

// The chain on the k co-tree rows N (`row_vertices(t, q)`: the vertices of
// row t), from edge ids, peeling and, when peeling stalls, the exact finish:
// chain_n[t] = 1 iff row t is in Γ (k entries, zeroed by the caller). The
// complex's f triangles (`all_vertices`) serve the error messages only.
// whole: the rows are the co-tree of a spanning tree of the whole complex's
// dual graph (a 2-cycle among them: fill_core, with row_ranks when that tree
// is T*). Peeling never removes a triangle of a 2-cycle (each of its edges
// has two of them), so such a cycle always reaches the exact finish.
// Fills info's n_cotree, n_edges, n_peeled, n_core, fallback.
template <class RowVertices, class AllVertices>
void fill_cotree(const RowVertices& row_vertices, std::size_t k,
                 const AllVertices& all_vertices, std::size_t f, std::int64_t n_points,
                 View<std::int64_t> cycle_edges, std::int64_t max_peel_steps, bool whole,
                 const RowRanks* row_ranks, CotreeInfo& info, std::uint8_t* chain_n) {
  info.n_cotree = static_cast<std::int64_t>(k);
  const std::size_t r = cycle_edges.size / 2;
  LargeArray<std::int32_t> eid(3 * k);
  std::vector<std::int64_t> cycle_ids(r);
  info.n_edges = edge_ids(row_vertices, k, n_points, cycle_edges.data, r, eid.data(),
                          cycle_ids.data());
  std::vector<std::size_t> missing;
  for (std::size_t j = 0; j < r; ++j)
    if (cycle_ids[j] < 0) missing.push_back(j);
  if (!missing.empty()) {
    // in a 3-ball every edge lies on some N-triangle: tell a pair that is
    // no edge at all from one that lies only on tree triangles
    std::vector<std::int64_t> pairs;
    for (std::size_t j : missing) {
      pairs.push_back(cycle_edges[2 * j]);
      pairs.push_back(cycle_edges[2 * j + 1]);
    }
    std::vector<std::int64_t> ids(missing.size());
    LargeArray<std::int32_t> all_eid(3 * f);
    edge_ids(all_vertices, f, n_points, pairs.data(), missing.size(), all_eid.data(),
             ids.data());
    std::vector<std::size_t> absent;
    for (std::size_t i = 0; i < missing.size(); ++i)
      if (ids[i] < 0) absent.push_back(missing[i]);
    if (!absent.empty())
      throw NotABoundaryError("`cycle_edges` has " + std::to_string(absent.size()) +
                              " edge(s) that are not edges of any triangle (first: " +
                              pair_text(cycle_edges.data + 2 * absent[0]) + ", row " +
                              std::to_string(absent[0]) +
                              "); the cycle cannot bound in this complex");
    throw NotACycleError("`cycle_edges` does not bound: " + std::to_string(missing.size()) +
                         " of its edges lie only on triangles of the spanning tree (first: " +
                         pair_text(cycle_edges.data + 2 * missing[0]) +
                         "); the complex is not a 3-ball");
  }
  LargeArray<std::uint8_t> cyc(static_cast<std::size_t>(info.n_edges), 0);
  for (std::size_t j = 0; j < r; ++j) cyc[cycle_ids[j]] ^= 1;  // Z/2: twice cancels
  LargeArray<std::uint8_t> alive(k, 1);
  info.n_peeled = peel(eid.data(), k, alive.data(), cyc.data(), info.n_edges,
                       max_peel_steps, chain_n);
  info.n_core = info.n_cotree - info.n_peeled;
  info.fallback = info.n_core > 0;
  if (info.fallback) {
    fill_core(eid.data(), k, alive.data(), cyc.data(), info.n_edges, whole, row_ranks,
              chain_n);
  } else {
    std::int64_t left = 0;
    for (std::int64_t e = 0; e < info.n_edges; ++e) left += cyc[e];
    if (left)
      throw NotACycleError("`cycle_edges` does not bound: after filling, " +
                           std::to_string(left) + " edge(s) of the cycle are left over" +
                           kNotBall);
  }
}

// The checks every filling makes of its f triangles and the cycle's edges.
void check_filling_input(std::size_t f, View<std::int64_t> cycle_edges) {
  if (f == 0) throw InvalidInputError("`triangles` is empty");
  if (f >= (std::size_t{1} << 31) / 3)
    throw InvalidInputError(std::to_string(f) + " triangles exceed the int32 index range");
  if (cycle_edges.size % 2) throw InvalidInputError("`cycle_edges` must be vertex pairs");
}

}  // namespace

template <class Index, class Rank>
CotreeInfo cotree_filling(const OrderedGraph<Index, Rank>& dual, View<Index> triangles,
                          View<std::int64_t> cycle_edges, std::int64_t max_peel_steps,
                          std::uint8_t* chain) {
  detail::check_sizes(dual);
  const std::size_t f = dual.n_edges();
  if (triangles.size != 3 * f)
    throw InvalidInputError("`triangles` (" + std::to_string(triangles.size / 3) +
                            " rows) and `dual_edges` (" + std::to_string(f) +
                            " rows) must have one row per triangle");
  check_filling_input(f, cycle_edges);
  detail::check_index_range(triangles.data, triangles.size, (std::int64_t{1} << 31) - 1,
                            "triangles");
  std::int64_t n_points = 0;
  for (std::size_t t = 0; t < f; ++t) {
    const Index a = triangles[3 * t], b = triangles[3 * t + 1], c = triangles[3 * t + 2];
    if (a == b || b == c || a == c)
      throw InvalidInputError("`triangles` is not simplicial: triangle " + std::to_string(t) +
                              " [" + std::to_string(a) + ", " + std::to_string(b) + ", " +
                              std::to_string(c) + "] repeats a vertex");
    n_points = std::max<std::int64_t>(n_points, std::max({a, b, c}));
  }
  ++n_points;
  for (std::size_t i = 0; i < cycle_edges.size; ++i)
    if (cycle_edges[i] < 0)
      throw InvalidInputError("`cycle_edges` has a negative index (" +
                              std::to_string(cycle_edges[i]) + ")");

  CotreeInfo info;
  {
    LargeArray<std::uint8_t> in_tree(f);
    info.n_tree = maximum_spanning_forest_mask(dual, in_tree.data());
    std::memset(chain, 0, f);
    // only the co-tree triangles N carry the chain (Fact 2)
    std::vector<std::int32_t> rows;
    rows.reserve(f - static_cast<std::size_t>(info.n_tree));
    for (std::size_t t = 0; t < f; ++t)
      if (!in_tree[t]) rows.push_back(static_cast<std::int32_t>(t));
    in_tree = LargeArray<std::uint8_t>();
    const auto row_vertices = [&](std::size_t t, std::int32_t* q) {
      const Index* row = triangles.data + 3 * static_cast<std::size_t>(rows[t]);
      for (int j = 0; j < 3; ++j) q[j] = static_cast<std::int32_t>(row[j]);
    };
    const auto all_vertices = [&](std::size_t t, std::int32_t* q) {
      const Index* row = triangles.data + 3 * t;
      for (int j = 0; j < 3; ++j) q[j] = static_cast<std::int32_t>(row[j]);
    };
    LargeArray<std::uint8_t> chain_n(rows.size(), 0);
    // the rows' places in the order, for a complex with a cavity only
    const RowRanks row_ranks = [&] {
      std::vector<std::int64_t> place(f);
      for (std::size_t q = 0; q < f; ++q) place[std::size_t(dual.order[q])] = std::int64_t(q);
      std::vector<std::int64_t> ranks(rows.size());
      for (std::size_t t = 0; t < rows.size(); ++t) ranks[t] = place[std::size_t(rows[t])];
      return ranks;
    };
    fill_cotree(row_vertices, rows.size(), all_vertices, f, n_points, cycle_edges,
                max_peel_steps, true, &row_ranks, info, chain_n.data());
    for (std::size_t t = 0; t < rows.size(); ++t)
      if (chain_n[t]) chain[rows[t]] = 1;
  }
  return info;
}

template CotreeInfo cotree_filling(const OrderedGraph<std::int32_t, std::int32_t>&,
                                   View<std::int32_t>, View<std::int64_t>, std::int64_t,
                                   std::uint8_t*);
template CotreeInfo cotree_filling(const OrderedGraph<std::int32_t, std::int64_t>&,
                                   View<std::int32_t>, View<std::int64_t>, std::int64_t,
                                   std::uint8_t*);
template CotreeInfo cotree_filling(const OrderedGraph<std::int64_t, std::int32_t>&,
                                   View<std::int64_t>, View<std::int64_t>, std::int64_t,
                                   std::uint8_t*);
template CotreeInfo cotree_filling(const OrderedGraph<std::int64_t, std::int64_t>&,
                                   View<std::int64_t>, View<std::int64_t>, std::int64_t,
                                   std::uint8_t*);

namespace {

// Disjoint sets that also keep, per element, its parity x ⊕ x_root of a
// labelling x of the elements (x_u ⊕ x_v fixed along every union). One int32
// cell per element: a non-root holds 2 parent + parity to the parent, a root
// -1 - rank. Path halving keeps the parities (a skipped step adds its bit).
class ParitySets {
 public:
  // Precondition: n < 2^30.
  explicit ParitySets(std::size_t n) : cells_(n, -1) {}

  // The root of x; par = x's parity relative to it.
  std::int32_t find(std::int32_t x, std::uint32_t& par) {
    std::int32_t* c = cells_.data();
    std::uint32_t q = 0;
    for (;;) {
      const std::int32_t cx = c[x];
      if (cx < 0) break;
      const std::int32_t p = cx >> 1;
      const std::int32_t cp = c[p];
      if (cp < 0) {
        q ^= std::uint32_t(cx) & 1u;
        x = p;
        break;
      }
      const std::int32_t g = cp >> 1;
      const std::int32_t bit = (cx ^ cp) & 1;
      c[x] = (g << 1) | bit;
      q ^= std::uint32_t(bit);
      x = g;
    }
    par = q;
    return x;
  }

  // Makes p the parent of the root x, x's parity relative to it par, as a
  // link would but without ranks: for a forest built edge by edge (each
  // element given at most one parent, no cycle), on any number of threads
  // (each call writes x's own cell). point_all_at_roots() then flattens it.
  void set_parent(std::int32_t x, std::int32_t p, std::uint32_t par) {
    cells_[x] = (p << 1) | std::int32_t(par);
  }

  // Points every element straight at its root with its parity relative to
  // it: for each element, a walk up to the root, then a second walk that
  // points every element on the way at it. Ranges of elements on the
  // threads, in place: a walk soon meets an element already pointed at its
  // root, so each element is walked past about once. A cell read while
  // another thread writes it is its old or its new word, both an ancestor
  // at its parity (atomic loads and stores, relaxed), and every element
  // ends at its one root and parity: the same result on any number of
  // threads. O(n) on a forest whose paths are walked once.
  void point_all_at_roots(int threads) {
    std::int32_t* c = cells_.data();
    const auto load = [c](std::int32_t x) { return __atomic_load_n(c + x, __ATOMIC_RELAXED); };
    detail::for_each_range(threads, std::size_t(std::max(1, threads)) * 4, cells_.size(),
                           [&](std::size_t, std::size_t first, std::size_t last) {
      for (std::size_t x = first; x < last; ++x) {
        const std::int32_t cx = load(std::int32_t(x));
        if (cx < 0) continue;
        std::int32_t root = cx >> 1;
        std::int32_t par = cx & 1;
        for (std::int32_t cr = load(root); cr >= 0; cr = load(root)) {
          par ^= cr & 1;
          root = cr >> 1;
        }
        // x and its ancestors below root's children, at their parities
        std::int32_t y = std::int32_t(x), cy = cx;
        while ((cy >> 1) != root) {
          __atomic_store_n(c + y, (root << 1) | par, __ATOMIC_RELAXED);
          par ^= cy & 1;
          y = cy >> 1;
          cy = load(y);
        }
      }
    });
  }

  // The root of x and x's parity relative to it when every element points
  // at its root (after point_all_at_roots, before any link).
  std::int32_t flat_root(std::int32_t x, std::uint32_t& par) const {
    const std::int32_t c = cells_[x];
    par = c < 0 ? 0u : std::uint32_t(c) & 1u;
    return c < 0 ? x : c >> 1;
  }

  // Unite two distinct roots whose labels differ by d (x_ra ⊕ x_rb = d), by rank.
  void link(std::int32_t ra, std::int32_t rb, std::uint32_t d) {
    std::int32_t* c = cells_.data();
    const std::int32_t ka = -1 - c[ra], kb = -1 - c[rb];
    if (ka < kb) {
      c[ra] = (rb << 1) | std::int32_t(d);
    } else {
      c[rb] = (ra << 1) | std::int32_t(d);
      if (ka == kb) c[ra] = -2 - ka;
    }
  }

  void prefetch(std::int32_t x) const { __builtin_prefetch(cells_.data() + x, 1); }
  void prefetch_parent(std::int32_t x) const {
    const std::int32_t p = cells_[x];
    if (p >= 0) __builtin_prefetch(cells_.data() + (p >> 1), 1);
  }

 private:
  LargeArray<std::int32_t> cells_;
};

// The listed code of the face of tetrahedron i opposite its vertex k: 4 i + k
// unless the neighbour across it has the smaller index.
inline FaceCode listed_code(const Index* neighbors, std::size_t i, unsigned k) {
  const Index j = neighbors[4 * i + k];
  if (j < 0 || std::size_t(j) > i) return FaceCode(4 * i + k);
  const Index* back = neighbors + 4 * std::size_t(j);
  unsigned l = 0;
  while (l < 3 && std::size_t(back[l]) != i) ++l;
  return FaceCode(4 * std::size_t(j) + l);
}

// Whether tetrahedron q may meet the triangle (c, a, b): false only when
// one of the triangle's plane, or one of the three planes through an edge
// perpendicular to it, has all four vertices strictly (beyond a relative
// margin) on the side away from the triangle. A superset of the tetrahedra
// that meet it, which is all the caller needs.
bool may_meet(const double* points, const Index* q, const double* c, const double* a,
              const double* b) {
  double u[3], v[3], n[3];
  for (int k = 0; k < 3; ++k) {
    u[k] = a[k] - c[k];
    v[k] = b[k] - c[k];
  }
  n[0] = u[1] * v[2] - u[2] * v[1];
  n[1] = u[2] * v[0] - u[0] * v[2];
  n[2] = u[0] * v[1] - u[1] * v[0];
  const double* corner[3] = {c, a, b};
  double scale = 0.0;
  for (int k = 0; k < 3; ++k) scale = std::max({scale, std::fabs(u[k]), std::fabs(v[k])});
  const double nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  const double margin = 1e-9 * scale;
  const auto separates = [&](const double* m, const double* at, double mlen) {
    bool above = true, below = true;
    for (int i = 0; i < 4; ++i) {
      const double* p = points + 3 * std::size_t(q[i]);
      const double d = m[0] * (p[0] - at[0]) + m[1] * (p[1] - at[1]) + m[2] * (p[2] - at[2]);
      above &= d > margin * mlen;
      below &= d < -margin * mlen;
    }
    return above || below;
  };
  if (nn == 0.0) return true;  // a flat cone triangle: keep the tetrahedron
  if (separates(n, c, nn)) return false;
  for (int e = 0; e < 3; ++e) {
    const double* p0 = corner[e];
    const double* p1 = corner[(e + 1) % 3];
    const double* r = corner[(e + 2) % 3];
    double w[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]}, m[3];
    m[0] = n[1] * w[2] - n[2] * w[1];
    m[1] = n[2] * w[0] - n[0] * w[2];
    m[2] = n[0] * w[1] - n[1] * w[0];
    const double side = m[0] * (r[0] - p0[0]) + m[1] * (r[1] - p0[1]) + m[2] * (r[2] - p0[2]);
    if (side > 0)
      for (double& x : m) x = -x;  // m points away from the triangle
    const double mlen = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    bool out = true;
    for (int i = 0; i < 4; ++i) {
      const double* pt = points + 3 * std::size_t(q[i]);
      const double d = m[0] * (pt[0] - p0[0]) + m[1] * (pt[1] - p0[1]) + m[2] * (pt[2] - p0[2]);
      out &= d > margin * mlen;
    }
    if (out) return false;
  }
  return true;
}

// n copies of value, written on the threads (the arrays of a tetrahedron
// each: 25 MB at 1M points)
LargeArray<std::int32_t> filled(std::size_t n, std::int32_t value, int threads) {
  LargeArray<std::int32_t> a(n);
  detail::for_each_index(threads, n, [&](std::size_t i) { a[i] = value; }, 1 << 16);
  return a;
}

// Adds to the region (local, region) the tetrahedra that may meet the cone
// over the cycle from the centroid of its vertices (a 2-chain of space with
// boundary A: the triangles (centroid, a, b) over its edges), found per
// cone triangle breadth first across faces from the tetrahedra at a
// (at_vertex[slot[a]]). The tetrahedra at the cycle's vertices are already
// in the region.
void add_cone(const double* points, const Index* tetrahedra, const Index* neighbors,
              std::size_t n_tets, View<std::int64_t> cycle_edges, std::size_t n_points,
              const std::vector<std::int32_t>& slot,
              const std::vector<std::vector<std::int32_t>>& at_vertex,
              LargeArray<std::int32_t>& local, std::vector<std::int32_t>& region, int threads) {
  const std::size_t r = cycle_edges.size / 2;
  double c[3] = {0.0, 0.0, 0.0};
  std::size_t nv = 0;
  for (std::size_t i = 0; i < cycle_edges.size; ++i) {
    const std::int64_t v = cycle_edges[i];
    if (v < 0 || std::uint64_t(v) >= n_points) return;
    for (int k = 0; k < 3; ++k) c[k] += points[3 * std::size_t(v) + k];
    ++nv;
  }
  for (int k = 0; k < 3; ++k) c[k] /= double(nv);
  // the cone triangle that visited each tetrahedron last
  LargeArray<std::int32_t> stamp = filled(n_tets, -1, threads);
  std::vector<std::int32_t> queue;
  for (std::size_t e = 0; e < r; ++e) {
    const std::size_t ia = std::size_t(cycle_edges[2 * e]);
    const double* a = points + 3 * ia;
    const double* b = points + 3 * std::size_t(cycle_edges[2 * e + 1]);
    queue.clear();
    for (std::int32_t i : at_vertex[std::size_t(slot[ia])]) {
      stamp[std::size_t(i)] = std::int32_t(e);
      queue.push_back(i);
    }
    for (std::size_t h = 0; h < queue.size(); ++h) {
      const std::size_t i = std::size_t(queue[h]);
      for (unsigned k = 0; k < 4; ++k) {
        const Index j = neighbors[4 * i + k];
        if (j < 0 || stamp[std::size_t(j)] == std::int32_t(e)) continue;
        stamp[std::size_t(j)] = std::int32_t(e);
        if (!may_meet(points, tetrahedra + 4 * std::size_t(j), c, a, b)) continue;
        queue.push_back(j);
        if (local[std::size_t(j)] < 0) {
          local[std::size_t(j)] = std::int32_t(region.size());
          region.push_back(j);
        }
      }
    }
  }
}

// Some 2-chain Γ0 with ∂Γ0 = A (bit per face code into g0, zeroed by the
// caller): the co-tree filling (fill_cotree) of A on a region K of
// tetrahedra and an arbitrary spanning tree of K's dual graph (K's
// tetrahedra plus one vertex for everything outside K). K starts as the
// tetrahedra at the cycle's vertices and grows breadth first across faces;
// the filling is tried each time K has doubled, and a try in which A does
// not bound in K is dropped. At worst K ends as all tetrahedra, where A
// bounds (a 3-ball) and fill_cotree's errors are the answer's. Returns the
// CotreeInfo of the successful try.
// (whole_order(): the codes of every triangle, smallest first; asked only
// for the last try, on all the tetrahedra)
CotreeInfo boundary_chain(const double* points, const Index* tetrahedra, const Index* neighbors,
                          std::size_t n_tets, std::size_t n_points,
                          const std::function<View<FaceCode>()>& whole_order,
                          View<std::int64_t> cycle_edges, std::uint64_t* g0, int threads) {
  // tetrahedron -> its place in K, or -1
  LargeArray<std::int32_t> local = filled(n_tets, -1, threads);
  std::vector<std::int32_t> region;
  {
    // the tetrahedra at the cycle's vertices, then those near the cone
    std::vector<std::int32_t> slot(n_points, -1);
    std::vector<std::vector<std::int32_t>> at_vertex;
    for (std::size_t i = 0; i < cycle_edges.size; ++i) {
      const std::int64_t v = cycle_edges[i];
      if (v >= 0 && std::uint64_t(v) < n_points && slot[std::size_t(v)] < 0) {
        slot[std::size_t(v)] = std::int32_t(at_vertex.size());
        at_vertex.emplace_back();
      }
    }
    std::vector<std::uint8_t> on(n_points, 0);  // a byte a point: stays in cache
    for (std::size_t v = 0; v < n_points; ++v) on[v] = slot[v] >= 0;
    // the tetrahedra at a cycle vertex, found on ranges at once, then taken
    // in order
    const std::size_t ranges = threads > 1 ? 4 * std::size_t(threads) : 1;
    std::vector<std::vector<std::int32_t>> at(ranges);
    detail::for_each_range(threads, ranges, n_tets,
                           [&](std::size_t r, std::size_t first, std::size_t last) {
      for (std::size_t i = first; i < last; ++i) {
        const Index* q = tetrahedra + 4 * i;
        if (on[std::size_t(q[0])] | on[std::size_t(q[1])] | on[std::size_t(q[2])] |
            on[std::size_t(q[3])])
          at[r].push_back(std::int32_t(i));
      }
    });
    for (const auto& found : at)
      for (const std::int32_t i : found) {
        const Index* q = tetrahedra + 4 * std::size_t(i);
        for (int k = 0; k < 4; ++k) {
          const std::int32_t x = slot[std::size_t(q[k])];
          if (x >= 0) at_vertex[std::size_t(x)].push_back(i);
        }
        local[std::size_t(i)] = std::int32_t(region.size());
        region.push_back(i);
      }
    add_cone(points, tetrahedra, neighbors, n_tets, cycle_edges, n_points, slot, at_vertex, local,
             region, threads);
  }
  const auto sorted_face = [tetrahedra](FaceCode c, std::int32_t* q) {
    Index v[3];
    face_vertices(tetrahedra, c, v);
    sort3(v[0], v[1], v[2]);
    q[0] = v[0];
    q[1] = v[1];
    q[2] = v[2];
  };
  std::size_t frontier = 0;
  std::size_t next_try = region.size();  // first try: the cone's region
  std::vector<std::int32_t> parent;
  std::vector<FaceCode> rows;
  std::vector<std::int32_t> tri;
  for (;;) {
    const bool last = region.size() == n_tets;
    if (last || region.size() >= next_try) {
      // an arbitrary spanning tree of K's dual graph by union-find in K's
      // order; the other faces of K are the co-tree rows
      const std::int32_t m = std::int32_t(region.size());
      parent.resize(std::size_t(m) + 1);
      for (std::int32_t x = 0; x <= m; ++x) parent[std::size_t(x)] = x;
      const auto root = [&](std::int32_t x) {
        while (parent[std::size_t(x)] != x) {
          const std::int32_t g = parent[std::size_t(parent[std::size_t(x)])];
          parent[std::size_t(x)] = g;
          x = g;
        }
        return x;
      };
      rows.clear();
      tri.clear();
      for (std::int32_t r = 0; r < m; ++r) {
        const std::size_t i = std::size_t(region[std::size_t(r)]);
        for (unsigned k = 0; k < 4; ++k) {
          const Index j = neighbors[4 * i + k];
          std::int32_t other = m;  // the outside of K
          if (j >= 0 && local[std::size_t(j)] >= 0) {
            if (std::size_t(j) < i) continue;  // listed from j
            other = local[std::size_t(j)];
          }
          const std::int32_t ra = root(r), rb = root(other);
          if (ra != rb) {
            parent[std::size_t(ra)] = rb;
            continue;
          }
          const FaceCode c = listed_code(neighbors, i, k);
          rows.push_back(c);
          std::int32_t q[3];
          sorted_face(c, q);
          tri.insert(tri.end(), q, q + 3);
        }
      }
      const auto row_vertices = [&](std::size_t t, std::int32_t* q) {
        q[0] = tri[3 * t];
        q[1] = tri[3 * t + 1];
        q[2] = tri[3 * t + 2];
      };
      const View<FaceCode> order = last ? whole_order() : View<FaceCode>{nullptr, 0};
      const auto all_vertices = [&](std::size_t t, std::int32_t* q) { sorted_face(order[t], q); };
      CotreeInfo info;
      LargeArray<std::uint8_t> chain(rows.size(), 0);
      try {
        if (last)
          fill_cotree(row_vertices, rows.size(), all_vertices, order.size,
                      std::int64_t(n_points), cycle_edges, -1, true, nullptr, info,
                      chain.data());
        else
          fill_cotree(row_vertices, rows.size(), row_vertices, rows.size(),
                      std::int64_t(n_points), cycle_edges, -1, false, nullptr, info,
                      chain.data());
      } catch (const NotACycleError&) {
        if (last) throw;
        next_try = 2 * region.size();
        continue;
      } catch (const NotABoundaryError&) {
        if (last) throw;
        next_try = 2 * region.size();
        continue;
      }
      for (std::size_t t = 0; t < rows.size(); ++t)
        if (chain[t]) g0[rows[t] >> 6] ^= std::uint64_t{1} << (rows[t] & 63);
      return info;
    }
    // one more layer: the neighbours of the last one
    const std::size_t end = region.size();
    for (std::size_t r = frontier; r < end; ++r) {
      const std::size_t i = std::size_t(region[r]);
      for (unsigned k = 0; k < 4; ++k) {
        const Index j = neighbors[4 * i + k];
        if (j >= 0 && local[std::size_t(j)] < 0) {
          local[std::size_t(j)] = std::int32_t(region.size());
          region.push_back(j);
        }
      }
    }
    frontier = end;
    if (region.size() == end && !last) {
      // nothing reached: the rest of the tetrahedra (a disconnected dual
      // graph, not a 3-ball) joins at once, for the final try's errors
      for (std::size_t i = 0; i < n_tets; ++i)
        if (local[i] < 0) {
          local[i] = std::int32_t(region.size());
          region.push_back(std::int32_t(i));
        }
    }
  }
}

}  // namespace

namespace {

// Bit c of a bitmap of face codes (Γ0).
inline std::uint32_t code_bit(const std::uint64_t* words, FaceCode c) {
  return std::uint32_t(words[c >> 6] >> (c & 63)) & 1u;
}

// Γ's faces found largest first (out.codes) put smallest first, the chain's
// bitmap (Γ0 until now) made theirs, and the counts of the m triangles.
void finish_filling(FaceFilling& out, std::int64_t n_tree, std::size_t m) {
  std::reverse(out.codes.begin(), out.codes.end());
  std::fill(out.chain.begin(), out.chain.end(), 0);
  for (FaceCode c : out.codes) out.chain[c >> 6] |= std::uint64_t{1} << (c & 63);
  out.info.n_tree = n_tree;
  out.info.n_cotree = std::int64_t(m) - n_tree;
}

// Step 2's pass over `order` (largest first) on sets where some tree edges
// may be united already: a face whose ends are apart is a tree edge (united
// with the parity its Γ0 bit asks), one whose ends are joined with the
// other parity is in Γ (pushed to gamma, largest first). Returns the tree
// edges it united.
std::int64_t parity_pass(ParitySets& sets, const Index* neighbors, std::size_t n_tets,
                         View<FaceCode> order, const std::uint64_t* g0w,
                         std::vector<FaceCode>& gamma) {
  std::int64_t n_tree = 0;
  // largest first, with the loads of many faces in flight (the codes'
  // neighbour rows and Γ0 bits are read at random)
  const auto step = [&](const detail::Slot& s) {
    const FaceCode c = static_cast<FaceCode>(s.e);
    const std::uint32_t want = code_bit(g0w, c);
    std::uint32_t pu, pv;
    const std::int32_t ru = sets.find(s.u, pu);
    const std::int32_t rv = sets.find(s.v, pv);
    if (ru != rv) {
      sets.link(ru, rv, pu ^ pv ^ want);
      ++n_tree;
    } else if ((pu ^ pv) != want) {
      gamma.push_back(c);
    }
  };
  struct Faces : detail::FaceEdges {
    const std::uint64_t* g0w;
    void prefetch_row(std::uint64_t c) const {
      detail::FaceEdges::prefetch_row(c);
      __builtin_prefetch(g0w + (c >> 6));
    }
  };
  const Faces faces{{order.data, neighbors, static_cast<std::int32_t>(n_tets)}, g0w};
  detail::pipelined_pass(faces, static_cast<std::int64_t>(order.size), sets, step);
  return n_tree;
}

}  // namespace

FaceFilling cotree_filling_of_faces(const double* points, const Index* tetrahedra,
                                    const Index* neighbors, std::size_t n_tets,
                                    std::size_t n_points,
                                    View<FaceCode> order, View<std::int64_t> cycle_edges) {
  check_filling_input(order.size, cycle_edges);
  const std::size_t words = (4 * n_tets + 63) / 64;
  FaceFilling out;
  out.chain.assign(words, 0);
  // Γ0, then Γ = Γ0 + ∂B for the labelling of the dual vertices that keeps
  // the faces' constraints x_u ⊕ x_v = Γ0(face) greedily, largest face
  // first: a face is in Γ iff its constraint contradicts the larger ones
  // (its two ends already joined with the other parity). Its unions are
  // exactly Kruskal's (the tree T*), and on the co-tree this is the unique
  // chain with boundary A (DESIGN §4 Fact 2), the lex-minimal one.
  std::vector<std::uint64_t>& g0 = out.chain;  // Γ0, then reused for Γ
  if (cycle_edges.size > 0)
    out.info = boundary_chain(points, tetrahedra, neighbors, n_tets, n_points,
                              [order] { return order; }, cycle_edges, g0.data(), 1);
  ParitySets sets(n_tets + 1);  // < 2^30: 4 t <= 2 f (two tetrahedra a face), f < 2^31 / 3
  const std::int64_t n_tree = parity_pass(sets, neighbors, n_tets, order, g0.data(), out.codes);
  finish_filling(out, n_tree, order.size);
  return out;
}

FaceFilling cotree_filling_of_faces_contracted(
    const double* points, const Index* tetrahedra, const Index* neighbors, std::size_t n_tets,
    std::size_t n_points, const std::int8_t* largest, const FaceOrderFn& order_of,
    View<std::int64_t> cycle_edges, int threads) {
  const std::size_t m = count_listed_faces(neighbors, n_tets, threads);  // the triangles
  check_filling_input(m, cycle_edges);
  const std::size_t words = (4 * n_tets + 63) / 64;
  FaceFilling out;
  out.chain.assign(words, 0);
  std::vector<std::uint64_t>& g0 = out.chain;  // Γ0, then reused for Γ
  std::vector<FaceCode> whole;  // the whole order, only if the last try asks
  if (cycle_edges.size > 0)
    out.info = boundary_chain(
        points, tetrahedra, neighbors, n_tets, n_points,
        [&] {
          if (whole.empty()) whole = order_of(nullptr);
          return View<FaceCode>{whole.data(), whole.size()};
        },
        cycle_edges, g0.data(), threads);
  std::vector<FaceCode>().swap(whole);
  const std::uint64_t* g0w = g0.data();
  // the largest face of each tetrahedron is in T* (the cut property), with
  // the parity its Γ0 bit asks, as the pass would. These edges form a forest
  // (along a path of them the faces grow: the only cycles are two
  // tetrahedra whose largest face is the one they share, where the larger
  // becomes the root), so each tetrahedron is simply given its parent, on
  // the threads, and every element then pointed at its root: the parts and
  // the parities between their elements are those of any order of unions.
  ParitySets sets(n_tets + 1);
  const int ranges = std::max(1, threads);
  std::vector<std::int64_t> parents(std::size_t(ranges) * 4, 0);
  detail::for_each_range(threads, parents.size(), n_tets,
                         [&](std::size_t r, std::size_t first, std::size_t last) {
    std::int64_t k = 0;  // (a counter of its own: no false sharing)
    for (std::size_t i = first; i < last; ++i) {
      if (largest[i] < 0) continue;
      const unsigned f = unsigned(largest[i]);
      const Index nb = neighbors[4 * i + f];
      const std::size_t j = nb < 0 ? n_tets : std::size_t(nb);
      if (j < i && largest[j] >= 0 && neighbors[4 * j + std::size_t(largest[j])] == Index(i))
        continue;  // the pair's larger tetrahedron is its root
      sets.set_parent(std::int32_t(i), std::int32_t(j),
                      code_bit(g0w, listed_code(neighbors, i, f)));
      ++k;
    }
    parents[r] = k;
  });
  std::int64_t n_tree = 0;  // the tree edges so far: one per parent
  for (std::int64_t k : parents) n_tree += k;
  sets.point_all_at_roots(threads);
  // A face inside a part closes a cycle of T* edges (the part's): it is in
  // Γ iff its ends' parities differ from its Γ0 bit, whatever the order (a
  // tree edge never is). Those faces, and the faces between parts, are the
  // pass's: listed on ranges of tetrahedra at once, 2 a thread (the order's
  // chunks).
  const std::size_t chunks = threads > 1 ? 2 * std::size_t(threads) : 1;
  ListedFaces listed(chunks);
  detail::for_each_range(threads, chunks, n_tets,
                         [&](std::size_t b, std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i) {
      std::uint32_t par_i;
      const std::int32_t part_i = sets.flat_root(std::int32_t(i), par_i);
      unsigned mask = 0;
      for (unsigned k = 0; k < 4; ++k) {
        const Index j = neighbors[4 * i + k];
        if (j >= 0 && std::size_t(j) < i) continue;
        const std::size_t v = j < 0 ? n_tets : std::size_t(j);
        std::uint32_t pv;
        const bool visited = sets.flat_root(std::int32_t(v), pv) != part_i ||
                             (par_i ^ pv) != code_bit(g0w, FaceCode(4 * i + k));
        mask |= unsigned(visited) << k;
      }
      if (mask) listed[b].push_back(std::uint64_t(i) << 4 | mask);
    }
  });
  const std::vector<FaceCode> order = order_of(&listed);
  ListedFaces().swap(listed);
  n_tree += parity_pass(sets, neighbors, n_tets, {order.data(), order.size()}, g0w, out.codes);
  finish_filling(out, n_tree, m);
  return out;
}

}  // namespace lexfilter
