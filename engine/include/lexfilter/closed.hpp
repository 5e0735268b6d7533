// The closed (watertight) pipeline: points -> oriented triangles.
//
// This header is the seam between the engine and its front ends (the Python
// binding, the MeshLab plugins): they fill ClosedInput from their own data and
// read ClosedResult back, nothing else.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "lexfilter/cleanups.hpp"

namespace lexfilter {

// Reports progress: stage name and fraction in [0, 1]; returning false asks
// the engine to stop (it then throws lexfilter::Error("cancelled")).
using Progress = std::function<bool(const char* stage, double fraction)>;

struct ClosedInput {
  const double* points = nullptr;   // (n, 3), row-major
  std::size_t n_points = 0;
  // inside / outside marker points (k, 3), row-major, not part of the cloud:
  // each selects the Delaunay tetrahedron containing it (beyond the convex
  // hull is always outside)
  std::vector<double> inside;
  std::vector<double> outside;
  // with no inside marker: automatic seeds, the enclosed voids of the
  // Delaunay filtration whose persistence ratio is >= min_persistence
  double min_persistence = 2.0;
  bool make_manifold = false;
  bool insert_skipped_points = false;
  int threads = 0;                   // 0 = the engine's default
};

struct Topology {
  std::int64_t n_vertices = 0;       // vertices referenced by a face
  std::int64_t n_edges = 0;
  std::int64_t n_faces = 0;
  std::int64_t boundary_edges = 0;
  std::int64_t non_manifold_edges = 0;
  std::int64_t non_manifold_vertices = 0;
  std::int64_t connected_components = 0;
  std::int64_t euler_characteristic = 0;
  std::int64_t genus = -1;           // -1 when not a closed orientable 2-manifold
  bool watertight = false;
  bool two_manifold = false;
  // added with the engine's closed pipeline (as lexfilter's SurfaceTopology)
  std::int64_t boundary_loops = 0;   // connected components of the boundary edges
  bool oriented = true;              // every 2-face edge run in opposite directions
};

struct ClosedResult {
  std::vector<std::int32_t> faces;   // (m, 3) indices into the input points,
                                     // oriented from inside to outside,
                                     // in the §1 triangle order
  std::int64_t points_used = 0;      // input points on a face
  std::int64_t points_dropped = 0;   // duplicates the triangulation merged
  std::int64_t inside_seeds = 0;     // tetrahedra seeded inside / outside
  std::int64_t outside_seeds = 0;
  std::string seed_message;          // which seeds were used, for the log
  Topology topology;
  // added with the engine's closed pipeline
  std::int64_t n_tetrahedra = 0;     // finite Delaunay tetrahedra
  std::int64_t n_triangles = 0;      // Delaunay triangles (dual edges)
  std::vector<std::int32_t> dropped_points;  // input rows that are not vertices, ascending
  std::vector<std::pair<std::string, double>> timings;  // seconds per stage, in run order
  // what the clean-ups changed (all zero unless asked for)
  ManifoldReport manifold;
  InsertionReport insertion;
};

// The topology measures of a triangle mesh (m faces, rows of 3 vertex
// indices), as lexfilter.reconstruction.surface_topology computes them.
Topology surface_topology(const std::int32_t* faces, std::size_t m);

// Throws InvalidInputError (NaN/inf, bad sizes), DegenerateInputError
// (fewer than 4 points, coplanar), SeedError (marker outside the hull, inside
// and outside in one tetrahedron, no enclosed void).
ClosedResult reconstruct_closed(const ClosedInput& input, const Progress& progress = {});

}  // namespace lexfilter
