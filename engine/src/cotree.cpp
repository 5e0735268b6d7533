// Co-tree filling (cotree.hpp): spanning tree, edge ids, peeling, exact fallback.
#include "lexfilter/cotree.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "lexfilter/errors.hpp"
#include "lexfilter/large_array.hpp"
#include "graph_checks.hpp"

namespace lexfilter {
namespace {

constexpr const char* kNotBall = " (is the complex a 3-ball, and the input a cycle?)";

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

// The exact finish on the triangles left by peeling (the chain is unique
// there): the paper's Alg 1 on the core's boundary matrix (rows = the core's
// edges by increasing id, columns = the core triangles by increasing index;
// V tracked), then Alg 4 on the cycle. The same steps, in the same order, as
// lexfilter.core's reduce_boundary_matrix + find_chain_with_boundary.
void fill_core(const std::int32_t* eid, std::size_t f, const std::uint8_t* alive,
               const std::uint8_t* cyc, std::int64_t n_edges, std::uint8_t* chain) {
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
    if (!ra.empty()) pivot_of_row[ra.back()] = static_cast<std::int32_t>(j);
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
  for (std::size_t j = 0; j < n_cols; ++j)
    if (gamma[j]) chain[core[j]] = 1;
}

// The chain on the k co-tree rows N (`row_vertices(t, q)`: the vertices of
// row t), from edge ids, peeling and, when peeling stalls, the exact finish:
// chain_n[t] = 1 iff row t is in Γ (k entries, zeroed by the caller). The
// complex's f triangles (`all_vertices`) serve the error messages only.
// Fills info's n_cotree, n_edges, n_peeled, n_core, fallback.
template <class RowVertices, class AllVertices>
void fill_cotree(const RowVertices& row_vertices, std::size_t k,
                 const AllVertices& all_vertices, std::size_t f, std::int64_t n_points,
                 View<std::int64_t> cycle_edges, std::int64_t max_peel_steps, CotreeInfo& info,
                 std::uint8_t* chain_n) {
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
    fill_core(eid.data(), k, alive.data(), cyc.data(), info.n_edges, chain_n);
  } else {
    std::int64_t left = 0;
    for (std::int64_t e = 0; e < info.n_edges; ++e) left += cyc[e];
    if (left)
      throw NotACycleError("`cycle_edges` does not bound: after filling, " +
                           std::to_string(left) + " edge(s) of the cycle are left over" +
                           kNotBall);
  }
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
  if (f == 0) throw InvalidInputError("`triangles` is empty");
  if (f >= (std::size_t{1} << 31) / 3)
    throw InvalidInputError(std::to_string(f) + " triangles exceed the int32 index range");
  if (cycle_edges.size % 2) throw InvalidInputError("`cycle_edges` must be vertex pairs");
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
    fill_cotree(row_vertices, rows.size(), all_vertices, f, n_points, cycle_edges,
                max_peel_steps, info, chain_n.data());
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

// Two counting sorts of the vertices by their Morton code (15 bits a pass),
// then one of the tetrahedra by their smallest vertex's rank.
std::vector<std::uint32_t> spatial_tet_order(const double* p, std::size_t n, const Index* tets,
                                             std::size_t t) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[3 * i + k]);
      hi[k] = std::max(hi[k], p[3 * i + k]);
    }
  double scale[3];
  for (int k = 0; k < 3; ++k) scale[k] = hi[k] > lo[k] ? 1023.999 / (hi[k] - lo[k]) : 0.0;
  auto spread = [](std::uint32_t x) {  // 10 bits -> every third of 30
    x &= 0x3FF;
    x = (x | (x << 16)) & 0x030000FF;
    x = (x | (x << 8)) & 0x0300F00F;
    x = (x | (x << 4)) & 0x030C30C3;
    x = (x | (x << 2)) & 0x09249249;
    return x;
  };
  std::vector<std::uint32_t> code(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t c = 0;
    for (int k = 0; k < 3; ++k)
      c |= spread(std::uint32_t((p[3 * i + k] - lo[k]) * scale[k])) << k;
    code[i] = c;
  }
  // LSD: vertices by code (stable), two passes of 15 bits
  std::vector<std::uint32_t> a(n), b(n);
  for (std::size_t i = 0; i < n; ++i) a[i] = std::uint32_t(i);
  std::vector<std::uint32_t> count(std::size_t(1) << 15);
  for (int pass = 0; pass < 2; ++pass) {
    const int shift = 15 * pass;
    std::fill(count.begin(), count.end(), 0);
    for (std::size_t i = 0; i < n; ++i) ++count[(code[i] >> shift) & 0x7FFF];
    std::uint32_t sum = 0;
    for (auto& c : count) {
      const std::uint32_t k = c;
      c = sum;
      sum += k;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t v = a[i];
      b[count[(code[v] >> shift) & 0x7FFF]++] = v;
    }
    a.swap(b);
  }
  std::vector<std::uint32_t>& rank = code;  // reused: the vertex's place in the order
  for (std::size_t r = 0; r < n; ++r) rank[a[r]] = std::uint32_t(r);
  std::vector<std::uint32_t>().swap(b);
  // tetrahedra by the rank of their smallest vertex (counting sort, stable)
  std::vector<std::uint32_t>& start = a;  // reused: n + 1 bucket starts
  start.assign(n + 1, 0);
  std::vector<std::uint32_t> key(t);
  for (std::size_t i = 0; i < t; ++i) {
    const Index* q = tets + 4 * i;
    key[i] = rank[std::size_t(std::min(std::min(q[0], q[1]), std::min(q[2], q[3])))];
    ++start[key[i] + 1];
  }
  for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> out(t);
  for (std::size_t i = 0; i < t; ++i) out[start[key[i]]++] = std::uint32_t(i);
  return out;
}

