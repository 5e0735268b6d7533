// Lexicographic minimal filling of a 1-cycle in a triangulated 3-ball by the co-tree.
//
// shared/DESIGN.md §4 Fact 2. The ball D is given through its dual graph:
// one dual vertex per tetrahedron plus one outside vertex, one dual edge per
// triangle (parallel edges allowed). Let T* be the maximum spanning tree of
// the dual graph for the decreasing order of the triangles and N the
// triangles not in T*. Then ∂ restricted to chains on N is a bijection onto
// the 1-cycles of D, and the lex-minimal 2-chain Γ with ∂Γ = A is the unique
// chain on N with boundary A. It is found by peeling: an edge lying on
// exactly one remaining N-triangle fixes that triangle's coefficient (the
// current value of A on the edge); add its boundary to A if 1, remove it,
// repeat. If peeling stalls with triangles left (a non-collapsible core,
// not observed on random clouds), the exact Z/2 reduction (the paper's
// Alg 4: reduce the boundary matrix of the core, then the cycle) finishes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "lexfilter/lexmincut.hpp"
#include "lexfilter/order.hpp"
#include "lexfilter/types.hpp"

namespace lexfilter {

// What cotree_filling did.
struct CotreeInfo {
  std::int64_t n_edges = 0;   // distinct edges of the co-tree triangles N
  std::int64_t n_tree = 0;    // triangles in the maximum spanning tree T*
  std::int64_t n_cotree = 0;  // triangles of N (n_edges - n_points + 1 in a 3-ball)
  std::int64_t n_peeled = 0;  // N-triangles decided by peeling
  std::int64_t n_core = 0;    // N-triangles left to the exact reduction
  bool fallback = false;      // whether the exact reduction ran
};

// The lex-minimal 2-chain with boundary `cycle_edges`.
//
// Inputs: `dual` = the dual graph (n_dual_vertices, dual_edges: 2 f entries,
// order: the f triangles from smallest to largest); `triangles`: 3 f vertex
// indices, row e dual to dual edge e (all the triangles of the ball);
// `cycle_edges`: 2 r vertex indices, each edge of the 1-cycle once, in any
// order and orientation (r may be 0). max_peel_steps < 0: no limit; else at
// most that many triangles are peeled and the rest goes to the exact
// reduction (a test hook for the fallback).
//
// Output: chain[t] = 1 iff triangle t is in Γ (f entries, all written).
//
// A complex with a cavity (a closed surface of co-tree triangles bounding
// no set of tetrahedra, H2 != 0) has more than one chain on the co-tree
// with that boundary; the lex-minimal filling is still one of them (a
// T* triangle is the largest of its fundamental cut), and the exact finish,
// which always meets such a surface (peeling keeps it whole), returns the
// least of its solution plus those surfaces.
//
// Throws InvalidInputError (an index out of range, `order` not a
// permutation, a triangle repeating a vertex, no triangles, sizes),
// NotABoundaryError (a cycle edge on no triangle), NotACycleError (the
// cycle does not bound: left over after peeling or on the core; the complex
// is then not a 3-ball or the input not a cycle). The odd-degree and
// duplicate-edge checks of the cycle are the caller's (the Python API does
// them); here a cycle edge listed twice cancels, as over Z/2.
//
// Trusted, not checked: that dual_edges match triangles.
// Complexity: O(f + n_points + r) for the edge ids (vertices renumbered by
// first appearance for locality, edges numbered by theirs in one pass with a
// short linear search per vertex), one union-find pass, one peeling pass; the
// exact fallback is a sparse Z/2 reduction of the core only (with cavities,
// plus one pass over the order for the rows' ranks and the surfaces'
// elimination).
template <class Index, class Rank>
CotreeInfo cotree_filling(const OrderedGraph<Index, Rank>& dual, View<Index> triangles,
                          View<std::int64_t> cycle_edges, std::int64_t max_peel_steps,
                          std::uint8_t* chain);

// The same filling on the dual graph of a tetrahedralization given by face
// codes (dual.hpp: code 4 i + k is the face of tetrahedron i opposite its
// k-th vertex, listed by the tetrahedron of smaller index, dual edge from i
// to neighbors[4 i + k] or the outside), without a triangle or dual-edge
// array: `order` = the listed codes smallest first (face_order). The same
// chain as cotree_filling's on dual_graph's arrays (Γ is unique), computed
// without peeling the whole co-tree:
//
// 1. some Γ0 with ∂Γ0 = A: the co-tree filling (peeling, exact finish) of A
//    on a region of tetrahedra grown breadth first from the cycle's vertices
//    until A bounds there (tried each time the region doubles; all the
//    tetrahedra at worst), with an arbitrary spanning tree of its dual graph;
// 2. one union-find pass with parities over the faces, largest first: the
//    labelling x of the dual vertices keeps x_u ⊕ x_v = Γ0(face) on every
//    face it can; Γ = the faces whose constraint contradicts the larger
//    ones. The unions are Kruskal's (T*), so Γ lies on the co-tree N and has
//    boundary ∂Γ0 = A: the unique such chain (Fact 2), the lex-minimal one.
//
// Output: chain bit c (4 n_tets bits) set iff face code c is in Γ; codes =
// Γ's codes in `order`'s order (smallest first); info: n_tree and n_cotree
// of the whole complex, n_edges, n_peeled, n_core and fallback of step 1's
// filling.
// Preconditions (engine-internal, not checked): tetrahedra and neighbors as
// delaunay_3d returns them (vertices < n_points), order a permutation of
// the listed codes, and no cavity: the hull faces one closed surface (the
// caller's check for tetrahedra it did not triangulate, open.cpp; a 2-cycle
// would let Γ0's coset miss the minimum unseen; step 1 meets one only when it
// reaches all the tetrahedra, and throws InvalidInputError there).
// Throws as cotree_filling does for a cycle that does not
// bound or has an edge on no triangle (from step 1 on all the tetrahedra).
// Step 2 runs on the calling thread: with the tetrahedra along the Morton
// curve (the open pipeline's numbering) a helper gathering the faces was
// not faster on two idle cores and up to 2x slower on a busy one.
// Complexity: O(f α(f)) for step 2 (one pass in `order`, with prefetching);
// step 1 costs the co-tree filling of the region, at most twice that of the
// smallest tried region where A bounds (all the tetrahedra at worst).
struct FaceFilling {
  CotreeInfo info;
  std::vector<std::uint64_t> chain;  // bit per face code
  std::vector<FaceCode> codes;       // Γ's codes, smallest first
};

FaceFilling cotree_filling_of_faces(const double* points, const Index* tetrahedra,
                                    const Index* neighbors, std::size_t n_tets,
                                    std::size_t n_points,
                                    View<FaceCode> order, View<std::int64_t> cycle_edges);

// The triangles in the order (order.hpp): with listed null, all of them
// (face_order); else the listed ones (face_order_of_listed).
using FaceOrderFn = std::function<std::vector<FaceCode>(const ListedFaces* listed)>;

// The same filling without the whole order: each tetrahedron's largest face
// (largest, heaviest_faces in order.hpp; -1 for none) is an edge of T* (the
// cut property), so these are united first; a face inside one of the parts
// so made closes a cycle of them, and is in Γ iff its constraint fails
// then, in any order. Only the faces between parts and those of Γ inside
// parts are ordered (order_of) and visited. The whole order is asked for
// only when step 1 reaches all the tetrahedra. Same chain, codes and info
// bit for bit. Complexity: O(f) besides order_of and step 1.
FaceFilling cotree_filling_of_faces_contracted(const double* points, const Index* tetrahedra,
                                               const Index* neighbors, std::size_t n_tets,
                                               std::size_t n_points, const std::int8_t* largest,
                                               const FaceOrderFn& order_of,
                                               View<std::int64_t> cycle_edges, int threads = 1);

}  // namespace lexfilter
