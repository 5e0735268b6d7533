// Scale-aware seeds for noisy clouds (noise_labels.hpp): k-NN spacing,
// components of big balls, the band labelling of the noise layer. The k-NN
// of every vertex are searched along the Delaunay graph (exactly CGAL's
// kd-tree answers where they have no ties; the tree answers the rest).
#include "noise_labels.hpp"

#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/property_map.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <boost/iterator/counting_iterator.hpp>

#include "lexfilter/cleanups.hpp"
#include "lexfilter/spatial.hpp"
#include "lexfilter/union_find.hpp"
#include "parallel.hpp"

namespace lexfilter::detail {

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using PointMap = CGAL::Pointer_property_map<Point>::type;
using Traits = CGAL::Search_traits_adapter<std::size_t, PointMap, CGAL::Search_traits_3<Kernel>>;
using Search = CGAL::Orthogonal_k_neighbor_search<Traits>;
using Tree = Search::Tree;

// A kd-tree over some points (indices into `points` are the results).
class PointTree {
 public:
  explicit PointTree(std::vector<Point> points)
      : points_(std::move(points)),
        map_(CGAL::make_property_map(points_)),
        tree_(boost::counting_iterator<std::size_t>(0),
              boost::counting_iterator<std::size_t>(points_.size()), Tree::Splitter(),
              Traits(map_)),
        distance_(map_) {
    tree_.build();  // before the (concurrent, read-only) queries
  }
  std::size_t size() const { return points_.size(); }
  // the k nearest (index, distance), nearest first
  template <class F>
  void nearest(const Point& q, int k, const F& visit) const {
    Search search(tree_, q, unsigned(std::min<std::size_t>(k, points_.size())), 0.0, true,
                  distance_);
    for (const auto& hit : search) visit(hit.first, std::sqrt(hit.second));
  }

 private:
  std::vector<Point> points_;
  PointMap map_;
  Tree tree_;
  Search::Distance distance_;
};

// The Delaunay graph of the vertices point[0], ..., point[m - 1] (CSR over
// these local numbers, local[p] the number of point p, neighbours in no
// particular order), from the tetrahedra around each (`around`, as
// cleanups.hpp's vertex_tetrahedra gives them). The vertices are visited in
// their local order, which in a spatial order of the vertices keeps the
// tetrahedra read near each other. O(n + t).
struct DelaunayGraph {
  std::vector<std::int64_t> indptr;
  std::vector<Index> nbr;
};

DelaunayGraph delaunay_graph(const Index* tets, const VertexTetrahedra& around,
                             const std::vector<std::size_t>& point, const std::vector<Index>& local,
                             int threads) {
  const std::size_t m = point.size();
  const int ranges = std::max(1, threads);
  // per range of vertices: their neighbour lists one after the other (a
  // stamp per vertex marks the neighbours already listed), then concatenated
  std::vector<std::vector<Index>> lists(static_cast<std::size_t>(ranges));
  std::vector<std::int64_t> count(m + 1, 0);
  for_each_range(ranges, m, [&](std::size_t r, std::size_t first, std::size_t last) {
    std::vector<std::uint32_t> stamp(m, 0);
    std::vector<Index>& list = lists[r];
    list.reserve(16 * (last - first));
    for (std::size_t v = first; v < last; ++v) {
      const std::uint32_t mark = std::uint32_t(v) + 1;
      stamp[v] = mark;
      const std::size_t before = list.size();
      for (std::int64_t a = around.indptr[point[v]]; a < around.indptr[point[v] + 1]; ++a) {
        const Index* q = tets + 4 * std::size_t(around.tets[std::size_t(a)]);
        for (int c = 0; c < 4; ++c) {
          const Index w = local[q[c]];
          if (stamp[w] != mark) {
            stamp[w] = mark;
            list.push_back(w);
          }
        }
      }
      count[v + 1] = std::int64_t(list.size() - before);
    }
  });
  DelaunayGraph g;
  g.indptr = std::move(count);
  for (std::size_t v = 0; v < m; ++v) g.indptr[v + 1] += g.indptr[v];
  g.nbr.reserve(std::size_t(g.indptr[m]));
  for (auto& list : lists) {
    g.nbr.insert(g.nbr.end(), list.begin(), list.end());
    std::vector<Index>().swap(list);
  }
  return g;
}

// The neighbours of point v in the Delaunay graph (repeats allowed), by a
// walk from a tetrahedron containing v (incident[v]) across its faces
// through v: the tetrahedra around a vertex are connected that way (its
// link is a sphere, or a disk on the hull), so this is delaunay_graph's
// graph without the incidence lists, for a few queries. One per thread.
class StarWalk {
 public:
  StarWalk(const Index* tets, const Index* nbrs, const Index* incident, std::size_t t)
      : tets_(tets), nbrs_(nbrs), incident_(incident), stamp_(t, 0) {}
  template <class F>
  void operator()(Index v, const F& f) {
    if (++generation_ == 0) {  // wrapped around: start the stamps afresh
      std::fill(stamp_.begin(), stamp_.end(), 0u);
      generation_ = 1;
    }
    const Index start = incident_[std::size_t(v)];
    stamp_[std::size_t(start)] = generation_;
    stack_.assign(1, start);
    while (!stack_.empty()) {
      const std::size_t i = std::size_t(stack_.back());
      stack_.pop_back();
      for (int c = 0; c < 4; ++c) {
        const Index w = tets_[4 * i + std::size_t(c)];
        if (w == v) continue;
        f(w);
        const Index j = nbrs_[4 * i + std::size_t(c)];  // across the face opposite w, through v
        if (j >= 0 && stamp_[std::size_t(j)] != generation_) {
          stamp_[std::size_t(j)] = generation_;
          stack_.push_back(j);
        }
      }
    }
  }