FaceFilling cotree_filling_of_faces(const double* points, const Index* tetrahedra,
                                    const Index* neighbors, std::size_t n_tets,
                                    std::size_t n_points, View<FaceCode> order,
                                    View<std::int64_t> cycle_edges,
                                    std::vector<std::uint32_t> tet_order,
                                    std::int64_t max_peel_steps) {
  if (order.size == 0) throw InvalidInputError("`triangles` is empty");
  if (order.size >= (std::size_t{1} << 31) / 3)
    throw InvalidInputError(std::to_string(order.size) + " triangles exceed the int32 index range");
  if (cycle_edges.size % 2) throw InvalidInputError("`cycle_edges` must be vertex pairs");
  const std::size_t words = (4 * n_tets + 63) / 64;
  FaceFilling out;
  CotreeInfo& info = out.info;
  // a row's vertices ascending, as dual_graph lists them
  const auto sorted_face = [tetrahedra](FaceCode c, std::int32_t* q) {
    Index v[3];
    face_vertices(tetrahedra, c, v);
    sort3(v[0], v[1], v[2]);
    q[0] = v[0];
    q[1] = v[1];
    q[2] = v[2];
  };
  // the co-tree N: the listed codes off the forest, tetrahedron by
  // tetrahedron in a spatial order (the chain is unique on N: any row order
  // gives it; this one keeps vertex ranks, edge ids and rows coherent in
  // space, so that peeling's front walks through nearby memory: about 2x
  // faster peeling at 200k points than the tetrahedra's own order)
  std::vector<FaceCode> rows;
  std::vector<std::int32_t> tri;  // the rows' vertices, read by the edge ids
  {
    if (tet_order.size() != n_tets)
      tet_order = spatial_tet_order(points, n_points, tetrahedra, n_tets);
    const std::vector<std::uint32_t>& tets_in_order = tet_order;
    LargeArray<std::uint64_t> in_tree(words);
    info.n_tree = maximum_spanning_forest_of_faces(neighbors, n_tets, order, in_tree.data());
    rows.reserve(order.size - static_cast<std::size_t>(info.n_tree));
    tri.reserve(3 * rows.capacity());
    constexpr std::size_t kAhead = 16;  // the tetrahedra are visited out of place: prefetch
    for (std::size_t r = 0; r < n_tets; ++r) {
      if (r + kAhead < n_tets) {
        const std::uint32_t ahead = tets_in_order[r + kAhead];
        __builtin_prefetch(neighbors + 4 * std::size_t(ahead));
        __builtin_prefetch(tetrahedra + 4 * std::size_t(ahead));
        __builtin_prefetch(in_tree.data() + (ahead >> 4));
      }
      const std::uint32_t i = tets_in_order[r];
      const unsigned bits = unsigned(in_tree[i >> 4] >> (4 * (i & 15))) & 15u;
      for (unsigned k = 0; k < 4; ++k) {
        const Index j = neighbors[4 * std::size_t(i) + k];
        if ((j < 0 || std::uint32_t(j) > i) && !(bits >> k & 1u)) {
          rows.push_back(FaceCode(4 * i + k));
          std::int32_t q[3];
          sorted_face(FaceCode(4 * i + k), q);
          tri.insert(tri.end(), q, q + 3);
        }
      }
    }
  }
  const auto row_vertices = [&](std::size_t t, std::int32_t* q) {
    q[0] = tri[3 * t];
    q[1] = tri[3 * t + 1];
    q[2] = tri[3 * t + 2];
  };
  const auto all_vertices = [&](std::size_t t, std::int32_t* q) { sorted_face(order[t], q); };
  LargeArray<std::uint8_t> chain_n(rows.size(), 0);
  fill_cotree(row_vertices, rows.size(), all_vertices, order.size,
              static_cast<std::int64_t>(n_points), cycle_edges, max_peel_steps, info,
              chain_n.data());
  out.chain.assign(words, 0);
  for (std::size_t t = 0; t < rows.size(); ++t)
    if (chain_n[t]) {
      out.chain[rows[t] >> 6] |= std::uint64_t{1} << (rows[t] & 63);
      out.spatial_chain.push_back(rows[t]);
    }
  out.n_chain = static_cast<std::int64_t>(out.spatial_chain.size());
  return out;
}

}  // namespace lexfilter
