// Lexicographic min cut (the paper's Algorithm 5) and its k-label version.
//
// A graph is n_vertices and m edges (u, v); parallel edges and self-loops are
// allowed (a self-loop is never cut). A total order on the edges is given as
// `order`, the edge indices from smallest to largest. An edge set C1 is
// lexicographically smaller than C2 when the largest edge of C1 Δ C2 lies in
// C2 (weights 2^rank).
//
// The greedy pass (shared/DESIGN.md §4 Fact 1): edges from the largest down;
// an edge whose ends lie in two components that both carry a seed label, the
// labels being different, is cut; otherwise the two components are united
// (the label, if any, passes to the union). The seeds of one label are
// pre-merged. The family of edge sets that join no two differently labelled
// seeds is closed under subsets, so this greedy choice is the lex-minimal
// such set; with two labels it is Alg 5's cut between sources and sinks.
//
// Every function here checks its input and throws InvalidInputError (bad
// index, `order` not a permutation, sizes) or SeedError (a vertex seeded with
// two labels) with the messages of the Python API; no input reads or writes
// out of bounds. Index types: int32_t or int64_t, for edges and for order
// independently (instantiated for the four combinations).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "lexfilter/dual.hpp"
#include "lexfilter/types.hpp"

namespace lexfilter {

// A graph with a total order on its edges, viewed (not owned).
template <class Index, class Rank>
struct OrderedGraph {
  std::int64_t n_vertices = 0;  // 1 <= n_vertices < 2^31 - 1
  View<Index> edges;            // 2 m entries: edge e = (edges[2e], edges[2e + 1])
  View<Rank> order;             // m entries: a permutation of 0 .. m-1, smallest first
  // true when `order` is known to be a permutation (the engine's own order):
  // its check, a pass over the m ranks, is skipped (edges are still checked)
  bool order_is_permutation = false;
  // threads for the pass over arbitrary edges: 0 = stage_threads(0, m) (two
  // when the graph is large and a core is idle); results never depend on it
  int threads = 0;
  // the arguments' names, for the error messages
  const char* edges_name = "edges";
  const char* order_name = "order";
  std::size_t n_edges() const { return edges.size / 2; }
};

// Seed vertices and their labels: labels are 0 .. kMaxLabel, listed in any
// order; a vertex may be listed twice with the same label.
struct LabelledSeeds {
  View<std::int32_t> vertices;
  View<std::int32_t> labels;
};

// Largest label a seed can carry (the union-find packs it with the rank).
constexpr std::int32_t kMaxLabel = (1 << 26) - 2;

// The k-label lexicographic cut: the lex-minimal edge set whose removal
// leaves no path between two seeds of different labels.
//
// Outputs: labels[x] (n_vertices entries, of type L = int8_t, int32_t or
// int64_t) = the label of x's component in the graph minus the cut, -1 for
// a vertex reached by no seed; cut[e] (m entries) = 1 iff edge e is cut
// (exactly the edges whose two ends carry different labels >= 0). Returns
// the number of cut edges. Every output entry is written.
//
// Complexity: one union-find pass over the edges in decreasing order and
// one over the vertices, O(m α(n) + n); the only allocations are the
// n-entry union-find and an m-bit permutation check (no per-edge
// allocation). Single-threaded, deterministic.
template <class Index, class Rank, class L>
std::int64_t lexicographic_partition(const OrderedGraph<Index, Rank>& graph,
                                     const LabelledSeeds& seeds, L* labels,
                                     std::uint8_t* cut);

// The same, returned in vectors (for engine code; the binding writes into
// NumPy arrays through the overload above).
struct PartitionResult {
  std::vector<std::int32_t> labels;
  std::vector<std::uint8_t> cut;
  std::int64_t n_cut = 0;
};
template <class Index, class Rank>
PartitionResult lexicographic_partition(const OrderedGraph<Index, Rank>& graph,
                                        const LabelledSeeds& seeds);

// Kruskal's maximum spanning forest for the order (no seeds): the edges
// that unite two components in the greedy pass.
//
// Output: tree[2i], tree[2i + 1] = the endpoints (as in `edges`) of the
// i-th forest edge, smallest first; `tree` must hold 2 * min(m, n - 1)
// entries. Returns the number k of forest edges (n minus the number of
// components). Complexity as lexicographic_partition.
template <class Index, class Rank>
std::int64_t maximum_spanning_forest(const OrderedGraph<Index, Rank>& graph,
                                     std::int32_t* tree);

// The same forest as a mask: in_forest[e] = 1 iff edge e is a forest edge
// (m entries, all written). Returns k.
template <class Index, class Rank>
std::int64_t maximum_spanning_forest_mask(const OrderedGraph<Index, Rank>& graph,
                                          std::uint8_t* in_forest);

// lexicographic_partition of a graph through its maximum spanning forest:
// the same labels and cut, element for element, with the greedy pass on the
// k forest edges only (read in sequence), then one pass over the m edges
// (cut[e] iff the labels of its ends differ, both >= 0).
//
// Why it suffices: when the whole graph's pass meets a non-forest edge, its
// ends are already joined by larger forest edges, each either united or cut
// between two differently labelled components; so a non-forest edge never
// unites anything and is cut exactly when its ends' labels differ.
//
// Preconditions: `tree` (2 k entries, smallest first) from
// maximum_spanning_forest of a graph with these `edges` (2 m entries); any
// index out of range throws InvalidInputError.
// Complexity: O(k α(n) + n + m).
template <class Index, class L>
std::int64_t partition_on_forest(std::int64_t n_vertices, View<std::int32_t> tree,
                                 View<Index> edges, const LabelledSeeds& seeds, L* labels,
                                 std::uint8_t* cut);

// lexicographic_partition on the dual graph of a tetrahedralization with
// its triangles as face codes (dual.hpp): dual vertices 0 .. n_tets - 1 and
// n_tets (the outside), edge c joining c / 4 and neighbors[c] (n_tets when
// -1), `order` the codes smallest first (face_order, order.hpp). The same
// greedy pass, without an (f, 2) edge array and without an (f,) cut mask:
// the cut is returned as a list, in the order, each with its side.
struct FaceCut {
  std::vector<FaceCode> codes;       // the cut triangles, smallest first
  // per cut triangle: 1 when tetrahedron code / 4 carries the larger label
  // (the final labels of the two sides are known when the edge is cut)
  std::vector<std::uint8_t> first_larger;
};
// Takes the cut while the pass runs, instead of the returned FaceCut:
// called on the calling thread with each next run of cut triangles in the
// order they are found, largest first (the reverse of FaceCut's order),
// kFaceCutRun at a time; the observer may move the run's arrays away. The
// last call (last = true, the run possibly empty) comes once the pass is
// over, before the labels are written. A side is final when its triangle is
// cut, so a consumer may build the output from the runs while the pass goes
// on (closed.cpp does, on a second thread).
using FaceCutObserver = std::function<void(FaceCut& run, bool last)>;
constexpr std::size_t kFaceCutRun = 4096;
// labels (n_tets + 1 entries, as lexicographic_partition's) is written when
// not null. With `found`, the cut goes to it (as above) and the FaceCut
// returned is empty. Preconditions: neighbors (4 n_tets entries) as
// delaunay_3d returns them, order a permutation of the listed codes (not
// checked: engine-internal), seeds checked as lexicographic_partition's
// (before any call of `found`).
// Complexity: O(f α(t) + t).
FaceCut lexicographic_partition_of_faces(const Index* neighbors, std::size_t n_tets,
                                         View<FaceCode> order, const LabelledSeeds& seeds,
                                         std::int32_t* labels = nullptr,
                                         const FaceCutObserver& found = nullptr);

// The same cut and labels, the pass over fewer faces. Every tetrahedron i
// that is not a seed is first united with the tetrahedron across its largest
// face up[i] (heaviest_faces, order.hpp; n_tets across the hull; nothing for
// -1): the largest dual edge at a vertex is in the maximum spanning forest
// with the seeds of each label merged (DESIGN.md §4, Fact 1), so the pass
// would unite it too, and a face inside one of the parts so made is in the
// forest or closes a cycle in it, never cut. Then order_between(part), with
// part (n_tets + 1 entries) the part of each dual vertex, must return the
// faces between different parts smallest first (face_order with `part`), and
// the pass runs over these alone. On a Delaunay dual graph the parts are few
// (the flow of each tetrahedron to its largest neighbour: about 1600 parts
// for 1.2M tetrahedra on a sampled sphere) and about one face in six lies
// between two of them. Preconditions as lexicographic_partition_of_faces's;
// up as heaviest_faces returns it for these tetrahedra (an up that joins two
// labels throws Error).
// Complexity: O(f + t α(t)) besides order_between.
FaceCut lexicographic_partition_of_faces_contracted(
    const Index* neighbors, std::size_t n_tets, const std::int8_t* up, const LabelledSeeds& seeds,
    const std::function<std::vector<FaceCode>(const std::int32_t* part)>& order_between,
    int threads = 1, std::int32_t* labels = nullptr, const FaceCutObserver& found = nullptr);

// maximum_spanning_forest on the same dual graph of face codes (no seeds):
// bit c of in_forest (4 n_tets bits, all written) is set iff face code c is
// a forest edge. Preconditions as lexicographic_partition_of_faces's.
// Returns the number of forest edges. Complexity: O(f α(t) + t).
std::int64_t maximum_spanning_forest_of_faces(const Index* neighbors, std::size_t n_tets,
                                              View<FaceCode> order, std::uint64_t* in_forest);

}  // namespace lexfilter