 private:
  const Index* tets_;
  const Index* nbrs_;
  const Index* incident_;
  std::vector<std::uint32_t> stamp_;  // per tetrahedron: seen in the walk `generation_`
  std::uint32_t generation_ = 0;
  std::vector<Index> stack_;
};

// A point found near a query: squared distance (as CGAL's kd-tree computes
// it), point number, whether its neighbours were searched.
struct Near {
  double d2;
  Index p;
  bool expanded;
};

// The `count` - 1 (< 16) nearest vertices of vertex q, q first, by
// increasing distance, searched along the Delaunay graph, then in
// out[count - 1] the nearest other vertex seen. The j-th nearest is a
// Delaunay neighbour of q or of a vertex strictly nearer (shrink the ball
// about q through it, keeping it tangent there, until it is empty: the
// points left on its sphere span a Delaunay cell whose other vertices are
// all strictly nearer to q, and the triangulation joins it to one of
// them). So the nearest candidates are expanded first until the `count` - 2
// best are all expanded: the (`count` - 1)-th and every vertex as far from
// q are then seen, and out[count - 1] ties with the (`count` - 1)-th
// exactly when a vertex does. False when two of these distances are equal
// (a kd-tree orders ties its own way) or there are fewer than `count`
// vertices in reach.
// `stamp` (one per point) marks the points already seen, with `*generation`.
// neighbours(v, f) calls f(w) on the neighbours w of v (repeats allowed);
// `size` vertices are numbered.
template <class Neighbours>
bool graph_nearest(const Neighbours& neighbours, std::size_t size, const double* points, Index q,
                   int count, std::uint32_t* stamp, std::uint32_t* generation, Near* out) {
  if (++*generation == 0) {  // wrapped around: start the stamps afresh
    std::fill(stamp, stamp + size, 0u);
    *generation = 1;
  }
  const std::uint32_t gen = *generation;
  const double* x = points + 3 * std::size_t(q);
  int m = 1;
  out[0] = {0.0, q, false};
  stamp[q] = gen;
  for (;;) {
    int s = 0;
    while (s < m && out[s].expanded) ++s;
    if (s == m || (m == count && s >= count - 2)) break;
    out[s].expanded = true;
    neighbours(out[s].p, [&](Index w) {
      if (stamp[w] == gen) return;
      stamp[w] = gen;
      const double* y = points + 3 * std::size_t(w);
      double d2 = (x[0] - y[0]) * (x[0] - y[0]);
      d2 += (x[1] - y[1]) * (x[1] - y[1]);
      d2 += (x[2] - y[2]) * (x[2] - y[2]);
      if (m == count && !(d2 < out[m - 1].d2)) return;
      int at = m < count ? m++ : m - 1;
      for (; at > 0 && d2 < out[at - 1].d2; --at) out[at] = out[at - 1];
      out[at] = {d2, w, false};
    });
  }
  if (m < count) return false;
  for (int a = 1; a < count; ++a)
    if (out[a].d2 == out[a - 1].d2) return false;
  return true;
}

// numpy's median (mean of the middle two) of v[0, size), reordered
double median_of(double* v, std::size_t size) {
  if (size == 0) return 0.0;
  const std::size_t h = size / 2;
  std::nth_element(v, v + h, v + size);
  const double hi = v[h];
  if (size % 2) return hi;
  return 0.5 * (hi + *std::max_element(v, v + h));
}
double median_of(std::vector<double>& v) { return median_of(v.data(), v.size()); }

double median4(double a, double b, double c, double d) {
  double v[4] = {a, b, c, d};
  std::sort(v, v + 4);
  return 0.5 * (v[1] + v[2]);
}

}  // namespace

