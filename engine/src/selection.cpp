// Selections as seeds and boundaries (lexfilter/selection.hpp).
#include "lexfilter/selection.hpp"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <queue>
#include <string>
#include <tuple>
#include <utility>

#include "lexfilter/delaunay.hpp"
#include "lexfilter/errors.hpp"

namespace lexfilter {

namespace {

// k distinct indices below n, or InvalidInputError naming the first bad one
void check_selection(std::size_t n, const std::int32_t* selected, std::size_t k) {
  std::vector<char> seen(n, 0);
  for (std::size_t i = 0; i < k; ++i) {
    const std::int32_t s = selected[i];
    if (s < 0 || std::size_t(s) >= n)
      throw InvalidInputError("selected index " + std::to_string(s) + " (entry " +
                              std::to_string(i) + ") is outside [0, " + std::to_string(n) + ")");
    if (seen[std::size_t(s)]++)
      throw InvalidInputError("selected index " + std::to_string(s) + " is given twice");
  }
}

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb2 = CGAL::Triangulation_vertex_base_with_info_2<std::int32_t, K>;
using Tds2 = CGAL::Triangulation_data_structure_2<Vb2>;
using Delaunay2 = CGAL::Delaunay_triangulation_2<K, Tds2>;

// the selected points in the plane of their two principal axes
std::vector<std::pair<K::Point_2, std::int32_t>> project_to_plane(
    const double* points, const std::int32_t* selected, std::size_t k) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < k; ++i)
    centroid += Eigen::Map<const Eigen::Vector3d>(points + 3 * std::size_t(selected[i]));
  centroid /= double(k);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < k; ++i) {
    const Eigen::Vector3d d =
        Eigen::Map<const Eigen::Vector3d>(points + 3 * std::size_t(selected[i])) - centroid;
    covariance += d * d.transpose();
  }
  // eigenvalues ascending: columns 2 and 1 span the least-squares plane
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  const Eigen::Vector3d u = solver.eigenvectors().col(2), v = solver.eigenvectors().col(1);
  std::vector<std::pair<K::Point_2, std::int32_t>> out;
  out.reserve(k);
  for (std::size_t i = 0; i < k; ++i) {
    const Eigen::Vector3d d =
        Eigen::Map<const Eigen::Vector3d>(points + 3 * std::size_t(selected[i])) - centroid;
    out.emplace_back(K::Point_2(d.dot(u), d.dot(v)), selected[i]);
  }
  return out;
}

}  // namespace

std::array<double, 3> selected_part_seed(const double* points, std::size_t n,
                                         const std::int32_t* selected, std::size_t k) {
  check_selection(n, selected, k);
  if (k < 4)
    throw SeedError("the selected part has " + std::to_string(k) + " vertices; select at "
                    "least 4 around the part to seed (e.g. a rectangle across it)");
  std::vector<double> part(3 * k);
  for (std::size_t i = 0; i < k; ++i)
    std::copy_n(points + 3 * std::size_t(selected[i]), 3, part.begin() + 3 * std::ptrdiff_t(i));
  Tetrahedralization tt;
  try {
    tt = delaunay_3d(part.data(), k);
  } catch (const DegenerateInputError&) {
    throw SeedError("the " + std::to_string(k) + " selected vertices lie in one plane: the "
                    "part spans no volume to seed; select it through its whole depth");
  }
  // the largest volume; rows come in canonical order, so the first of equal
  // volumes is the same on every host
  double best = -1.0;
  std::size_t best_row = 0;
  for (std::size_t t = 0; t < tt.n_tetrahedra(); ++t) {
    const double* a = &part[3 * std::size_t(tt.tetrahedra[4 * t])];
    double e[3][3];
    for (int j = 0; j < 3; ++j)
      for (int c = 0; c < 3; ++c)
        e[j][c] = part[3 * std::size_t(tt.tetrahedra[4 * t + 1 + j]) + c] - a[c];
    const double volume = std::abs(e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                                   e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                                   e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]));
    if (volume > best) {
      best = volume;
      best_row = t;
    }
  }
  std::array<double, 3> seed{0.0, 0.0, 0.0};
  for (int j = 0; j < 4; ++j)
    for (int c = 0; c < 3; ++c) seed[c] += part[3 * std::size_t(tt.tetrahedra[4 * best_row + j]) + c];
  for (double& x : seed) x /= 4.0;
  return seed;
}

