// The greedy union-find passes behind lexmincut.hpp (and the co-tree of cotree.hpp),
// on the pipelined walks of pipelined_pass.hpp.
#include "lexfilter/lexmincut.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>
#include <utility>

#include "lexfilter/errors.hpp"
#include "lexfilter/large_array.hpp"
#include "lexfilter/threads.hpp"
#include "lexfilter/union_find.hpp"
#include "graph_checks.hpp"
#include "parallel.hpp"
#include "pipelined_pass.hpp"

namespace lexfilter {
namespace {

static_assert(kMaxLabel == PackedDisjointSets::kMaxTag, "labels are union-find tags");

// The passes' step (pipelined_pass.hpp) for the cuts and forests:
// visit(e, ru, rv) for an edge whose ends have different roots ru, rv.
template <class Visit>
auto uniting(PackedDisjointSets& sets, Visit visit) {
  return [&sets, visit](const detail::Slot& s) mutable {
    const std::int32_t ru = sets.find(s.u);
    const std::int32_t rv = sets.find(s.v);
    if (ru != rv) visit(s.e, ru, rv);
  };
}

// Calls visit(e, ru, rv) for every edge, largest first, whose two ends lie
// in different components at its turn (ru != rv, their roots); visit may
// unite them. Checks every index and that `order` is a permutation; throws
// InvalidInputError (Python's messages) otherwise.
template <class Index, class Rank, class Visit>
void greedy_pass(const OrderedGraph<Index, Rank>& g, PackedDisjointSets& sets, Visit&& visit) {
  const std::int64_t m = static_cast<std::int64_t>(g.n_edges());
  if (m == 0) return;
  const std::uint64_t um = static_cast<std::uint64_t>(m);
  const std::uint64_t un = static_cast<std::uint64_t>(g.n_vertices);
  const Rank* order = g.order.data;
  const Index* edges = g.edges.data;
  // `order` a permutation: every rank in range (checked as the rows are
  // read), and m distinct ones (one bit per edge, 1.7 MB at 13.5M edges).
  // On one thread a pass of its own: fused into the pass below, the
  // bitmap's read-modify-writes slowed it by about 15 %; on two, the
  // gathering thread marks the bits (the union-find thread is the slower).
  const bool check = !g.order_is_permutation;
  LargeArray<std::uint64_t> seen(check ? (um + 63) / 64 : 0, 0);
  std::uint64_t* bits = seen.data();
  auto all_distinct = [&] {
    std::uint64_t distinct = 0;
    for (std::size_t w = 0; w < seen.size(); ++w) distinct += __builtin_popcountll(bits[w]);
    return distinct == um;
  };
  const int threads = g.threads > 0 ? g.threads : stage_threads(0, um);
  if (check && threads < 2) {
    for (std::int64_t p = 0; p < m; ++p) {
      const std::uint64_t e = static_cast<std::uint64_t>(order[p]);
      if (__builtin_expect(e >= um, 0)) detail::throw_graph_error(g);
      bits[e >> 6] |= std::uint64_t{1} << (e & 63);
    }
    if (!all_distinct()) detail::throw_graph_error(g);
  }
  struct Rows {
    const Rank* order;
    const Index* edges;
    std::uint64_t un;
    const OrderedGraph<Index, Rank>* g;
    std::uint64_t um;
    std::uint64_t edge_at(std::int64_t p) const { return static_cast<std::uint64_t>(order[p]); }
    void prefetch_row(std::uint64_t e) const { __builtin_prefetch(edges + 2 * e); }
    void ends(std::uint64_t e, std::int32_t& u, std::int32_t& v) const {
      if (__builtin_expect(e >= um, 0)) detail::throw_graph_error(*g);
      const std::uint64_t a = static_cast<std::uint64_t>(edges[2 * e]);
      const std::uint64_t b = static_cast<std::uint64_t>(edges[2 * e + 1]);
      if (__builtin_expect(a >= un || b >= un, 0)) detail::throw_graph_error(*g);
      u = static_cast<std::int32_t>(a);
      v = static_cast<std::int32_t>(b);
    }
  };
  const Rows rows{order, edges, un, &g, um};
  if (threads < 2) return detail::pipelined_pass(rows, m, sets, uniting(sets, visit));
  // a bad rank throws from ends() before any row is read; a repeated one
  // leaves every index in range, and is reported once the pass is over
  detail::two_thread_pass(
      rows, m, sets,
      [&](std::uint64_t e) {
        if (check) bits[e >> 6] |= std::uint64_t{1} << (e & 63);
      },
      uniting(sets, visit));
  if (check && !all_distinct()) detail::throw_graph_error(g);
}

// InvalidInputError unless the seeds fit n vertices and kMaxLabel.
void check_seeds(std::int64_t n, const LabelledSeeds& seeds) {
  if (seeds.labels.size != seeds.vertices.size)
    throw InvalidInputError("`labels` (shape (" + std::to_string(seeds.labels.size) +
                            ",)) must have one label per seed, like `seeds` (shape (" +
                            std::to_string(seeds.vertices.size) + ",))");
  for (std::size_t i = 0; i < seeds.vertices.size; ++i) {
    const std::int32_t v = seeds.vertices[i], l = seeds.labels[i];
    if (v < 0) throw InvalidInputError("`seeds` has a negative index (" + std::to_string(v) + ")");
    if (v >= n)
      throw InvalidInputError("`seeds` has index " + std::to_string(v) +
                              ", out of range for size " + std::to_string(n));
    if (l < 0) throw InvalidInputError("`labels` has a negative index (" + std::to_string(l) + ")");
    if (l > kMaxLabel)
      throw InvalidInputError("`labels` has label " + std::to_string(l) + "; at most " +
                              std::to_string(kMaxLabel));
  }
}

// Tags the seeds' sets with their labels and unites those of each label.
// Each seed's set holds no other seed: seeds are planted before any edge
// is united, or after unions that never reach two seeds (the contracted cut).
void plant_seeds(PackedDisjointSets& sets, std::int64_t n, const LabelledSeeds& seeds) {
  check_seeds(n, seeds);
  std::int32_t max_label = -1;
  for (std::size_t i = 0; i < seeds.labels.size; ++i)
    max_label = std::max(max_label, seeds.labels[i]);
  std::vector<std::int32_t> first(static_cast<std::size_t>(max_label + 1), -1);
  for (std::size_t i = 0; i < seeds.vertices.size; ++i) {
    const std::int32_t v = seeds.vertices[i], l = seeds.labels[i];
    const std::int32_t rv = sets.find(v);
    const std::int32_t old = sets.tag(rv);
    if (old >= 0 && old != l)
      throw SeedError("vertex " + std::to_string(v) + " is seeded with two labels (" +
                      std::to_string(old) + " and " + std::to_string(l) + ")");
    if (old == l) continue;  // listed twice with one label
    sets.set_tag(rv, l);
    std::int32_t& rep = first[static_cast<std::size_t>(l)];
    if (rep < 0) {
      rep = v;
    } else {
      const std::int32_t ra = sets.find(rep);
      if (ra != rv) sets.link(ra, rv, l);
    }
  }
}

}  // namespace

template <class Index, class Rank, class L>
std::int64_t lexicographic_partition(const OrderedGraph<Index, Rank>& graph,
                                     const LabelledSeeds& seeds, L* labels,
                                     std::uint8_t* cut) {
  detail::check_sizes(graph);
  PackedDisjointSets sets(static_cast<std::size_t>(graph.n_vertices));
  plant_seeds(sets, graph.n_vertices, seeds);
  std::memset(cut, 0, graph.n_edges());
  std::int64_t n_cut = 0;
  greedy_pass(graph, sets, [&](std::int64_t e, std::int32_t ru, std::int32_t rv) {
    const std::int32_t lu = sets.tag(ru), lv = sets.tag(rv);
    if (lu >= 0 && lv >= 0) {  // the seeds of a label are pre-merged: lu != lv
      cut[e] = 1;
      ++n_cut;
    } else {
      sets.link(ru, rv, lu >= 0 ? lu : lv);
    }
  });
  sets.tags_of_all(labels);
  return n_cut;
}

template <class Index, class Rank>
PartitionResult lexicographic_partition(const OrderedGraph<Index, Rank>& graph,
                                        const LabelledSeeds& seeds) {
  detail::check_sizes(graph);
  PartitionResult out;
  out.labels.resize(static_cast<std::size_t>(graph.n_vertices));
  out.cut.resize(graph.n_edges());
  out.n_cut = lexicographic_partition(graph, seeds, out.labels.data(), out.cut.data());
  return out;
}

template <class Index, class Rank>
std::int64_t maximum_spanning_forest(const OrderedGraph<Index, Rank>& graph,
                                     std::int32_t* tree) {
  detail::check_sizes(graph);
  PackedDisjointSets sets(static_cast<std::size_t>(graph.n_vertices));
  std::int64_t k = 0;
  const Index* edges = graph.edges.data;
  greedy_pass(graph, sets, [&](std::int64_t e, std::int32_t ru, std::int32_t rv) {
    sets.link(ru, rv, -1);
    tree[2 * k] = static_cast<std::int32_t>(edges[2 * e]);
    tree[2 * k + 1] = static_cast<std::int32_t>(edges[2 * e + 1]);
    ++k;
  });
  // found largest first; the forest is stored smallest first
  for (std::int64_t i = 0, j = k - 1; i < j; ++i, --j) {
    std::swap(tree[2 * i], tree[2 * j]);
    std::swap(tree[2 * i + 1], tree[2 * j + 1]);
  }
  return k;
}

template <class Index, class Rank>
std::int64_t maximum_spanning_forest_mask(const OrderedGraph<Index, Rank>& graph,
                                          std::uint8_t* in_forest) {
  detail::check_sizes(graph);
  PackedDisjointSets sets(static_cast<std::size_t>(graph.n_vertices));
  std::memset(in_forest, 0, graph.n_edges());
  std::int64_t k = 0;
  greedy_pass(graph, sets, [&](std::int64_t e, std::int32_t ru, std::int32_t rv) {
    sets.link(ru, rv, -1);
    in_forest[e] = 1;
    ++k;
  });
  return k;
}

template <class Index, class L>
std::int64_t partition_on_forest(std::int64_t n_vertices, View<std::int32_t> tree,
                                 View<Index> edges, const LabelledSeeds& seeds, L* labels,
                                 std::uint8_t* cut) {
  detail::check_vertex_count(n_vertices);
  if (tree.size % 2 || edges.size % 2)
    throw InvalidInputError("`forest` edges must be vertex pairs");
  const std::uint64_t un = static_cast<std::uint64_t>(n_vertices);
  PackedDisjointSets sets(static_cast<std::size_t>(n_vertices));
  plant_seeds(sets, n_vertices, seeds);
  for (std::size_t i = tree.size / 2; i-- > 0;) {
    const std::int32_t a = tree[2 * i], b = tree[2 * i + 1];
    if (static_cast<std::uint64_t>(a) >= un || static_cast<std::uint64_t>(b) >= un)
      throw InvalidInputError("`forest` has a tree edge out of range for its " +
                              std::to_string(n_vertices) + " vertices");
    const std::int32_t ra = sets.find(a), rb = sets.find(b);
    if (ra == rb) continue;
    const std::int32_t la = sets.tag(ra), lb = sets.tag(rb);
    if (la < 0 || lb < 0) sets.link(ra, rb, la >= 0 ? la : lb);
  }
  sets.tags_of_all(labels);
  std::int64_t n_cut = 0;
  const std::size_t m = edges.size / 2;
  for (std::size_t e = 0; e < m; ++e) {
    const std::uint64_t a = static_cast<std::uint64_t>(edges[2 * e]);
    const std::uint64_t b = static_cast<std::uint64_t>(edges[2 * e + 1]);
    if (a >= un || b >= un)
      throw InvalidInputError("`forest` has an edge out of range for its " +
                              std::to_string(n_vertices) + " vertices");
    const L la = labels[a], lb = labels[b];
    const bool c = la != lb && la >= 0 && lb >= 0;
    cut[e] = c;
    n_cut += c;
  }
  return n_cut;
}

namespace {

// The pass of lexicographic_partition_of_faces over `order` on sets
// prepared by the caller (seeds planted, edges known to be in the forest
// united).
FaceCut partition_pass(PackedDisjointSets& sets, const Index* neighbors, std::size_t n_tets,
                       View<FaceCode> order, std::int32_t* labels, const FaceCutObserver& found) {
  FaceCut out;
  if (found) {
    out.codes.reserve(kFaceCutRun);
    out.first_larger.reserve(kFaceCutRun);
  }
  auto hand_over = [&](bool last) {  // the run so far to `found`, a new one begun
    found(out, last);
    out.codes.clear();
    out.first_larger.clear();
    if (!last) {
      out.codes.reserve(kFaceCutRun);
      out.first_larger.reserve(kFaceCutRun);
    }
  };
  detail::pipelined_pass(
      detail::FaceEdges{order.data, neighbors, static_cast<std::int32_t>(n_tets)},
      static_cast<std::int64_t>(order.size), sets,
      uniting(sets, [&](std::int64_t c, std::int32_t ru, std::int32_t rv) {
        const std::int32_t lu = sets.tag(ru), lv = sets.tag(rv);
        if (lu >= 0 && lv >= 0) {  // pre-merged seeds: lu != lv
          out.codes.push_back(static_cast<FaceCode>(c));
          out.first_larger.push_back(lu > lv);
          if (found && out.codes.size() == kFaceCutRun) hand_over(false);
        } else {
          sets.link(ru, rv, lu >= 0 ? lu : lv);
        }
      }));
  if (found) {
    hand_over(true);
  } else {  // found largest first
    std::reverse(out.codes.begin(), out.codes.end());
    std::reverse(out.first_larger.begin(), out.first_larger.end());
  }
  if (labels) sets.tags_of_all(labels);
  return out;
}

}  // namespace

FaceCut lexicographic_partition_of_faces(const Index* neighbors, std::size_t n_tets,
                                         View<FaceCode> order, const LabelledSeeds& seeds,
                                         std::int32_t* labels, const FaceCutObserver& found) {
  const std::int64_t n = static_cast<std::int64_t>(n_tets) + 1;
  detail::check_vertex_count(n);
  PackedDisjointSets sets(static_cast<std::size_t>(n));
  plant_seeds(sets, n, seeds);
  return partition_pass(sets, neighbors, n_tets, order, labels, found);
}

FaceCut lexicographic_partition_of_faces_contracted(
    const Index* neighbors, std::size_t n_tets, const std::int8_t* up, const LabelledSeeds& seeds,
    const std::function<std::vector<FaceCode>(const std::int32_t* part)>& order_between,
    int threads, std::int32_t* labels, const FaceCutObserver& found) {
  const std::int64_t n = static_cast<std::int64_t>(n_tets) + 1;
  detail::check_vertex_count(n);
  check_seeds(n, seeds);
  PackedDisjointSets sets(static_cast<std::size_t>(n));
  // A seed's largest edge in the forest is the one to its label's root, not
  // its largest face: seeds are not united along up. Each other element
  // unites along its one edge up, so a path of those edges between two seeds
  // would need one edge more than its inner elements have: no part holds
  // two seeds, and they are planted afterwards.
  std::vector<std::uint8_t> seed(static_cast<std::size_t>(n), 0);
  for (std::size_t i = 0; i < seeds.vertices.size; ++i) seed[std::size_t(seeds.vertices[i])] = 1;
  const auto unite = [&sets](Index u, Index v) {
    const std::int32_t ru = sets.find(u), rv = sets.find(v);
    if (ru != rv) sets.link(ru, rv, -1);
  };
  using Pair = std::pair<Index, Index>;
  const auto contract = [&](std::size_t, std::size_t first, std::size_t last,
                            std::vector<Pair>& across) {
    for (std::size_t i = first; i < std::min(last, n_tets); ++i) {
      if (up[i] < 0 || seed[i]) continue;
      const Index nb = neighbors[4 * i + std::size_t(up[i])];
      const Index j = nb < 0 ? Index(n_tets) : nb;
      if (std::size_t(j) >= first && std::size_t(j) < last) unite(Index(i), j);
      else across.push_back({Index(i), j});
    }
  };
  detail::unite_in_ranges<Pair>(std::max(1, threads), std::size_t(n), contract,
                                [&](const Pair& e) { unite(e.first, e.second); });
  std::vector<std::uint8_t>().swap(seed);
  // up is wrong if a part holds two seeds (a forest edge never joins two
  // labels: Fact 1): checked, as the planting would report a seed error
  std::vector<std::pair<std::int32_t, std::int32_t>> roots(seeds.vertices.size);
  for (std::size_t i = 0; i < roots.size(); ++i)
    roots[i] = {sets.find(seeds.vertices[i]), seeds.vertices[i]};
  std::sort(roots.begin(), roots.end());
  for (std::size_t i = 1; i < roots.size(); ++i)
    if (roots[i].first == roots[i - 1].first && roots[i].second != roots[i - 1].second)
      throw Error("internal error: the largest faces unite seeds " +
                  std::to_string(roots[i - 1].second) + " and " + std::to_string(roots[i].second));
  plant_seeds(sets, n, seeds);
  // the parts: each element's root, then every element pointed at it (the
  // pass's finds take one step)
  std::vector<std::int32_t> part(static_cast<std::size_t>(n));
  constexpr std::size_t kGrain = 1 << 14;
  detail::for_each_index(threads, part.size(), [&](std::size_t x) {
    part[x] = sets.root(std::int32_t(x));
  }, kGrain);
  const std::size_t blocks = (part.size() + kGrain - 1) / kGrain;
  detail::for_each_index(threads, blocks, [&](std::size_t b) {
    sets.point_at_roots(part.data(), b * kGrain, std::min(part.size(), (b + 1) * kGrain));
  }, 1);
  const std::vector<FaceCode> between = order_between(part.data());
  std::vector<std::int32_t>().swap(part);
  return partition_pass(sets, neighbors, n_tets, {between.data(), between.size()}, labels, found);
}

std::int64_t maximum_spanning_forest_of_faces(const Index* neighbors, std::size_t n_tets,
                                              View<FaceCode> order, std::uint64_t* in_forest) {
  const std::int64_t n = static_cast<std::int64_t>(n_tets) + 1;
  detail::check_vertex_count(n);
  PackedDisjointSets sets(static_cast<std::size_t>(n));
  std::memset(in_forest, 0, sizeof(std::uint64_t) * ((4 * n_tets + 63) / 64));
  std::int64_t k = 0;
  detail::pipelined_pass(
      detail::FaceEdges{order.data, neighbors, static_cast<std::int32_t>(n_tets)},
      static_cast<std::int64_t>(order.size), sets,
      uniting(sets, [&](std::int64_t c, std::int32_t ru, std::int32_t rv) {
        sets.link(ru, rv, -1);
        in_forest[c >> 6] |= std::uint64_t{1} << (c & 63);
        ++k;
      }));
  return k;
}

// ---------------------------------------------------------------- instances
#define LEXFILTER_GRAPH_INSTANCES(I, R)                                                      \
  template std::int64_t lexicographic_partition(const OrderedGraph<I, R>&,                   \
                                                const LabelledSeeds&, std::int8_t*,          \
                                                std::uint8_t*);                              \
  template std::int64_t lexicographic_partition(const OrderedGraph<I, R>&,                   \
                                                const LabelledSeeds&, std::int32_t*,         \
                                                std::uint8_t*);                              \
  template std::int64_t lexicographic_partition(const OrderedGraph<I, R>&,                   \
                                                const LabelledSeeds&, std::int64_t*,         \
                                                std::uint8_t*);                              \
  template PartitionResult lexicographic_partition(const OrderedGraph<I, R>&,                \
                                                   const LabelledSeeds&);                    \
  template std::int64_t maximum_spanning_forest(const OrderedGraph<I, R>&, std::int32_t*);   \
  template std::int64_t maximum_spanning_forest_mask(const OrderedGraph<I, R>&,              \
                                                     std::uint8_t*);

LEXFILTER_GRAPH_INSTANCES(std::int32_t, std::int32_t)
LEXFILTER_GRAPH_INSTANCES(std::int32_t, std::int64_t)
LEXFILTER_GRAPH_INSTANCES(std::int64_t, std::int32_t)
LEXFILTER_GRAPH_INSTANCES(std::int64_t, std::int64_t)
#undef LEXFILTER_GRAPH_INSTANCES

#define LEXFILTER_FOREST_INSTANCES(I)                                                        \
  template std::int64_t partition_on_forest(std::int64_t, View<std::int32_t>, View<I>,      \
                                            const LabelledSeeds&, std::int8_t*,             \
                                            std::uint8_t*);                                 \
  template std::int64_t partition_on_forest(std::int64_t, View<std::int32_t>, View<I>,      \
                                            const LabelledSeeds&, std::int32_t*,            \
                                            std::uint8_t*);                                 \
  template std::int64_t partition_on_forest(std::int64_t, View<std::int32_t>, View<I>,      \
                                            const LabelledSeeds&, std::int64_t*,            \
                                            std::uint8_t*);

LEXFILTER_FOREST_INSTANCES(std::int32_t)
LEXFILTER_FOREST_INSTANCES(std::int64_t)
#undef LEXFILTER_FOREST_INSTANCES

}  // namespace lexfilter
