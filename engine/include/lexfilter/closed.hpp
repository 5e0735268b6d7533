// The closed (watertight) pipeline: points -> oriented triangles.
//
// This header is the seam between the engine and its front ends (the Python
// binding, the MeshLab plugins): they fill ClosedInput from their own data and
// read ClosedResult back, nothing else. ClosedComplex keeps the stages of one
// cloud for many reconstructions with new seeds (lexfilter.Reconstructor).
//
// Numbering: the points are renumbered internally along a Morton curve
// (spatial.hpp) exactly as the Python pipeline does, so tetrahedron indices
// (ClosedResult.tet_labels, SeedReport.tetrahedra, Void.tetrahedron) are
// those of lexfilter.Reconstructor; faces index the input rows.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "lexfilter/cleanups.hpp"
#include "lexfilter/delaunay.hpp"
#include "lexfilter/dual.hpp"
#include "lexfilter/seeds.hpp"
#include "lexfilter/spatial.hpp"
#include "lexfilter/voids.hpp"

namespace lexfilter {

// Reports progress: stage name and fraction in [0, 1]; returning false asks
// the engine to stop (it then throws lexfilter::Error("cancelled")).
using Progress = std::function<bool(const char* stage, double fraction)>;

struct ClosedInput {
  const double* points = nullptr;   // (n, 3), row-major
  std::size_t n_points = 0;
  // "auto" (explicit with inside markers, else "labelling"), "explicit",
  // "normals", "persistence" or "labelling" (autolabel.hpp's confident
  // tetrahedra on both sides, with its trust checks and persistence
  // fallbacks; seeds.hpp)
  std::string seeds = "auto";
  // inside / outside marker points (k, 3), row-major, not part of the cloud:
  // each selects the Delaunay tetrahedron containing it (beyond the convex
  // hull is always outside)
  std::vector<double> inside;
  std::vector<double> outside;
  // k-label regions: group i (k_i, 3) gets label i + 1; replaces `seeds`
  std::vector<std::vector<double>> regions;
  // (n, 3) outward normals, one per point, or nullptr; "normals" offsets at
  // most max_normal_seeds evenly spaced points with non-zero normals;
  // "labelling" takes them as a hint only (autolabel.hpp)
  const double* normals = nullptr;
  std::size_t max_normal_seeds = 4096;
  // persistence: the voids whose ratio birth / death is >= min_persistence
  // (>= 1) among the top_voids most persistent ones
  double min_persistence = 2.0;
  std::size_t top_voids = 16;
  // seeds "labelling": the scale-aware seeds of noise_labels.hpp may replace the
  // ball labelling on noisy clouds (false: the ball labelling alone, as before them)
  bool noise_labels = true;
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
                                     // oriented from inside to outside (from the
                                     // higher label to the lower), in the §1
                                     // triangle order, smallest index first
  std::int64_t points_used = 0;      // input points on a face
  std::int64_t points_dropped = 0;   // duplicates the triangulation merged
  std::int64_t inside_seeds = 0;     // seed dual vertices with label >= 1 / label 0
  std::int64_t outside_seeds = 0;
  std::string seed_message;          // which seeds were used, for the log (= seeds.message)
  Topology topology;
  // added with the engine's closed pipeline
  std::int64_t n_tetrahedra = 0;     // finite Delaunay tetrahedra
  std::int64_t n_triangles = 0;      // Delaunay triangles (dual edges)
  std::vector<std::int32_t> dropped_points;  // input rows that are not vertices, ascending
  // seconds per stage, in run order. On two threads the plain cut builds its
  // faces on the second one as it goes: "cut" then holds most of the faces'
  // work and "output" only what is left after the union-find
  std::vector<std::pair<std::string, double>> timings;
  // what the clean-ups changed (all zero unless asked for)
  ManifoldReport manifold;
  InsertionReport insertion;
  // added with the seed sources
  std::vector<std::int32_t> tet_labels;  // (t,) label of every tetrahedron (internal numbering)
  SeedReport seeds;                      // which seeds, where from, void persistences
};

// The topology measures of a triangle mesh (m faces, rows of 3 vertex
// indices), as lexfilter.reconstruction.surface_topology computes them;
// n_vertices counts the vertices on a face. threads: as stage_threads(threads,
// m), the same result for every count (topology.hpp).
Topology surface_topology(const std::int32_t* faces, std::size_t m, int threads = 0);

// A triangulation computed elsewhere (the Python API's qhull backend), in
// the internal numbering of prepare_points, viewed during construction only.
struct AdoptedTriangulation {
  const double* points = nullptr;          // (n, 3) input rows
  std::size_t n_points = 0;
  const double* local = nullptr;           // (n, 3) the triangulated coordinates
  const Index* point_ids = nullptr;        // (n,) internal vertex -> input row
  double centroid[3] = {0.0, 0.0, 0.0};
  double scale = 1.0;
  const Index* tetrahedra = nullptr;       // (t, 4)
  const Index* neighbors = nullptr;        // (t, 4), -1 across the hull
  std::size_t n_tets = 0;
  const Index* vertex_of_point = nullptr;  // (n,) the vertex standing for each point
  const std::int8_t* signs = nullptr;      // (t,) +1 / -1 row orientation; nullptr: all +1
};

// The stages of one cloud, computed on first use and kept: Delaunay at
// construction, then the triangle order, the dual graph (what walks it asks
// for it: voids, reuse, clean-ups), filtration values, voids, point locator
// and (with reuse) the maximum spanning forest.
// Calls from several threads are serialised (one runs at a time).
class ClosedComplex {
 public:
  // Checks the points (InvalidInputError, DegenerateInputError), numbers
  // them (spatial.hpp), triangulates. threads: 0 = the engine's default.
  ClosedComplex(const double* points, std::size_t n, int threads = 0,
                const Progress& progress = {});
  // Adopts a triangulation (copied); the dual graph is built here (it
  // checks the neighbours).
  ClosedComplex(const AdoptedTriangulation& adopted, int threads = 0);
  ~ClosedComplex();
  ClosedComplex(const ClosedComplex&) = delete;
  ClosedComplex& operator=(const ClosedComplex&) = delete;

