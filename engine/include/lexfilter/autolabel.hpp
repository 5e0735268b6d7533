// Automatic inside/outside labelling of the Delaunay tetrahedra (issue 19):
// seeds on both sides for the lexicographic min cut, with a confidence per
// tetrahedron, from the points alone (normals, when given, are only a hint).
//
// The anchors and what is taken from each:
// - Power Crust (Amenta, Choi, Kolluri 2001): two balls on the same side of
//   a densely sampled surface intersect deeply, balls on opposite sides at a
//   shallow angle. Every pair of circumscribed balls sharing a triangle gives
//   w = (r1^2 + r2^2 - d^2) / (2 r1 r2) in [-1, 1] (the cosine of the angle
//   at which the spheres meet; a hull triangle: s / r against the outside
//   half-space), "same side" when w > 0, "opposite" when w < 0, strength
//   |w|. The poles of each sample (farthest incident circumcentre, and the
//   farthest one on the other side) are an "opposite" pair of strength
//   pole_weight.
// - Tight Cocone (Dey, Goswami 2003): label from the outside inwards, keep
//   only what is certain and leave the doubtful tetrahedra to a later pass:
//   the strong constraints (|w| >= tau) are taken greedily, strongest first,
//   into a union-find with parity (a contradicting one is a conflict and is
//   dropped), which makes clusters of tetrahedra with known relative sides.
// - Eigencrust (Kolluri, Shewchuk, O'Brien 2004): a global vote for what
//   the greedy pass leaves open, robust to noise. The clusters are the
//   vertices of a signed graph whose edges are all the weaker constraints
//   between them; the cluster of the outside is fixed to -1 and the others
//   get the x minimising sum a_e (x_u - sigma_e x_v)^2 (the signed Laplacian
//   with one Dirichlet vertex, the linear relaxation of Eigencrust's
//   spectral partition; conjugate gradients, Eigen). sign(x) is the label,
//   |x| in [0, 1] the confidence: 1 where every path agrees, towards 0 where
//   they contradict each other.
// - The persistence voids are the fallback where the labelling is not
//   trusted (seeds.cpp's labelling source), and seeds="persistence" alone.
//
// Only tetrahedra with confidence >= min_confidence are seeds; small
// islands of equally labelled seeds are dropped (a flat tetrahedron between
// surface samples labelled the wrong way would otherwise become an extra
// component of the surface). The min cut decides the rest, so the surface
// stays the lexicographic optimum for these seeds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "lexfilter/delaunay.hpp"

namespace lexfilter {

struct AutoLabelOptions {
  double tau = 0.8;              // strength of a constraint the greedy pass takes
  double pole_weight = 0.7;      // strength of the pole pairs' "opposite" constraints
  double min_confidence = 0.5;   // seeds: confidence at least this
  double min_island_share = 0.01;   // seed islands smaller than this share of the
  std::int64_t min_island_tets = 10;  // largest of their label (or than this) are dropped
  int max_iterations = 300;      // conjugate gradients of the vote
  double tolerance = 1e-4;       // their relative residual
  // (n, 3) normals, optional: they only choose in which directions each
  // sample's poles are searched (which tetrahedra form its opposite pair);
  // the side of anything still comes from the balls. Zero rows: no hint.
  const double* normals = nullptr;
  int threads = 0;               // see stage_threads; 0 = default
  // the scale-aware seeds where the noise is wider than the sampling
  // (engine/src/noise_labels.hpp); false: the ball labelling alone
  bool noise_labels = true;
};

struct AutoLabels {
  // (t + 1,): 1 inside, 0 outside, for every tetrahedron and (last) the
  // infinite vertex, which is always outside with confidence 1
  std::vector<std::int8_t> labels;
  std::vector<float> confidence;    // (t + 1,) in [0, 1]
  std::vector<std::uint8_t> seed;   // (t + 1,) 1 where the tetrahedron is a seed
  std::int64_t inside_seeds = 0;    // finite tetrahedra seeded inside / outside
  std::int64_t outside_seeds = 0;
  std::int64_t uncertain = 0;       // finite tetrahedra that are not seeds
  std::int64_t island_tets_dropped = 0;
  std::int64_t conflicts = 0;       // strong constraints contradicting stronger ones
  std::int64_t pole_pairs = 0;
  std::int64_t clusters_voted = 0;  // unknowns of the vote
  int vote_iterations = 0;
  // points incident to a seed on each side: near 1 for a closed surface,
  // small for an open scan (both sides of a sheet are outside)
  double two_sided_share = 0.0;
  // scale-aware check (engine/src/noise_labels.hpp), made only when fewer
  // than 90 % of the points have a seed on each side (else these stay 0):
  // the median thickness of the points' neighbourhoods (noise: >= 0.5),
  // components of big balls (radius >= 1.5x the local spacing) enclosed by
  // the point cloud, the share of their balls the ball labelling puts
  // outside, and whether the labels were replaced by the scale-aware ones
  // (noise wider than the sampling; then the counts, shares and seeds above
  // are the new labels')
  double thickness = 0.0;  // estimated on ~20k vertices where that rules a thick layer out
  std::int64_t enclosed_components = 0;
  double enclosed_outside_share = 0.0;
  std::int64_t outliers = 0;        // points whose k-NN distance is over 2.5x their neighbours'
  bool noise_mode = false;
  double ball_two_sided_share = 0.0;  // two_sided_share of the ball labelling (before a switch)
  std::vector<std::pair<std::string, double>> timings;  // seconds per step
};

// The labelling of the Delaunay tetrahedralization (tetrahedra, neighbors as
// in Tetrahedralization: (t, 4) rows, -1 across the hull) of the n points.
//
// Preconditions: the triangulation is the Delaunay triangulation of the
// points (any positive or negative orientation of the rows), neighbours
// symmetric; InvalidInputError for indices out of range. Deterministic: the
// result depends neither on the thread count nor on the machine load.
// Complexity: O(t) for the balls and constraints, O(t) for the bucketed
// greedy pass, O(k * nnz) for k conjugate-gradient iterations of the vote
// (on the clusters the greedy pass left apart from the outside only).
AutoLabels auto_label(const double* points, std::size_t n, const Index* tetrahedra,
                      const Index* neighbors, std::size_t n_tets,
                      const AutoLabelOptions& options = {});

}  // namespace lexfilter