RegionRing selected_region_ring(const double* points, std::size_t n,
                                const std::int32_t* selected, std::size_t k, double max_edge) {
  check_selection(n, selected, k);
  if (k < 3)
    throw BoundaryError("the selected region has " + std::to_string(k) + " vertices; select "
                        "the whole patch region (at least 3 vertices)");
  // inserted in ascending index order: the triangulation, and so the ring,
  // do not depend on the order the selection was given in
  std::vector<std::int32_t> sorted(selected, selected + k);
  std::sort(sorted.begin(), sorted.end());
  auto projected = project_to_plane(points, sorted.data(), k);
  Delaunay2 dt;
  for (const auto& [p, index] : projected) dt.insert(p)->info() = index;  // first copy wins
  if (dt.dimension() < 2)
    throw BoundaryError("the " + std::to_string(k) + " selected vertices lie on one line: "
                        "they outline no region; select the whole patch region");

  // faces and neighbours as arrays (-1: outside the convex hull)
  std::vector<Delaunay2::Face_handle> faces;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) faces.push_back(f);
  std::sort(faces.begin(), faces.end(), [](Delaunay2::Face_handle a, Delaunay2::Face_handle b) {
    auto key = [](Delaunay2::Face_handle f) {
      std::array<std::int32_t, 3> t{f->vertex(0)->info(), f->vertex(1)->info(),
                                    f->vertex(2)->info()};
      std::sort(t.begin(), t.end());
      return t;
    };
    return key(a) < key(b);
  });
  const std::size_t m = faces.size();
  std::vector<std::array<std::int32_t, 3>> vert(m), nb(m);
  std::vector<std::array<K::Point_2, 3>> xy(m);
  {
    std::vector<std::pair<Delaunay2::Face_handle, std::int32_t>> id;
    id.reserve(m);
    for (std::size_t f = 0; f < m; ++f) id.emplace_back(faces[f], std::int32_t(f));
    std::sort(id.begin(), id.end());
    for (std::size_t f = 0; f < m; ++f)
      for (int i = 0; i < 3; ++i) {
        vert[f][i] = faces[f]->vertex(i)->info();
        xy[f][i] = faces[f]->vertex(i)->point();
        const auto g = faces[f]->neighbor(i);
        const auto it = std::lower_bound(id.begin(), id.end(), std::make_pair(g, std::int32_t(-1)));
        nb[f][i] = dt.is_infinite(g) ? -1 : it->second;
      }
  }
  const auto length = [&](std::size_t f, int i) {
    return std::sqrt(CGAL::squared_distance(xy[f][(i + 1) % 3], xy[f][(i + 2) % 3]));
  };
  if (!(max_edge > 0.0)) {
    std::vector<double> lengths;
    lengths.reserve(3 * m);
    for (std::size_t f = 0; f < m; ++f)
      for (int i = 0; i < 3; ++i)
        if (nb[f][i] < 0 || std::size_t(nb[f][i]) > f) lengths.push_back(length(f, i));
    std::nth_element(lengths.begin(), lengths.begin() + std::ptrdiff_t(lengths.size() / 2),
                     lengths.end());
    max_edge = kRingEdgeFactor * lengths[lengths.size() / 2];
  }

  // chi-shape: dig the longest boundary edge first; ties by vertex pair
  using Entry = std::tuple<double, std::int32_t, std::int32_t, std::size_t, int>;
  const auto entry = [&](std::size_t f, int i) {
    const std::int32_t a = vert[f][(i + 1) % 3], b = vert[f][(i + 2) % 3];
    // max-heap: the longest first, then the smallest pair (negated)
    return Entry(length(f, i), -std::min(a, b), -std::max(a, b), f, i);
  };
  std::priority_queue<Entry> heap;
  std::vector<char> on_outline(n, 0), removed(m, 0);
  for (std::size_t f = 0; f < m; ++f)
    for (int i = 0; i < 3; ++i)
      if (nb[f][i] < 0) {
        heap.push(entry(f, i));
        on_outline[std::size_t(vert[f][(i + 1) % 3])] = 1;
      }
  RegionRing out;
  out.max_edge = max_edge;
  std::size_t remaining = m;
  while (!heap.empty()) {
    const auto [len, na, nb_, f, i] = heap.top();
    heap.pop();
    if (len <= max_edge) break;
    const std::int32_t third = vert[f][i];
    if (on_outline[std::size_t(third)] || remaining == 1) continue;  // would pinch the outline
    removed[f] = 1;
    --remaining;
    ++out.dug;
    on_outline[std::size_t(third)] = 1;
    for (int j = 0; j < 3; ++j) {
      if (j == i) continue;
      const std::int32_t g = nb[f][j];  // the third vertex was inside: g is a kept face
      const std::size_t gi = std::size_t(g);
      const int back = int(std::find(nb[gi].begin(), nb[gi].end(), std::int32_t(f)) - nb[gi].begin());
      heap.push(entry(gi, back));
    }
  }

  // the outline: edges of kept faces across which lies nothing kept
  std::vector<std::array<std::int32_t, 2>> next(n, {-1, -1});
  std::int32_t start = -1;
  for (std::size_t f = 0; f < m; ++f) {
    if (removed[f]) continue;
    for (int i = 0; i < 3; ++i) {
      if (nb[f][i] >= 0 && !removed[std::size_t(nb[f][i])]) continue;
      const std::int32_t a = vert[f][(i + 1) % 3], b = vert[f][(i + 2) % 3];
      for (auto [x, y] : {std::make_pair(a, b), std::make_pair(b, a)}) {
        auto& slot = next[std::size_t(x)];
        (slot[0] < 0 ? slot[0] : slot[1]) = y;
      }
      start = start < 0 ? std::min(a, b) : std::min({start, a, b});
    }
  }
  std::int32_t previous = start;
  std::int32_t current = std::min(next[std::size_t(start)][0], next[std::size_t(start)][1]);
  out.ring.push_back(start);
  while (current != start) {
    out.ring.push_back(current);
    const auto& nx = next[std::size_t(current)];
    const std::int32_t following = nx[0] == previous ? nx[1] : nx[0];
    previous = current;
    current = following;
    if (out.ring.size() > k) throw Error("selected_region_ring: the outline is not one cycle");
  }
  return out;
}

}  // namespace lexfilter
