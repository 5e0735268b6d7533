// 3D Delaunay triangulation on CGAL (exact predicates), canonical output.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lexfilter {

using Index = std::int32_t;  // vertices, tetrahedra, triangles: < 2**31 - 1

struct DelaunayOptions {
  int threads = 0;                  // see stage_threads (threads.hpp); 0 = default
  const double* queries = nullptr;  // (q, 3) points to locate, row-major
  std::size_t n_queries = 0;
};

struct Tetrahedralization {
  // (t, 4) indices into the points; every row positively oriented
  // (CGAL's orientation), the ascending tuple (a, b, c, d) or (a, b, d, c)
  // when that is the positive one; rows sorted by their sorted tuple
  std::vector<Index> tetrahedra;
  // (t, 4): neighbors[4 j + k] is the tetrahedron across the face of j
  // opposite its vertex k, -1 across the convex hull
  std::vector<Index> neighbors;
  // (n,): the point whose vertex represents point i: i, or for an exact
  // duplicate the smallest index among its copies
  std::vector<Index> vertex_of_point;
  // (q,): the tetrahedron containing each query (CGAL's locate, exact), -1
  // beyond the convex hull; on a shared face one of its tetrahedra
  std::vector<Index> located;
  int threads_used = 1;
  std::size_t n_tetrahedra() const { return tetrahedra.size() / 4; }
};

// Checks points as the Python API does: InvalidInputError for a NaN or
// infinite coordinate or one beyond +-1e50 (with today's messages; `name`
// is the argument's name in them), DegenerateInputError for fewer than
// `min_points` points (4: a cloud to triangulate).
void check_points(const double* xyz, std::size_t n, const char* name = "points",
                  std::size_t min_points = 4);

// The Delaunay triangulation of the n points xyz (row-major (n, 3)).
//
// Throws DegenerateInputError when the points span less than 3 dimensions
// or are fewer than 4, InvalidInputError for non-finite coordinates or more
// than 2**31 - 2 points or tetrahedra. The output is canonical: it does not
// depend on the insertion order nor on the number of threads (CGAL breaks
// cospherical ties by a symbolic perturbation on the coordinates). Exact
// duplicates are represented by one vertex (vertex_of_point). Time
// O(n log n) expected; the CGAL structure is freed before the final sort.
Tetrahedralization delaunay_3d(const double* xyz, std::size_t n,
                               const DelaunayOptions& options = {});

// Whether the engine was built with TBB (parallel insertion) and the CGAL
// version it was built against.
bool has_tbb();
const char* cgal_version();

}  // namespace lexfilter
