// Point location in a tetrahedralisation given as arrays, after the CGAL
// structure is gone (lexfilter/geometry/_locate.py's walk).
#pragma once

#include <cstddef>
#include <cstdint>

#include "lexfilter/delaunay.hpp"

namespace lexfilter {

// For each query q (row-major (nq, 3)), walk from tetrahedron starts[i]:
// cross a face that separates q from the tetrahedron's opposite vertex (the
// face tried first rotates with the step count, so the walk does not
// cycle; a flat tetrahedron's face is never crossed), until none does.
// out[i] = the tetrahedron reached, -1 when the walk leaves the hull, -2
// when it gave up after max_steps (the caller then decides). Floating-point
// orientation tests, the same expressions as the Python reference, so the
// same tetrahedron is returned; O(steps) per query.
void walk_locate(const double* points, const Index* tetrahedra, const Index* neighbors,
                 const double* queries, const Index* starts, std::size_t nq,
                 std::int64_t max_steps, std::int64_t* out);

}  // namespace lexfilter
