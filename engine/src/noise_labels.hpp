// Scale-aware seeds for noisy clouds (issue 19), called at the end of
// auto_label (autolabel.cpp).
//
// Where the noise is wider than the sample spacing the Delaunay balls of
// the noise layer are small and meet at random angles: Power Crust's ball
// intersections no longer see sides there, and the greedy pass chains the
// inside to the outside through that layer. What stays reliable are the
// balls much bigger than the local spacing (Eigencrust's and Power Crust's
// observation that only big polar balls carry the medial axis):
//
// 1. local spacing: each point's distance to its k-th nearest neighbour;
//    outliers (k-NN distance over 3x the median) do not define it, every
//    point takes the median spacing of its k nearest inliers (CGAL kd-tree);
// 2. big ball: circumradius >= big_ratio x the spacing at its tetrahedron
//    (median over its vertices); big balls sharing a triangle and meeting
//    at a positive angle (Power Crust's "same side"), and big balls on the
//    hull with the outside, form components;
// 3. the component of the outside is outside; a component the noise layer
//    encloses (at least min_component big balls) is inside;
// 4. the rest, the noise layer, is labelled by which of the two unions of
//    big balls is nearer (the additively weighted distance |x - c| - r
//    from the tetrahedron's centroid, over the nearest centres): a seed
//    where the difference exceeds band x the local spacing, uncertain in
//    the band between, which the min cut decides.
//
// The labels of auto_label are replaced only when they contradict step 3:
// when they put more than max_outside_share of the enclosed big balls
// outside (on noise-free clouds they agree with it and nothing changes).
#pragma once

#include <cstddef>
#include <vector>

#include "lexfilter/autolabel.hpp"

namespace lexfilter::detail {

struct NoiseLabelOptions {
  int neighbours = 8;               // k of the k-NN spacing
  double outlier_ratio = 3.0;       // inliers: k-NN distance <= this x the median
  double big_ratio = 1.5;           // big ball: radius >= this x the local spacing
  std::int64_t min_component = 10;  // enclosed components with fewer big balls: not seeds
  double max_outside_share = 0.9;   // auto_label trusted unless it puts more outside
  double band = 0.5;                // half-width of the uncertain band, x the spacing
  int ball_neighbours = 16;         // nearest ball centres searched per tetrahedron
};

// Replaces out's labels, confidence, seeds and counts with the scale-aware
// ones (and sets out.noise_mode) when auto_label's labels contradict the
// enclosed big balls; otherwise leaves out unchanged except for the
// diagnostic counts (enclosed_big_balls). `centre`, `radius`: the
// circumscribed balls of auto_label (radius +inf for flat tetrahedra).
// Deterministic. O((n + t) k log n).
void apply_noise_labels(const double* points, std::size_t n, const Index* tets,
                        const Index* nbrs, std::size_t t, const std::vector<double>& centre,
                        const std::vector<double>& radius, double min_confidence, int threads,
                        AutoLabels& out, const NoiseLabelOptions& options = {});

}  // namespace lexfilter::detail