void apply_noise_labels(const double* points, std::size_t n, const Index* tets,
                        const Index* nbrs, std::size_t t,
                        const std::function<void(std::size_t, double*, double*)>& ball,
                        double min_confidence, int threads, AutoLabels& out,
                        const NoiseLabelOptions& opt) {
  out.ball_two_sided_share = out.two_sided_share;
  // a seed on each side of nearly every point: the ball labelling sees the
  // surface (most noise-free shapes of benchmarks/shapes.py: >= 0.96);
  // nothing to check, nothing computed
  if (out.two_sided_share >= opt.check_below_two_sided) return;
  const auto t0 = std::chrono::steady_clock::now();
  auto t_step = t0;
  const auto step = [&](const char* name) {  // the time of a part of the check
    const auto now = std::chrono::steady_clock::now();
    out.timings.emplace_back(name, std::chrono::duration<double>(now - t_step).count());
    t_step = now;
  };
  const Index inf = Index(t);
  std::vector<Index> incident(n, -1);  // a tetrahedron containing each point, -1: none
  for (std::size_t i = 0; i < 4 * t; ++i) incident[tets[i]] = Index(i / 4);
  std::vector<std::size_t> vertices;
  for (std::size_t p = 0; p < n; ++p)
    if (incident[p] >= 0) vertices.push_back(p);
  if (vertices.size() <= std::size_t(opt.neighbours) + 1) return;

  // 1. k-NN spacing of every vertex, then the inliers' median around it
  std::vector<Point> pts;
  pts.reserve(vertices.size());
  for (std::size_t p : vertices) pts.emplace_back(points[3 * p], points[3 * p + 1], points[3 * p + 2]);
  const int k = opt.neighbours;
  std::vector<double> knn(vertices.size()), thickness(vertices.size());
  // the k nearest of each vertex (itself first), kept for its spacing below;
  // tied: the k-th and (k+1)-th are at the same distance
  std::vector<std::uint32_t> nearest(vertices.size() * std::size_t(k));
  std::vector<std::uint8_t> tied(vertices.size(), 0);
  // k-NN distance and thickness of vertex i's neighbourhood, its k + 1
  // nearest (itself first, by increasing distance) given by search(visit):
  // visit(j, distance) for each
  auto neighbourhood = [&](std::size_t i, const auto& search) {
    double last = 0.0;  // the query point itself comes first
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    int m = 0;
    double before = -1.0;
    search([&](std::size_t j, double d) {
      if (m < k) nearest[i * std::size_t(k) + std::size_t(m)] = std::uint32_t(j);
      if (m == k) tied[i] = d == before;
      before = d;
      last = d;
      const Eigen::Vector3d x(pts[j].x(), pts[j].y(), pts[j].z());
      sum += x;
      outer += x * x.transpose();
      ++m;
    });
    if (m <= k) tied[i] = 1;  // fewer than k + 1 points: ask the inliers' tree
    knn[i] = last;
    // thickness of the neighbourhood: sqrt(smallest / middle eigenvalue) of
    // its covariance (centred on its mean), ~0 on a sampled surface
    const Eigen::Vector3d mean = sum / m;
    const Eigen::Matrix3d cov = outer / m - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(cov, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d ev = eig.eigenvalues();  // increasing
    thickness[i] = ev[1] > 0 ? std::sqrt(std::max(ev[0], 0.0) / ev[1]) : 0.0;
  };
  // The neighbourhoods are searched along the Delaunay graph (the k + 1
  // nearest, and one more to see a tie at the end), which finds what CGAL's
  // kd-tree over the vertices finds, in its order, where no two of these
  // distances are equal (the tree's own order of ties is not reproduced):
  // those vertices, if any, ask the tree (built then). Same results, faster.
  // The graph is built for the pass over every vertex, its lists in the
  // vertices' Morton order (coordinates copied so), which keeps each search
  // near the last one in memory. The thickness estimate below asks ~20k
  // vertices before: they walk around their tetrahedra instead (StarWalk;
  // building the graph or the tree for them took 0.3-0.5 s at 1M points).
  const int count = k + 2;
  const bool by_graph = count <= 16;
  std::vector<Index> morton, rank;  // local number -> place in `vertices`, and back
  std::vector<double> local_xyz;
  DelaunayGraph graph;
  auto build_graph = [&] {
    std::vector<double> xyz(3 * vertices.size());
    for (std::size_t i = 0; i < vertices.size(); ++i)
      for (int m = 0; m < 3; ++m) xyz[3 * i + std::size_t(m)] = points[3 * vertices[i] + std::size_t(m)];
    morton = spatial_order(xyz.data(), vertices.size());
    std::vector<Index> local_of(n, -1);  // point -> local number
    std::vector<std::size_t> point(morton.size());
    local_xyz.resize(xyz.size());
    rank.resize(morton.size());
    for (std::size_t l = 0; l < morton.size(); ++l) {
      point[l] = vertices[std::size_t(morton[l])];
      local_of[point[l]] = Index(l);
      rank[std::size_t(morton[l])] = Index(l);
      for (int m = 0; m < 3; ++m) local_xyz[3 * l + std::size_t(m)] = xyz[3 * std::size_t(morton[l]) + std::size_t(m)];
    }
    graph = delaunay_graph(tets, vertex_tetrahedra(tets, t, n, threads), point, local_of, threads);
  };
  const auto in_graph = [&](Index v, const auto& f) {
    for (std::int64_t a = graph.indptr[std::size_t(v)]; a < graph.indptr[std::size_t(v) + 1]; ++a)
      f(graph.nbr[std::size_t(a)]);
  };
  std::unique_ptr<PointTree> all;  // CGAL's kd-tree over the vertices, when asked
  // the neighbourhoods of vertices which(0), ..., which(m - 1) searched along
  // the graph of make_around() (one per thread; its vertices numbered as
  // the `size` rows of xyz: vertex i is number_of(i), number p vertex
  // vertex_of(p)); the vertices with ties are appended to `left`
  auto search_along = [&](std::size_t m, const auto& which, const auto& make_around,
                          std::size_t size, const double* xyz, const auto& number_of,
                          const auto& vertex_of, std::vector<std::size_t>& left) {
    const int ranges = std::max(1, threads);
    std::vector<std::vector<std::size_t>> left_in(static_cast<std::size_t>(ranges));
    for_each_range(ranges, m, [&](std::size_t r, std::size_t first, std::size_t last) {
      auto state = make_around();
      const auto around = [&state](Index v, const auto& f) { state(v, f); };
      std::vector<std::uint32_t> stamp(size, 0);
      std::uint32_t generation = 0;
      Near hits[16];
      for (std::size_t e = first; e < last; ++e) {
        const std::size_t i = which(e);
        if (!graph_nearest(around, size, xyz, number_of(i), count, stamp.data(), &generation,
                           hits)) {
          left_in[r].push_back(i);
          continue;
        }
        neighbourhood(i, [&](const auto& visit) {
          for (int a = 0; a <= k; ++a) visit(vertex_of(hits[a].p), std::sqrt(hits[a].d2));
        });
      }
    });
    for (const auto& l : left_in) left.insert(left.end(), l.begin(), l.end());
  };
  std::vector<Index> index_of;  // point -> place in `vertices`, for the walks
  // the neighbourhoods of vertices which(0), ..., which(m - 1): along the
  // graph's lists once built, else by walks; the tree answers the rest
  auto neighbourhoods = [&](std::size_t m, const auto& which) {
    std::vector<std::size_t> left;  // the vertices the graph leaves to the tree
    if (by_graph && morton.empty()) {
      if (index_of.empty()) {
        index_of.assign(n, -1);
        for (std::size_t i = 0; i < vertices.size(); ++i) index_of[vertices[i]] = Index(i);
      }
      search_along(
          m, which, [&] { return StarWalk(tets, nbrs, incident.data(), t); }, n, points,
          [&](std::size_t i) { return Index(vertices[i]); },
          [&](Index p) { return std::size_t(index_of[std::size_t(p)]); }, left);
    } else if (!morton.empty()) {
      search_along(
          m, which, [&] { return in_graph; }, vertices.size(), local_xyz.data(),
          [&](std::size_t i) { return rank[i]; },
          [&](Index p) { return std::size_t(morton[std::size_t(p)]); }, left);
    } else {
      for (std::size_t e = 0; e < m; ++e) left.push_back(which(e));
    }
    if (left.empty()) return;
    if (!all) all = std::make_unique<PointTree>(pts);
    for_each_index(threads, left.size(), [&](std::size_t e) {
      const std::size_t i = left[e];
      neighbourhood(i, [&](const auto& visit) { all->nearest(pts[i], k + 1, visit); });
    });
  };
  // Without the ball labelling's failure (it needs few two-sided points),
  // only a thick layer switches: its median estimated first on every s-th
  // vertex (~20k), all of them only when near or over min_thickness. Clean
  // and mildly noisy clouds (thickness <= 0.41 on benchmarks/shapes.py, the
  // noisy ones >= 0.64) then skip the 2 x n k-NN queries (12 s at 1M points)
  if (out.two_sided_share >= opt.max_two_sided_share) {
    const std::size_t stride = std::max<std::size_t>(1, vertices.size() / 20000);
    std::vector<std::size_t> probe;
    for (std::size_t i = 0; i < vertices.size(); i += stride) probe.push_back(i);
    neighbourhoods(probe.size(), [&](std::size_t e) { return probe[e]; });
    std::vector<double> sample;
    sample.reserve(probe.size());
    for (std::size_t i : probe) sample.push_back(thickness[i]);
    const double estimate = median_of(sample);
    if (estimate < opt.min_thickness - 0.05) {
      out.thickness = estimate;  // the estimate (every stride-th vertex, outliers included)
      out.timings.emplace_back(
          "noise", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      return;
    }
  }
  step("noise_estimate");
  if (by_graph) build_graph();
  step("noise_graph");
  neighbourhoods(vertices.size(), [&](std::size_t e) {  // in Morton order
    return by_graph ? std::size_t(morton[e]) : e;
  });
  std::vector<double> tmp(knn);
  const double median = median_of(tmp);
  std::vector<Point> inlier_pts;
  std::vector<double> inlier_knn, inlier_thickness;
  for (std::size_t i = 0; i < vertices.size(); ++i)
    if (knn[i] <= opt.outlier_ratio * median) {
      inlier_pts.push_back(pts[i]);
      inlier_knn.push_back(knn[i]);
      inlier_thickness.push_back(thickness[i]);
    }
  if (inlier_pts.size() < std::size_t(k)) return;
  out.thickness = median_of(inlier_thickness);
  // every vertex an inlier: the inliers' tree would be `all` again, so the
  // k nearest found above are its answers (but where the k-th is tied)
  const bool all_inliers = inlier_pts.size() == vertices.size();
  const PointTree inliers(all_inliers ? std::vector<Point>() : inlier_pts);
  // (a tied vertex was asked of the tree above: `all` exists)
  std::vector<double> spacing(n, 0.0);
  std::vector<std::uint8_t> outlier(vertices.size(), 0);
  for_each_index(threads, vertices.size(), [&](std::size_t i) {
    double v[64];
    int m = 0;
    if (all_inliers && !tied[i]) {
      for (int q = 0; q < std::min(k, 64); ++q) v[m++] = inlier_knn[nearest[i * std::size_t(k) + std::size_t(q)]];
    } else {
      (all_inliers ? *all : inliers)
          .nearest(pts[i], std::min(k, 64), [&](std::size_t j, double) { v[m++] = inlier_knn[j]; });
    }
    spacing[vertices[i]] = median_of(v, std::size_t(m));
    outlier[i] = knn[i] > 2.5 * spacing[vertices[i]];
  });
  step("noise_knn");
  std::int64_t n_outliers = 0;
  for (auto o : outlier) n_outliers += o;

  // 2. big balls and their components (the outside through the hull): each
  // tetrahedron's ball, local spacing and bigness in one pass, a ball in 32
  // bytes (one read for a neighbour's)
  struct alignas(32) Ball {
    double centre[3];
    double radius;
  };
  std::vector<Ball> balls(t);
  std::vector<double> local(t);
  std::vector<std::uint8_t> big(t + 1, 0);
  big[t] = 1;
  for_each_index(threads, t, [&](std::size_t i) {
    Ball& b = balls[i];
    ball(i, b.centre, &b.radius);
    const Index* q = tets + 4 * i;
    local[i] = median4(spacing[q[0]], spacing[q[1]], spacing[q[2]], spacing[q[3]]);
    big[i] = std::isfinite(b.radius) && b.radius >= opt.big_ratio * local[i];
  });
  // (the components alone matter, not their roots: ranges of tetrahedra
  // united on the threads, then the triangles between them)
  PackedDisjointSets sets(t + 1);
  const auto unite = [&sets](Index u, Index v) {
    const std::int32_t a = sets.find(u), b = sets.find(v);
    if (a != b) sets.link(a, b, -1);
  };
  using Pair = std::pair<Index, Index>;
  unite_in_ranges<Pair>(std::max(1, threads), t, [&](std::size_t, std::size_t first,
                                                     std::size_t last, std::vector<Pair>& across) {
    for (std::size_t i = first; i < last; ++i) {
      if (!big[i]) continue;
      for (int f = 0; f < 4; ++f) {
        const Index j = nbrs[4 * i + f];
        if (j >= 0 && (std::size_t(j) < i || !big[j])) continue;
        if (j >= 0) {
          const double* ci = balls[i].centre;
          const double* cj = balls[std::size_t(j)].centre;
          const double ri = balls[i].radius, rj = balls[std::size_t(j)].radius;
          const double d2 = (ci[0] - cj[0]) * (ci[0] - cj[0]) +
                            (ci[1] - cj[1]) * (ci[1] - cj[1]) + (ci[2] - cj[2]) * (ci[2] - cj[2]);
          // the balls meet at a positive angle: Power Crust's "same side"
          if (!(ri * ri + rj * rj - d2 > 0)) continue;
        }
        const Index b = j >= 0 ? j : inf;
        if (std::size_t(b) < last) unite(Index(i), b);
        else across.push_back({Index(i), b});
      }
    }
  }, [&](const Pair& e) { unite(e.first, e.second); });
  std::vector<std::int32_t> comp(t + 1);
  std::vector<std::int64_t> size(t + 1, 0);
  for_each_index(threads, t + 1, [&](std::size_t i) { comp[i] = sets.root(Index(i)); });
  for (std::size_t i = 0; i <= t; ++i)
    if (big[i]) ++size[comp[i]];
  step("noise_balls");
  const std::int32_t outside_comp = comp[t];
  // seeds of the components: 0 none, 1 outside, 2 inside
  std::vector<std::uint8_t> side(t + 1, 0), counted(t + 1, 0);
  std::int64_t enclosed = 0, enclosed_out = 0, enclosed_components = 0;
  for (std::size_t i = 0; i < t; ++i) {
    if (!big[i]) continue;
    if (comp[i] == outside_comp) {
      side[i] = 1;
    } else if (size[comp[i]] >= opt.min_component) {
      side[i] = 2;
      ++enclosed;
      enclosed_out += out.labels[i] == 0;
      if (!counted[comp[i]]) {
        counted[comp[i]] = 1;
        ++enclosed_components;
      }
    }
  }
  out.enclosed_components = enclosed_components;
  out.outliers = n_outliers;
  out.enclosed_outside_share = enclosed ? double(enclosed_out) / double(enclosed) : 0.0;
  const auto lap = [&] {
    out.timings.emplace_back(
        "noise", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  };
  std::vector<Point> in_centres, out_centres;
  std::vector<double> in_radii, out_radii;
  for (std::size_t i = 0; i < t; ++i) {
    if (!side[i]) continue;
    const Point c(balls[i].centre[0], balls[i].centre[1], balls[i].centre[2]);
    (side[i] == 2 ? in_centres : out_centres).push_back(c);
    (side[i] == 2 ? in_radii : out_radii).push_back(balls[i].radius);
  }
  // noise wider than the sampling, seen in the points (a thick layer) or in
  // the ball labelling's failure (the enclosed big balls outside, few points
  // with a seed on each side)
  const bool thick = out.thickness >= opt.min_thickness;
  const bool balls_fail = out.enclosed_outside_share > opt.max_outside_share &&
                          out.two_sided_share < opt.max_two_sided_share;
  if (enclosed == 0 || out_centres.empty() || !(thick || balls_fail)) {
    lap();
    return;
  }

  // 3-4. noise mode: the components' seeds, the band labelling of the rest
  out.noise_mode = true;
  const PointTree in_tree(in_centres), out_tree(out_centres);
  const double no_ball = std::numeric_limits<double>::infinity();
  for_each_index(threads, t, [&](std::size_t i) {
    if (side[i]) {
      out.labels[i] = side[i] == 2 ? 1 : 0;
      out.confidence[i] = 1.0f;
      out.seed[i] = 1;
      return;
    }
    const Index* q = tets + 4 * i;
    double x[3];
    for (int m = 0; m < 3; ++m)
      x[m] = 0.25 * (points[3 * std::size_t(q[0]) + m] + points[3 * std::size_t(q[1]) + m] +
                     points[3 * std::size_t(q[2]) + m] + points[3 * std::size_t(q[3]) + m]);
    const Point p(x[0], x[1], x[2]);
    double d_in = no_ball, d_out = no_ball;
    in_tree.nearest(p, opt.ball_neighbours,
                    [&](std::size_t j, double d) { d_in = std::min(d_in, d - in_radii[j]); });
    out_tree.nearest(p, opt.ball_neighbours,
                     [&](std::size_t j, double d) { d_out = std::min(d_out, d - out_radii[j]); });
    const double f = d_out - d_in;  // > 0: nearer the inside balls
    out.labels[i] = f > 0 ? 1 : 0;
    // confidence min_confidence exactly at the band's edge
    const double width = opt.band * local[i];
    const double c = width > 0 ? min_confidence * std::abs(f) / width : 1.0;
    out.confidence[i] = float(std::min(1.0, c));
    out.seed[i] = std::abs(f) >= width;
  });
  out.inside_seeds = out.outside_seeds = out.uncertain = out.island_tets_dropped = 0;
  for (std::size_t i = 0; i < t; ++i) {
    if (!out.seed[i]) ++out.uncertain;
    else if (out.labels[i]) ++out.inside_seeds;
    else ++out.outside_seeds;
  }
  // points with a seed on each side (the hull counts as an outside seed)
  std::vector<std::uint8_t> sides(n, 0);
  for (std::size_t i = 0; i < t; ++i)
    for (int f = 0; f < 4; ++f)
      if (nbrs[4 * i + f] < 0)
        for (int m = 1; m <= 3; ++m) sides[tets[4 * i + ((f + m) & 3)]] |= 1;
  for (std::size_t i = 0; i < t; ++i) {
    if (!out.seed[i]) continue;
    const std::uint8_t bit = out.labels[i] ? 2 : 1;
    for (int m = 0; m < 4; ++m) sides[tets[4 * i + m]] |= bit;
  }
  std::int64_t two_sided = 0;
  for (std::size_t p : vertices) two_sided += sides[p] == 3;
  out.two_sided_share = double(two_sided) / double(vertices.size());
  lap();
}

}  // namespace lexfilter::detail
