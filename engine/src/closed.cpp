// The closed pipeline with marker seeds (lexfilter/reconstruction/_closed.py,
// seeds="explicit"): Delaunay -> seeds -> triangle order (face codes) ->
// lexicographic min cut (union-find, Alg 5) -> cut triangles oriented out of
// their inside tetrahedron, in the triangle order.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "format.hpp"
#include "lexfilter/cleanups.hpp"
#include "lexfilter/closed.hpp"
#include "lexfilter/delaunay.hpp"
#include "lexfilter/dual.hpp"
#include "lexfilter/errors.hpp"
#include "lexfilter/lexmincut.hpp"
#include "lexfilter/order.hpp"
#include "lexfilter/threads.hpp"

namespace lexfilter {

namespace {

using Clock = std::chrono::steady_clock;

struct Stages {
  const Progress& progress;
  std::vector<std::pair<std::string, double>>& timings;
  const char* name = nullptr;
  Clock::time_point t0;
  void start(const char* stage) {
    stop();
    if (progress && !progress(stage, 0.0)) throw Error("cancelled");
    name = stage;
    t0 = Clock::now();
  }
  void stop() {
    if (name == nullptr) return;
    timings.emplace_back(name, std::chrono::duration<double>(Clock::now() - t0).count());
    if (progress && !progress(name, 1.0)) throw Error("cancelled");
    name = nullptr;
  }
};

void check_markers(const std::vector<double>& xyz, const char* name) {
  if (xyz.size() % 3 != 0)
    throw InvalidInputError(std::string("`") + name + "` must have shape (n, 3), got " +
                            std::to_string(xyz.size()) + " coordinates");
  const std::size_t k = xyz.size() / 3;
  if (k) check_points(xyz.data(), k, name, 0);
}

std::vector<Index> sorted_unique(std::vector<Index> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// Positions of the outward face of a positively oriented tetrahedron
// opposite its vertex k: (k+1, k+2, k+3) faces out for even k, in for odd.
inline void outward_face(const Index* tet, int k, Index out[3]) {
  out[0] = tet[(k + 1) & 3];
  out[1] = tet[(k + 2) & 3];
  out[2] = tet[(k + 3) & 3];
  if (k & 1) std::swap(out[1], out[2]);
  // rotate (orientation kept) so the smallest is first
  if (out[1] < out[0] && out[1] < out[2]) {
    std::rotate(out, out + 1, out + 3);
  } else if (out[2] < out[0] && out[2] < out[1]) {
    std::rotate(out, out + 2, out + 3);
  }
}

}  // namespace

ClosedResult reconstruct_closed(const ClosedInput& input, const Progress& progress) {
  ClosedResult result;
  Stages stages{progress, result.timings};
  const std::size_t n = input.n_points;
  check_points(input.points, n, "points");
  check_markers(input.inside, "inside");
  check_markers(input.outside, "outside");
  const std::size_t n_inside = input.inside.size() / 3;
  const std::size_t n_outside = input.outside.size() / 3;
  if (n_inside == 0)
    throw SeedError(
        "the engine has no automatic seeds yet: give at least one `inside` point");

  // translated to the centroid (summed in row order, as NumPy's mean over
  // axis 0), as the Python pipeline triangulates
  stages.start("delaunay");
  double centroid[3] = {0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) centroid[k] += input.points[3 * i + k];
  for (int k = 0; k < 3; ++k) centroid[k] /= double(n);
  std::vector<double> local(3 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) local[3 * i + k] = input.points[3 * i + k] - centroid[k];
  std::vector<double> queries;
  queries.reserve(3 * (n_inside + n_outside));
  for (const auto* markers : {&input.inside, &input.outside})
    for (std::size_t i = 0; i < markers->size(); ++i)
      queries.push_back((*markers)[i] - centroid[i % 3]);
  const int threads = stage_threads(input.threads, n);
  DelaunayOptions options;
  options.threads = threads;
  options.queries = queries.data();
  options.n_queries = n_inside + n_outside;
  Tetrahedralization tt = delaunay_3d(local.data(), n, options);
  const std::size_t t = tt.n_tetrahedra();
  result.n_tetrahedra = std::int64_t(t);
  for (std::size_t i = 0; i < n; ++i)
    if (tt.vertex_of_point[i] != Index(i)) result.dropped_points.push_back(Index(i));
  result.points_dropped = std::int64_t(result.dropped_points.size());
  std::vector<Index>().swap(tt.vertex_of_point);

  stages.start("seeds");
  const Index infinite = Index(t);
  std::vector<Index> in_tets(tt.located.begin(), tt.located.begin() + n_inside);
  for (std::size_t i = 0; i < n_inside; ++i)
    if (in_tets[i] < 0)
      throw SeedError("`inside` seed " + std::to_string(i) + " at " +
                      detail::python_point(input.inside.data() + 3 * i) +
                      " lies outside the convex hull of the cloud, so it cannot be inside the "
                      "object; move it inside or drop it");
  in_tets = sorted_unique(std::move(in_tets));
  std::vector<Index> out_tets{infinite};
  for (std::size_t i = n_inside; i < n_inside + n_outside; ++i)
    out_tets.push_back(tt.located[i] < 0 ? infinite : tt.located[i]);
  out_tets = sorted_unique(std::move(out_tets));
  std::vector<Index> both;
  std::set_intersection(in_tets.begin(), in_tets.end(), out_tets.begin(), out_tets.end(),
                        std::back_inserter(both));
  if (!both.empty())
    throw SeedError("seeds with different labels (0 and 1) fall in the same place, " +
                    (both[0] == infinite ? std::string("the outside (beyond the hull)")
                                         : "tetrahedron " + std::to_string(both[0])) +
                    "; move one of them");
  result.inside_seeds = std::int64_t(in_tets.size());
  result.outside_seeds = std::int64_t(out_tets.size());
  result.seed_message = std::to_string(n_inside) + " inside point(s) in " +
                        std::to_string(in_tets.size()) + " tetrahedra; outside = infinity + " +
                        std::to_string(out_tets.size() - 1);

  // The triangles travel as face codes (dual.hpp) from the order to the
  // output: no (f, 3) triangle, (f, 2) dual-edge or opposite-vertex array,
  // and no (f,) cut mask; the tetrahedra and neighbours are the dual graph.
  // Only the clean-ups, which walk the dual graph's triangles, build it.
  stages.start("order");
  const std::vector<FaceCode> order =
      face_order(local.data(), tt.tetrahedra.data(), tt.neighbors.data(), t, threads);
  result.n_triangles = std::int64_t(order.size());

  stages.start("cut");
  std::vector<std::int32_t> seeds(in_tets.begin(), in_tets.end());
  seeds.insert(seeds.end(), out_tets.begin(), out_tets.end());
  std::vector<std::int32_t> labels(in_tets.size(), 1);
  labels.resize(seeds.size(), 0);
  const bool cleanups = input.make_manifold || input.insert_skipped_points;
  std::vector<std::int32_t> tet_labels(cleanups ? t + 1 : 0);
  const FaceCut cut = lexicographic_partition_of_faces(
      tt.neighbors.data(), t, {order.data(), order.size()},
      LabelledSeeds{{seeds.data(), seeds.size()}, {labels.data(), labels.size()}},
      cleanups ? tet_labels.data() : nullptr);

  // ---- the optional clean-ups (cleanups.hpp), in _closed.py's order: the
  // repair first, then the insertion (its moves keep a 2-manifold one)
  if (cleanups) {
    const DualGraph dual = dual_graph(tt.tetrahedra.data(), tt.neighbors.data(), t, threads);
    const std::size_t f = dual.n_triangles();
    const TetMesh mesh{tt.tetrahedra.data(), tt.neighbors.data(), t, n,
                       dual.triangles.data(), dual.dual_edges.data(), f};
    const VertexTetrahedra around = vertex_tetrahedra(tt.tetrahedra.data(), t, n);
    if (input.make_manifold) {
      stages.start("repair");
      result.manifold = make_manifold_labels(mesh, around, tet_labels);
    }
    if (input.insert_skipped_points) {
      stages.start("insertion");
      // rank of each dual triangle in the §1 order: its face code (seen from
      // its finite first tetrahedron) -> position in `order`
      std::vector<Index> position(4 * t, -1);
      for (std::size_t i = 0; i < order.size(); ++i) {
        const FaceCode c = order[i];
        position[c] = Index(i);
        const Index j = tt.neighbors[c];
        if (j >= 0) {
          int k = 0;
          while (tt.neighbors[4 * std::size_t(j) + k] != Index(c >> 2)) ++k;
          position[4 * std::size_t(j) + k] = Index(i);
        }
      }
      std::vector<Index> rank(f);
      for (std::size_t e = 0; e < f; ++e) {
        const Index u = dual.dual_edges[2 * e];
        const Index x = Index(u) < Index(t) ? u : dual.dual_edges[2 * e + 1];
        const Index o = dual.opposite[2 * e + (x == u ? 0 : 1)];
        int k = 0;
        while (tt.tetrahedra[4 * std::size_t(x) + k] != o) ++k;
        rank[e] = position[4 * std::size_t(x) + k];
      }
      // vertex numbers are input rows (vertex_of_point), so visited in input order
      result.insertion = insert_skipped_points(mesh, around, rank.data(), nullptr, seeds.data(),
                                               seeds.size(), tet_labels);
    }
  }
  // ---- end of the clean-ups

  stages.start("output");
  // in the triangle order, each facing out of its higher-labelled side (the
  // inside: never the infinite vertex, label 0)
  auto emit = [&](FaceCode c, bool first_larger) {
    Index x = Index(c >> 2);
    int k = int(c & 3);
    if (!first_larger) {
      const Index j = tt.neighbors[c];
      k = 0;
      while (tt.neighbors[4 * std::size_t(j) + k] != x) ++k;
      x = j;
    }
    const std::size_t row = result.faces.size();
    result.faces.resize(row + 3);
    outward_face(tt.tetrahedra.data() + 4 * std::size_t(x), k, result.faces.data() + row);
  };
  if (!cleanups) {
    result.faces.reserve(3 * cut.codes.size());
    for (std::size_t i = 0; i < cut.codes.size(); ++i) emit(cut.codes[i], cut.first_larger[i]);
  } else {  // the clean-ups moved labels: the cut is where they now differ
    for (const FaceCode c : order) {
      const Index j = tt.neighbors[c];
      const std::int32_t a = tet_labels[c >> 2], b = tet_labels[j < 0 ? Index(t) : j];
      if (a != b) emit(c, a > b);
    }
  }
  stages.start("topology");
  const std::size_t m = result.faces.size() / 3;
  result.topology = surface_topology(result.faces.data(), m);
  std::vector<char> on_face(n, 0);
  for (Index v : result.faces) on_face[v] = 1;
  result.points_used = std::count(on_face.begin(), on_face.end(), 1);
  stages.stop();
  return result;
}

}  // namespace lexfilter
