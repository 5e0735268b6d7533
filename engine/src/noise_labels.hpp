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
//    point takes the median spacing of its k nearest inliers (CGAL kd-tree;
//    for every vertex, the same answers searched along the Delaunay graph);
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
// The labels of auto_label are replaced only where the noise is wider than
// the sampling and there are enclosed big balls: when the neighbourhoods of
// the points are thick (median over the inliers of sqrt(smallest / middle
// eigenvalue) of the covariance of each point's k + 1 nearest, at least
// min_thickness: noise-free shapes of benchmarks/shapes.py at most 0.37,
// sparse ones included; sigma 1-2 % of the diagonal with about one sample
// per sigma 0.62-0.66; sigma 0.5 %: 0.41, left to the balls), or when the
// ball labelling fails as it does on noise (more than max_outside_share of
// the enclosed big balls outside and a seed on each side of fewer than
// max_two_sided_share of the points). An "enclosed" component of a
// noise-free cloud can be an outside pocket (the holes of a porous block,
// the gap between two legs: big balls that meet the outside's only through
// smaller ones), which the ball labelling rightly puts outside: that is why
// it is not enough. Nothing is computed when the ball labelling has a seed
// on each side of nearly every point (check_below_two_sided).
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "lexfilter/autolabel.hpp"

namespace lexfilter::detail {

struct NoiseLabelOptions {
  int neighbours = 8;               // k of the k-NN spacing
  double outlier_ratio = 3.0;       // inliers: k-NN distance <= this x the median
  double big_ratio = 1.5;           // big ball: radius >= this x the local spacing
  std::int64_t min_component = 10;  // enclosed components with fewer big balls: not seeds
  double check_below_two_sided = 0.9;  // nothing checked when auto_label has a seed on
                                       // each side of at least this share of the points
  double min_thickness = 0.5;          // noise: median neighbourhood thickness at least
  double max_outside_share = 0.5;      // or auto_label puts more of the enclosed big balls
  double max_two_sided_share = 0.3;    // outside and has a seed on each side of fewer points
  double band = 0.5;                // half-width of the uncertain band, x the spacing
  int ball_neighbours = 16;         // nearest ball centres searched per tetrahedron
};

// Replaces out's labels, confidence, seeds and counts with the scale-aware
// ones (and sets out.noise_mode) when auto_label's labels fail as above;
// otherwise leaves them unchanged. The diagnostics (thickness,
// enclosed_components, enclosed_outside_share, outliers) are computed only
// when two_sided_share is below check_below_two_sided (else they stay 0).
// `ball(i, centre, radius)` writes the circumscribed ball of tetrahedron i
// (auto_label's, radius +inf for a flat one); called for every tetrahedron,
// concurrently, only past that check. Deterministic. O((n + t) k log n).
void apply_noise_labels(const double* points, std::size_t n, const Index* tets,
                        const Index* nbrs, std::size_t t,
                        const std::function<void(std::size_t, double*, double*)>& ball,
                        double min_confidence, int threads, AutoLabels& out,
                        const NoiseLabelOptions& options = {});

}  // namespace lexfilter::detail
