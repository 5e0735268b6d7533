// What a vertex selection made with MeshLab's own tools (rectangle
// selection, conditional selection) means to the two pipelines. One
// implementation for every front end: the Python API, the CLI and both
// MeshLab hosts call these, so a selection gives the same seeds and the same
// boundary everywhere.
//
// Closed, "selected part": the selected vertices are a part of the object's
// surface sample (e.g. a rectangle dragged across a tube of a torus, through
// its whole depth, or a conditional selection of a knob). They stay in the
// cloud. The part's seed is the centroid of the largest-volume tetrahedron of
// the Delaunay triangulation of the selected vertices alone: the deepest
// cell the part spans, which lies inside the object when the part is
// locally convex (a slab of a tube, a cap, a limb) and outside when the part
// is the rim of a hole or cavity (then the user marks it "outside"). Flat
// selections (a patch one point thick) span only slivers: refused.
//
// Open, "selected region": the selected vertices are the patch region; its
// boundary is the region's outer ring of vertices. The region is projected
// onto its least-squares plane (principal axes of the selected vertices),
// triangulated in 2D (Delaunay), and its outline is the chi-shape of that
// triangulation (Duckham, Kulik, Worboys, Galton, "Efficient generation of
// simple polygons for characterizing the shape of a set of points in the
// plane", Pattern Recognition 41, 2008): starting from the convex hull,
// the longest boundary edge is dug out, as long as it is longer than
// `max_edge` and its triangle's third vertex is not on the outline yet, so
// the outline stays one simple polygon through selected vertices. The
// region must be a height field over its plane (any one-sided scan region,
// a cap up to a hemisphere).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace lexfilter {

// The selected part's seed point (see above).
//
// points: (n, 3) row-major; selected: k distinct indices into points.
// Throws InvalidInputError for an index out of range or repeated,
// SeedError when the selection has fewer than 4 vertices or spans no
// volume (a flat patch). Time O(k log k) expected.
std::array<double, 3> selected_part_seed(const double* points, std::size_t n,
                                         const std::int32_t* selected, std::size_t k);

struct RegionRing {
  // the outline as indices into points, each once, in order around the
  // region; it starts at its smallest index and goes on to the smaller of
  // that vertex's two neighbours (independent of the input order)
  std::vector<std::int32_t> ring;
  double max_edge = 0.0;   // the digging threshold used (2D length)
  std::size_t dug = 0;     // triangles dug out beyond the convex hull
};

// The outer ring of the selected region (see above).
//
// max_edge <= 0: automatic, kRingEdgeFactor x the median edge length of the
// region's 2D Delaunay triangulation. Throws InvalidInputError for a bad
// index, BoundaryError when fewer than 3 vertices are selected or they lie
// on one line in the projection. Time O(k log k).
constexpr double kRingEdgeFactor = 3.0;
RegionRing selected_region_ring(const double* points, std::size_t n,
                                const std::int32_t* selected, std::size_t k,
                                double max_edge = 0.0);

}  // namespace lexfilter
