// The internal numbering and coordinates the pipelines triangulate
// (lexfilter/geometry/_spatial.py and lexfilter.Reconstructor, bit for bit).
//
// Points are renumbered along the Morton (Z-order) curve of their bounding
// box (memory locality of every later stage), translated to their centroid
// and, when their extent is tiny or huge, multiplied by a power of two
// (exact). The Delaunay tetrahedra, their triangles and every tie rule that
// reads a tetrahedron or triangle index then see the numbering of the
// Python pipeline, so both give the same tetrahedron labels and seeds.
#pragma once

#include <cstddef>
#include <vector>

#include "lexfilter/delaunay.hpp"

namespace lexfilter {

// Indices of the n points (row-major (n, 3), finite) along the Morton curve
// of their bounding box, `bits` (1..21) per axis; stable (equal codes keep
// their input order). O(n); fewer bits, fewer radix passes (3 for 10 bits).
std::vector<Index> spatial_order(const double* xyz, std::size_t n, int bits = 21);

struct PreparedPoints {
  double centroid[3] = {0.0, 0.0, 0.0};  // mean of the rows, summed in row order
  double scale = 1.0;                     // power of two, 1 for an ordinary extent
  std::vector<Index> point_ids;           // internal vertex -> input row
  std::vector<Index> internal_ids;        // input row -> internal vertex
  std::vector<double> local;              // (n, 3) (points[point_ids] - centroid) * scale
};

// The numbering and coordinates above. Scale: 1 when the largest absolute
// centred coordinate lies in [2^-64, 2^64] (or is 0), else the power of two
// taking it into [1, 2). O(n).
PreparedPoints prepare_points(const double* xyz, std::size_t n);

// The same centroid, scale and coordinates with the rows kept in their input
// order (point_ids and internal_ids empty): for a triangulation numbered as
// the input. O(n).
PreparedPoints centred_points(const double* xyz, std::size_t n);

}  // namespace lexfilter