  std::size_t n_points() const;
  const PreparedPoints& prepared() const;
  const Tetrahedralization& tetrahedralization() const;  // internal numbering
  const DualGraph& dual();                      // built on first use
  const std::vector<Index>& dropped_points() const;  // input rows, ascending
  const std::vector<Index>& order();            // triangles, smallest first
  const std::vector<double>& tet_values();      // filtration (voids.hpp)
  const std::vector<double>& triangle_values();
  const std::vector<Void>& voids(std::size_t top = 16);
  std::vector<Index> void_members(const Void& v);
  // tetrahedron containing each of the k query points (input coordinates),
  // -1 beyond the convex hull
  std::vector<Index> locate(const double* xyz, std::size_t k);

  // The seeds the input asks for (seeds.hpp); SeedError / InvalidInputError
  // with the Python API's messages.
  SeedReport resolve_seeds(const ClosedInput& input);

  // Seeds, cut, oriented faces, topology. reuse: the first call builds the
  // maximum spanning forest and every call cuts on it (same result).
  // make_manifold / insert_skipped_points relabel after the cut (cleanups.hpp;
  // reports in ClosedResult::manifold / insertion), as _closed.py does.
  ClosedResult reconstruct(const ClosedInput& input, bool reuse = false,
                           const Progress& progress = {});

  // The cut faces of a labelling of the n_tets + 1 dual vertices (input
  // numbering, oriented out of the higher label, in the triangle order).
  std::vector<std::int32_t> oriented_faces(const std::int32_t* labels);

  // Seconds of the stages computed so far, in order.
  const std::vector<std::pair<std::string, double>>& stage_timings() const;

  struct State;  // opaque (closed_state.hpp)

 private:
  std::unique_ptr<State> s_;
};

// One reconstruction: ClosedComplex(points).reconstruct(input).
// Throws InvalidInputError (NaN/inf, bad sizes), DegenerateInputError
// (fewer than 4 points, coplanar), SeedError (marker outside the hull,
// different labels in one tetrahedron, no enclosed void, unusable normals).
ClosedResult reconstruct_closed(const ClosedInput& input, const Progress& progress = {});

}  // namespace lexfilter
