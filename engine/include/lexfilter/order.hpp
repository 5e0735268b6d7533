// The triangle order of shared/DESIGN.md §1:
//   key = (R_B ascending, R_C descending, sorted vertex triple ascending)
// with the arithmetic of lexfilter/geometry/_order.py, so that the ranks
// are identical bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lexfilter/delaunay.hpp"
#include "lexfilter/dual.hpp"

namespace lexfilter {

// R_B (smallest enclosing ball radius) and R_C (circumradius, +inf for a
// flat triangle) of the m triangles (rows of 3 indices into the (n, 3)
// points, in any vertex order). Every edge length is computed from the
// sorted vertex pair by one expression, so triangles sharing a longest edge
// get exactly equal R_B and the tie rule decides between them.
void triangle_radii(const double* points, const Index* triangles, std::size_t m, double* r_b,
                    double* r_c, int threads = 1);

// R_B (smallest enclosing ball radius) and R_C (circumradius) of the m
// tetrahedra (rows of 4 indices into the (n, 3) points, any vertex order),
// the arithmetic of _order._tetrahedron_radii_kernel: circumcentres from the
// Gram system by Gaussian elimination with partial pivoting on the sorted
// vertices; a pivot below 1e-14 of the largest diagonal entry means flat
// (R_C = +inf). R_B is the smallest ball on 2, 3 or 4 of the vertices that
// holds all four (relative slack 1e-12), so a flat tetrahedron still gets
// its exact enclosing ball. O(m).
void tetrahedron_radii(const double* points, const Index* tetrahedra, std::size_t m, double* r_b,
                       double* r_c);

// Indices of the m triangles from the smallest to the largest in the §1
// order. O(m log m); any thread count gives the same permutation (the key
// is a total order on distinct triangles; equal triangles keep their index
// order).
std::vector<Index> triangle_order(const double* points, const Index* triangles, std::size_t m,
                                  int threads = 1);

// The face codes of the tetrahedralization (tetrahedra, neighbors) of the
// (n, 3) points, from the smallest triangle to the largest in the §1 order:
// the same permutation as triangle_order on dual_graph's triangles, bit for
// bit, without the (f, 3) triangle array nor the (f,) R_C array.
//
// How: one pass over the tetrahedra computes R_B and R_C of every listed
// face (its four vertices sorted and six edges computed once) into a
// 16-byte entry (R_B's IEEE bits; the top 32 bits of R_C's, complemented;
// the code) and files it at once into a bucket by a 32-bit key monotone in
// R_B (R_B's bits minus the smallest, shifted so that the spread fits;
// smallest, spread and bucket bounds from a sample of every 64th
// tetrahedron, so that buckets hold about 4096 entries; values beyond the
// sample clamped). Each bucket is then radix-sorted on the key in cache and
// its runs of equal keys sorted by (R_B, R_C's top bits descending); only
// runs that still tie there (exactly equal R_B and R_C within ~1e-6, as on
// grids) recompute R_C in full and the sorted triple. No pass reads the
// points in the order's random order. Chunks of tetrahedra and groups of
// buckets are independent, so threads share them out; the result is a
// total order, so any thread count gives the same codes. Memory: about 16
// bytes a triangle plus the 4-byte codes.
// Precondition: n_tets < kMaxFaceCodeTets (InvalidInputError otherwise),
// neighbors as delaunay_3d returns them (symmetric, -1 on the hull).
//
// ids (n entries, a permutation, or null for the identity): the numbers the
// tie rule and the radii arithmetic see for the vertices, the points staying
// indexed by vertex. ClosedComplex triangulates in the Morton numbering and
// passes its point_ids, so that the order is triangle_order's on the input
// numbering (the caller's rows decide ties, as in lexfilter.Reconstructor).
//
// part (n_tets + 1 entries, the last for the outside, or null): only the
// faces between two tetrahedra of different parts are ordered (the faces
// that lexicographic_partition_of_faces_contracted still has to visit).
std::vector<FaceCode> face_order(const double* points, const Index* tetrahedra,
                                 const Index* neighbors, std::size_t n_tets, int threads = 1,
                                 const Index* ids = nullptr, const std::int32_t* part = nullptr);

// Faces the caller lists: (i << 4) | mask for each tetrahedron i with faces
// to order (bit k of the mask: face code 4 i + k), i ascending along each
// list and from one list to the next.
using ListedFaces = std::vector<std::vector<std::uint64_t>>;

// face_order of the listed faces (for a caller that found them in a pass of
// its own: face_order's pass to select them is saved). The lists are also
// the chunks the radii pass runs at once: a few of about equal length (2 a
// thread, as face_order makes them). O(m log m) for m faces.
std::vector<FaceCode> face_order_of_listed(const double* points, const Index* tetrahedra,
                                           std::size_t n_tets, int threads, const Index* ids,
                                           const ListedFaces& listed);

// For each tetrahedron, its largest face in the §1 order (k: the face
// opposite its vertex k), or -1 when its largest faces tie in both R_B and
// R_C (the sorted triples would decide; left undecided). The largest dual
// edge at a dual vertex is in the maximum spanning forest (the cut
// property; DESIGN.md §4 Fact 1: the forest of the lexicographic cut, and
// T* of the co-tree filling): for a tetrahedron that is not a seed this
// edge can be united before the pass (lexmincut.hpp, cotree.hpp). Same
// arithmetic as face_order, bit for bit; ids as there.
// Precondition as face_order's. O(n_tets), parallel over the tetrahedra.
std::vector<std::int8_t> heaviest_faces(const double* points, const Index* tetrahedra,
                                        std::size_t n_tets, int threads = 1,
                                        const Index* ids = nullptr);

}  // namespace lexfilter
