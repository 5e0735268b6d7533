// Automatic inside seeds: the enclosed voids of the Delaunay (alpha)
// filtration, most persistent first (shared/DESIGN.md §5; the Python
// reference is lexfilter/reconstruction/_autoseeds.py, same arithmetic).
//
// By Alexander duality the 2-dimensional persistence of the filtration is the
// 0-dimensional persistence of the dual graph processed in decreasing order:
// one union-find pass.
//   - a tetrahedron is born at its circumradius (the infinite vertex at inf);
//   - a triangle enters at its Delaunay radius: its circumradius when its
//     smallest circumsphere holds neither opposite vertex, otherwise
//     ("attached") the smaller value of its two tetrahedra;
//   - when a triangle joins two components the younger (smaller birth) dies
//     (elder rule); persistence = birth / death (scale-free, >= 1).
// Ties, all exact: triangles of equal value enter larger index first;
// equal births: the thinner tetrahedron (smaller volume) dies, then the
// larger index. Flat tetrahedra that are not cocircular have value inf and
// are joined to the infinite vertex before any triangle.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lexfilter/dual.hpp"

namespace lexfilter {

// Circumradius of every tetrahedron (inf for a flat, non-cocircular one)
// and Delaunay radius of every triangle of `dual`. `points` (n, 3) are the
// coordinates the tetrahedra index. O(t + f); the same for any thread count.
void delaunay_radius_values(const double* points, const Index* tetrahedra, std::size_t n_tets,
                            const DualGraph& dual, std::vector<double>& tet_values,
                            std::vector<double>& triangle_values, int threads = 1);

struct Void {
  Index tetrahedron = -1;  // its oldest tetrahedron (largest circumradius)
  double birth = 0.0;      // filtration values (lengths) at which it appears
  double death = 0.0;      // ... and fills up
  double persistence = 0.0;  // birth / death
  Index death_triangle = -1;  // the triangle that filled it (index into dual)
};

// Every void of finite birth and positive death value, the `top` most
// persistent ones, by persistence descending then tetrahedron ascending.
// Complexity: one stable radix sort of the f triangle values (on their top
// 32 bits, then the short runs of equal top bits by the full value) and one
// union-find pass, O(f α(t)); O(d log top) over the d deaths (a heap of the
// top ones). threads >= 2: the keys, the sort and its runs on the threads,
// the pass's random reads of the triangles' rows on a second thread
// (pipelined_pass.hpp); the same result.
std::vector<Void> persistent_voids(const Index* tetrahedra, const double* points,
                                   std::size_t n_tets, const DualGraph& dual,
                                   const std::vector<double>& tet_values,
                                   const std::vector<double>& triangle_values, std::size_t top,
                                   int threads = 1);

// The tetrahedra of a void just before it fills up, ascending: a flood fill
// from its tetrahedron through the triangles the pass met before its death
// (larger value, or equal value and larger index), never across the hull.
// Allocates its two t-entry buffers once; each call costs O(size of the void).
class VoidMembers {
 public:
  VoidMembers(const Index* neighbors, std::size_t n_tets, const double* triangle_values);
  std::vector<Index> operator()(const Void& v);
  // row in the dual's triangles of face k of tetrahedron x
  Index face_triangle(Index x, int k) const;

 private:
  const Index* neighbors_;
  std::size_t n_tets_;
  const double* values_;
  std::vector<std::int64_t> start_;  // first triangle each tetrahedron lists
  std::vector<char> inside_;
  std::vector<Index> queue_;
};

}  // namespace lexfilter
