// The open-patch pipeline (open.hpp), as lexfilter/reconstruction/_open.py
// computed it: boundary -> routed cycle -> lex-min filling (co-tree on the
// Delaunay complex, or Alg 4 + 3 on the Čech complex) -> oriented faces.
#include "lexfilter/open.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "lexfilter/cleanups.hpp"
#include "lexfilter/cotree.hpp"
#include "lexfilter/delaunay.hpp"
#include "lexfilter/dual.hpp"
#include "lexfilter/errors.hpp"
#include "lexfilter/order.hpp"
#include "lexfilter/threads.hpp"
#include "lexfilter/topology.hpp"
#include "bits.hpp"
#include "open_boundary.hpp"
#include "parallel.hpp"

namespace lexfilter {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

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
    timings.emplace_back(name, seconds_since(t0));
    if (progress && !progress(name, 1.0)) throw Error("cancelled");
    name = nullptr;
  }
};

// The tetrahedra around a vertex, ascending (vertex_tetrahedra's lists), for the
// few vertices a routing visits: found across the faces at the vertex from
// one of its tetrahedra, so that no vertex -> tetrahedra table (4 t entries,
// written at random) is built. Built on first use: each vertex's count of
// tetrahedra and one of them, one pass. A star that faces do not connect
// (a pinched vertex of a given complex) or a very large one falls back to
// vertex_tetrahedra (cleanups.hpp), built once: the same lists either way.
class VertexStars {
 public:
  VertexStars(const Index* tets, const Index* nbrs, std::size_t t, std::size_t n)
      : tets_(tets), nbrs_(nbrs), t_(t), n_(n) {}

  void of(std::int32_t v, std::vector<std::int32_t>& star) {
    star.clear();
    if (!whole_.indptr.empty()) return copy_listed(v, star);
    if (count_.empty()) {
      count_.assign(n_, 0);
      some_.assign(n_, -1);
      for (std::size_t i = 0; i < t_; ++i)
        for (int k = 0; k < 4; ++k) {
          const std::size_t u = std::size_t(tets_[4 * i + k]);
          ++count_[u];
          some_[u] = std::int32_t(i);
        }
    }
    const std::size_t want = std::size_t(count_[std::size_t(v)]);
    if (want == 0) return;
    star.push_back(some_[std::size_t(v)]);
    for (std::size_t h = 0; h < star.size() && star.size() <= kLargest; ++h) {
      const std::size_t i = std::size_t(star[h]);
      for (int k = 0; k < 4; ++k) {
        if (tets_[4 * i + k] == v) continue;  // the face opposite v lacks it
        const Index j = nbrs_[4 * i + k];
        if (j >= 0 && std::find(star.begin(), star.end(), j) == star.end()) star.push_back(j);
      }
    }
    if (star.size() != want) {  // not face-connected, or too large to search so
      whole_ = vertex_tetrahedra(tets_, t_, n_);
      star.clear();
      return copy_listed(v, star);
    }
    std::sort(star.begin(), star.end());
  }

 private:
  static constexpr std::size_t kLargest = 512;  // linear searches stay cheap below
  void copy_listed(std::int32_t v, std::vector<std::int32_t>& star) const {
    star.assign(whole_.tets.begin() + whole_.indptr[std::size_t(v)],
                whole_.tets.begin() + whole_.indptr[std::size_t(v) + 1]);
  }
  const Index* tets_;
  const Index* nbrs_;
  std::size_t t_, n_;
  std::vector<std::int32_t> count_, some_;
  VertexTetrahedra whole_;
};

// The Čech complex of radius r on the points: pairs at distance <= 2r (as
// scipy's cKDTree.query_pairs: squared distance <= (2r)^2), and the
// triangles of such pairs whose smallest enclosing ball has radius <= r.
struct Cech {
  std::vector<std::int64_t> pair_codes;  // a * n + b, a < b, ascending
  std::vector<std::int64_t> indptr;      // CSR of the pairs, both directions
  std::vector<std::int32_t> nbr;
  std::vector<std::int32_t> triangles;   // rows ascending
};

Cech cech_complex(const double* p, std::size_t n, double radius, int threads) {
  Cech c;
  const double reach = 2.0 * radius;
  const double reach2 = reach * reach;
  // uniform grid of cell size 2r: a pair lies in two neighbouring cells
  double lo[3] = {INFINITY, INFINITY, INFINITY};
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[3 * i + k]);
  auto cell_of = [&](std::size_t i, int k) {
    return std::int64_t(std::floor((p[3 * i + k] - lo[k]) / reach));
  };
  auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
    return (x * 2097152 + y) * 2097152 + z;  // 21 bits a coordinate
  };
  std::unordered_map<std::int64_t, std::vector<std::int32_t>> grid;
  for (std::size_t i = 0; i < n; ++i)
    grid[key(cell_of(i, 0), cell_of(i, 1), cell_of(i, 2))].push_back(std::int32_t(i));
  std::vector<std::vector<std::int32_t>> up(n);  // neighbours above each vertex
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t cx = cell_of(i, 0), cy = cell_of(i, 1), cz = cell_of(i, 2);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
          if (it == grid.end()) continue;
          for (std::int32_t j : it->second) {
            if (std::size_t(j) <= i) continue;
            double d2 = 0.0;
            for (int k = 0; k < 3; ++k) {
              const double d = p[3 * i + k] - p[3 * std::size_t(j) + k];
              d2 += d * d;
            }
            if (d2 <= reach2) up[i].push_back(j);
          }
        }
    std::sort(up[i].begin(), up[i].end());
  }
  c.indptr.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t j : up[i]) {
      c.pair_codes.push_back(std::int64_t(i) * std::int64_t(n) + j);
      c.indptr[i + 1] += 1;
      c.indptr[std::size_t(j) + 1] += 1;
    }
  }
  for (std::size_t v = 0; v < n; ++v) c.indptr[v + 1] += c.indptr[v];
  std::vector<std::int64_t> fill(c.indptr.begin(), c.indptr.end() - 1);
  c.nbr.resize(c.pair_codes.size() * 2);
  for (std::size_t i = 0; i < n; ++i)
    for (std::int32_t j : up[i]) {
      c.nbr[fill[i]++] = j;
      c.nbr[fill[std::size_t(j)]++] = std::int32_t(i);
    }
  // triangles a < b < c with all three pairs
  std::vector<std::int32_t> cand;
  for (std::size_t a = 0; a < n; ++a) {
    const auto& na = up[a];
    for (std::size_t x = 0; x < na.size(); ++x) {
      const auto& nb = up[std::size_t(na[x])];
      // c in na (after b) and in nb
      auto i = na.begin() + std::ptrdiff_t(x) + 1;
      auto j = nb.begin();
      while (i != na.end() && j != nb.end()) {
        if (*i < *j) {
          ++i;
        } else if (*j < *i) {
          ++j;
        } else {
          cand.insert(cand.end(), {std::int32_t(a), na[x], *i});
          ++i;
          ++j;
        }
      }
    }
  }
  const std::size_t m = cand.size() / 3;
  std::vector<double> rb(m), rc(m);
  triangle_radii(p, cand.data(), m, rb.data(), rc.data(), threads);
  for (std::size_t t = 0; t < m; ++t)
    if (rb[t] <= radius) c.triangles.insert(c.triangles.end(), cand.begin() + 3 * t,
                                            cand.begin() + 3 * t + 3);
  return c;
}

// Each neighbour of larger index lists the tetrahedron back (dual_graph's
// check, for a triangulation given by the caller). On the threads, by
// chunks of tetrahedra (the reads of the neighbours' rows are at random);
// the message names the first such tetrahedron whatever the threads.
void check_symmetric(const Index* nbrs, std::size_t t, int threads) {
  constexpr std::size_t kChunk = std::size_t(1) << 16;
  const std::size_t chunks = (t + kChunk - 1) / kChunk;
  std::vector<std::int64_t> first_bad(chunks, -1);
  detail::for_each_index(threads, chunks, [&](std::size_t c) {
    for (std::size_t i = c * kChunk; i < std::min(t, (c + 1) * kChunk); ++i)
      for (int k = 0; k < 4; ++k) {
        const Index j = nbrs[4 * i + k];
        if (j < 0 || std::size_t(j) <= i) continue;
        const Index* back = nbrs + 4 * std::size_t(j);
        if (back[0] != Index(i) && back[1] != Index(i) && back[2] != Index(i) &&
            back[3] != Index(i)) {
          first_bad[c] = std::int64_t(i);
          return;
        }
      }
  }, 1);
  for (const std::int64_t i : first_bad)
    if (i >= 0)
      throw InvalidInputError("`neighbors` is not symmetric: tetrahedron " + std::to_string(i) +
                              " lists a neighbour that does not list it back");
}

// The faces across the hull (neighbour -1) of a triangulation given by the
// caller form one closed surface, each of its edges on exactly two of them.
// For tetrahedra filling a region of space that means no cavity (by
// Alexander duality a 2-cycle bounding no tetrahedra is a bounded component
// of the complement, whose boundary would be a second surface). The
// co-tree filling needs that (cotree.hpp); a Delaunay triangulation, whose
// hull is a sphere, always passes. Conservative: parts that meet at a
// vertex only are refused too. O(t + h) for h hull faces (analyse_surface).
void check_one_boundary_surface(const Index* tets, const Index* nbrs, std::size_t t,
                                int threads) {
  std::vector<Index> hull;  // (h, 3) the faces across the hull
  for (std::size_t i = 0; i < t; ++i)
    for (int k = 0; k < 4; ++k)
      if (nbrs[4 * i + k] < 0)
        for (int a = 0; a < 4; ++a)
          if (a != k) hull.push_back(tets[4 * i + a]);
  const std::size_t h = hull.size() / 3;
  const std::string what = "the complex given by `tetrahedra` is not a 3-ball: ";
  const std::string need = "; the open patch's co-tree filling needs a triangulated 3-ball, "
                           "as a Delaunay triangulation is";
  if (h == 0)
    throw InvalidInputError(what + "no face lies on its boundary (`neighbors` has no -1)" + need);
  const SurfaceAnalysis a = analyse_surface(hull.data(), h, true, threads);
  if (!a.nm_keys.empty()) {  // the first edge on three or more hull faces, and on how many
    const Index x = Index(a.nm_keys[0] / a.n), y = Index(a.nm_keys[0] % a.n);
    std::size_t on = 0;
    for (std::size_t f = 0; f < h; ++f) {
      const Index* q = hull.data() + 3 * f;
      on += (q[0] == x || q[1] == x || q[2] == x) && (q[0] == y || q[1] == y || q[2] == y);
    }
    throw InvalidInputError(what + "its boundary edge (" + std::to_string(x) + ", " +
                            std::to_string(y) + ") lies on " + std::to_string(on) +
                            " boundary faces, not 2" + need);
  }
  if (a.boundary > 0)
    throw InvalidInputError(what + std::to_string(a.boundary) +
                            " of its boundary edges lie on one boundary face only, not 2" + need);
  if (a.components != 1)
    throw InvalidInputError(what + "its boundary is " + std::to_string(a.components) +
                            " separate closed surfaces (a cavity inside, or parts that meet "
                            "at vertices only), so a filling is not unique up to tetrahedra" +
                            need);
}

// `order` is a permutation of the codes the tetrahedra list (each face once,
// by the tetrahedron of smaller index: dual_graph's rows).
void check_face_order(const std::vector<FaceCode>& order, const Index* nbrs, std::size_t t) {
  const auto bad = [] {
    return InvalidInputError("`order` is not the triangle order of these tetrahedra (a "
                             "permutation of their face codes)");
  };
  // distinct codes in range (a bitmap, in cache), then in one sequential
  // pass each of them listed and as many as are listed: the same set
  std::vector<std::uint64_t> seen((4 * t + 63) / 64, 0);
  for (FaceCode c : order) {
    if (c >= 4 * t) throw bad();
    std::uint64_t& w = seen[c >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (c & 63);
    if (w & bit) throw bad();
    w |= bit;
  }
  std::size_t listed = 0;
  for (std::size_t i = 0; i < 4 * t; ++i) {
    const bool is_listed = nbrs[i] < 0 || std::size_t(nbrs[i]) > i / 4;
    if (!is_listed && (seen[i >> 6] >> (i & 63) & 1)) throw bad();
    listed += is_listed;
  }
  if (listed != order.size()) throw bad();
}

void check_boundary_cycle(const std::vector<std::int64_t>& cycle, bool cech) {
  const detail::OddDegree odd = detail::odd_degree(cycle);
  if (odd.count == 0) return;
  if (cech)
    throw NotACycleError("`cycle` is not a cycle: its boundary contains " +
                         std::to_string(odd.count) + " simplex(es), e.g. [" +
                         std::to_string(odd.vertex) + "]");
  throw NotACycleError("`cycle_edges` is not a cycle: " + std::to_string(odd.count) +
                       " vertex/vertices have odd degree (first: vertex " +
                       std::to_string(odd.vertex) + ", degree " + std::to_string(odd.degree) +
                       "); every vertex of a 1-cycle must have even degree");
}

}  // namespace

OpenResult reconstruct_open(const OpenInput& input, const Progress& progress) {
  const auto t_call = Clock::now();
  OpenResult result;
  Stages stages{progress, result.timings};
  const std::size_t n = input.n_points;
  const bool cech = input.complex == OpenComplex::cech;
  check_points(input.points, n, "points");
  if (cech && !(std::isfinite(input.radius) && input.radius > 0))
    throw InvalidInputError("`radius` must be a positive length for complex='cech', got " +
                            detail::format_g4(input.radius));
  if (input.make_manifold && cech)
    throw InvalidInputError("make_manifold is available with complex='delaunay' only");
  if (input.make_manifold)
    throw Error("make_manifold is not in the engine yet: run the clean-up on `chain` "
                "(keep_chain) instead");
  std::vector<std::int64_t> segs = detail::boundary_segments(input);
  const int threads = stage_threads(input.threads, n);

  // "delaunay", or "tetrahedra" when given (copied and checked)
  stages.start(input.tetrahedra != nullptr ? "tetrahedra" : "delaunay");
  // The points translated to the centroid (summed in row order, as NumPy's
  // mean over axis 0) and scaled by a power of two when tiny or huge, as the
  // Python pipeline does (spatial.hpp). When the engine triangulates (and no
  // order or chain over the caller's tetrahedra is asked for), the vertices
  // are numbered along the Morton curve as in the closed pipeline
  // (prepare_points: the same coordinates, permuted), so that the passes
  // over the tetrahedra read nearby points.
  // Everything the caller sees stays in the input numbering: the order's
  // tie rule reads the input rows (point_ids), the routing runs on them, and
  // the faces are mapped back (the routing's ties go to the smaller input
  // row either way). On benchmarks/bench_open.py's 1M cloud, one thread,
  // builds alternating: filling 0.68-0.72 s -> 0.50-0.59 s, the rest within
  // the machine's noise.
  const bool renumber =
      input.tetrahedra == nullptr && !cech && !input.keep_order && !input.keep_chain;
  PreparedPoints prep =
      renumber ? prepare_points(input.points, n) : centred_points(input.points, n);
  const std::vector<double>& local = prep.local;
  const double scale = prep.scale;
  std::copy_n(prep.centroid, 3, result.centroid);
  // input row <-> vertex of the triangulation
  const auto vertex_of = [&](std::int64_t row) {
    return renumber ? std::int64_t(prep.internal_ids[std::size_t(row)]) : row;
  };
  const auto row_of = [&](Index v) { return renumber ? prep.point_ids[std::size_t(v)] : v; };
  Tetrahedralization tt;
  // the tetrahedra and neighbours read by every later stage: the caller's
  // arrays in place when given (checked here, not copied), else tt's
  const Index* tets_in = nullptr;
  const Index* nbrs_in = nullptr;
  std::size_t t = 0;
  if (input.tetrahedra != nullptr) {
    if (input.neighbors == nullptr)
      throw InvalidInputError("`tetrahedra` given without `neighbors`");
    t = input.n_tetrahedra;
    tets_in = input.tetrahedra;
    nbrs_in = input.neighbors;
    std::vector<std::uint8_t> on(n, 0);
    for (std::size_t i = 0; i < 4 * t; ++i) {
      const std::int32_t v = tets_in[i];
      if (v < 0 || std::size_t(v) >= n)
        throw InvalidInputError("`tetrahedra` has vertex " + std::to_string(v) + " outside [0, " +
                                std::to_string(n) + ")");
      on[std::size_t(v)] = 1;
    }
    for (std::size_t i = 0; i < 4 * t; ++i) {
      const std::int32_t x = nbrs_in[i];
      if (x < -1 || x >= std::int64_t(t))
        throw InvalidInputError("`neighbors` has tetrahedron " + std::to_string(x) +
                                " outside [-1, " + std::to_string(t) + ")");
    }
    for (std::size_t i = 0; i < n; ++i)
      if (!on[i]) result.dropped_points.push_back(std::int32_t(i));
  } else {
    DelaunayOptions options;
    options.threads = threads;
    tt = delaunay_3d(local.data(), n, options);
    // (a duplicate keeps its first copy, the first input row: the Morton
    // order is stable)
    for (std::size_t i = 0; i < n; ++i)
      if (tt.vertex_of_point[i] != Index(i)) result.dropped_points.push_back(row_of(Index(i)));
    std::sort(result.dropped_points.begin(), result.dropped_points.end());
    std::vector<Index>().swap(tt.vertex_of_point);
    t = tt.n_tetrahedra();
    tets_in = tt.tetrahedra.data();
    nbrs_in = tt.neighbors.data();
  }
  result.n_tetrahedra = std::int64_t(t);
  result.points_dropped = std::int64_t(result.dropped_points.size());

  std::vector<std::int32_t> chosen;  // Čech: triangles of the patch, in the triangle order
  std::vector<FaceCode> chosen_codes;  // Delaunay: the same as face codes
  FaceFilling filling;                 // Delaunay: the co-tree filling
  std::vector<std::uint32_t> spatial;  // Delaunay: the patch's faces in a spatial order
  std::vector<std::int32_t> by_rank;   // and their rows in that order
  std::vector<std::int32_t> tri_storage;
  const std::int32_t* tri = nullptr;
  std::vector<std::int64_t> directed;

  if (cech) {
    stages.start("cech_complex");
    const double radius = input.radius * scale;  // in the scaled local units
    Cech c = cech_complex(local.data(), n, radius, threads);
    if (c.pair_codes.empty())
      throw NotABoundaryError("the Cech complex of radius " + detail::format_g4(radius) +
                              " has no edge; increase the radius");
    stages.start("boundary");
    const auto is_edge = [&](std::int64_t a, std::int64_t b) {
      const std::int64_t code = std::min(a, b) * std::int64_t(n) + std::max(a, b);
      return std::binary_search(c.pair_codes.begin(), c.pair_codes.end(), code);
    };
    const detail::NeighbourFn neighbours = [&](std::int64_t v,
                                               const std::function<void(std::int64_t)>& visit) {
      for (std::int64_t k = c.indptr[v]; k < c.indptr[v + 1]; ++k) visit(c.nbr[k]);
    };
    directed = detail::route_segments(local.data(), n, segs, is_edge, neighbours, result.routed);
    const std::vector<std::int64_t> cycle = detail::cycle_mod2(directed);
    const std::size_t m = c.triangles.size() / 3;
    result.n_triangles = std::int64_t(m);
    if (m == 0)
      throw NotABoundaryError("the Cech complex of radius " + detail::format_g4(input.radius) +
                              " has no triangle; increase the radius");
    stages.start("order");
    const std::vector<Index> order = triangle_order(local.data(), c.triangles.data(), m, threads);
    stages.start("filling");
    check_boundary_cycle(cycle, true);
    if (!cycle.empty()) {
      try {
        chosen = detail::exact_filling(c.triangles, order, cycle);
      } catch (const NotABoundaryError& e) {
        throw NotABoundaryError("the boundary does not bound in the Cech complex of radius " +
                                detail::format_g4(input.radius) + ": " + e.what() +
                                "; increase the radius");
      }
    }
    tri_storage.swap(c.triangles);
    tri = tri_storage.data();
  } else {
    if (input.tetrahedra != nullptr) {
      check_symmetric(nbrs_in, t, threads);
      check_one_boundary_surface(tets_in, nbrs_in, t, threads);
    }
    const Index* tets = tets_in;
    const Index* nbrs = nbrs_in;
    // the triangle order as face codes (no triangle or dual-edge arrays: the
    // filling reads both from the tetrahedra), computed on another thread
    // while the boundary is routed, when threads allow
    // Without an order given or kept, the filling needs only each
    // tetrahedron's largest face and the order of the faces it still has to
    // visit (cotree_filling_of_faces_contracted): "order" is then that.
    const bool contracted = input.order == nullptr && !input.keep_order;
    const Index* tie_ids = renumber ? prep.point_ids.data() : nullptr;
    std::vector<FaceCode> order;
    std::vector<std::int8_t> largest;
    double order_seconds = 0.0;
    auto compute_order = [&] {
      const auto t0 = Clock::now();
      if (contracted)
        largest = heaviest_faces(local.data(), tets, t, threads, tie_ids);
      else
        order = face_order(local.data(), tets, nbrs, t, threads, tie_ids);
      order_seconds = seconds_since(t0);
    };
    // joined on every way out (an error while routing, a cancelling progress)
    struct Joiner {
      std::thread thread;
      ~Joiner() {
        if (thread.joinable()) thread.join();
      }
    } ahead;
    if (input.order != nullptr) {  // an earlier call's, for these tetrahedra
      if (input.tetrahedra == nullptr)
        throw InvalidInputError("`order` is given without `tetrahedra`");
      order.assign(input.order, input.order + input.n_order);
      check_face_order(order, nbrs, t);
    } else if (threads >= 2) {
      ahead.thread = std::thread(compute_order);
    }
    {
      stages.start("boundary");
      // edges at the boundary's own vertices from one pass over the
      // tetrahedra (their incident tetrahedra, ascending); the whole vertex
      // -> tetrahedra incidence only once a segment must be routed
      std::vector<std::uint8_t> on_boundary(n, 0);
      for (std::int64_t v : segs) on_boundary[std::size_t(vertex_of(v))] = 1;
      std::vector<std::pair<std::int32_t, std::int32_t>> at_boundary;  // (vertex, tetrahedron)
      for (std::size_t i = 0; i < t; ++i)
        for (int k = 0; k < 4; ++k)
          if (on_boundary[std::size_t(tets[4 * i + k])])
            at_boundary.emplace_back(tets[4 * i + k], std::int32_t(i));
      std::stable_sort(at_boundary.begin(), at_boundary.end(),
                       [](const auto& x, const auto& y) { return x.first < y.first; });
      // the routing sees input rows (its ties go to the smaller row, as
      // without the renumbering), and their coordinates
      const auto is_edge = [&](std::int64_t row_a, std::int64_t row_b) {
        const std::int32_t a = std::int32_t(vertex_of(row_a)), b = std::int32_t(vertex_of(row_b));
        auto it = std::lower_bound(at_boundary.begin(), at_boundary.end(), a,
                                   [](const auto& x, std::int32_t v) { return x.first < v; });
        for (; it != at_boundary.end() && it->first == a; ++it) {
          const std::int32_t* q = tets + 4 * std::size_t(it->second);
          if (q[0] == b || q[1] == b || q[2] == b || q[3] == b) return true;
        }
        return false;
      };
      VertexStars stars(tets, nbrs, t, n);
      std::vector<std::int32_t> star;
      const detail::NeighbourFn neighbours =
          [&](std::int64_t row, const std::function<void(std::int64_t)>& visit) {
            const std::int32_t v = std::int32_t(vertex_of(row));
            stars.of(v, star);
            for (const std::int32_t i : star) {
              const std::int32_t* q = tets + 4 * std::size_t(i);
              for (int j = 0; j < 4; ++j)
                if (q[j] != v) visit(row_of(q[j]));
            }
          };
      std::vector<double> by_row;  // the coordinates by input row, for a routing
      bool routes = false;
      for (std::size_t s = 0; s < segs.size() && !routes; s += 2)
        routes = !is_edge(segs[s], segs[s + 1]);
      if (renumber && routes) {
        by_row.resize(3 * n);
        for (std::size_t v = 0; v < n; ++v)
          std::copy_n(local.data() + 3 * v, 3, by_row.data() + 3 * std::size_t(prep.point_ids[v]));
      }
      directed = detail::route_segments(by_row.empty() ? local.data() : by_row.data(), n, segs,
                                        is_edge, neighbours, result.routed);
    }
    const std::vector<std::int64_t> cycle = detail::cycle_mod2(directed);
    if (ahead.thread.joinable()) {
      stages.stop();
      ahead.thread.join();
      result.timings.emplace_back("order", order_seconds);
    } else if (input.order == nullptr) {
      stages.start("order");
      compute_order();
    }
    stages.start("filling");
    check_boundary_cycle(cycle, false);
    std::vector<std::int64_t> cycle_vertices(cycle.size());  // in the triangulation's numbering
    for (std::size_t i = 0; i < cycle.size(); ++i) cycle_vertices[i] = vertex_of(cycle[i]);
    const View<std::int64_t> cycle_view{cycle_vertices.data(), cycle_vertices.size()};
    if (contracted) {
      const FaceOrderFn order_of = [&](const ListedFaces* listed) {
        return listed ? face_order_of_listed(local.data(), tets, t, threads, tie_ids, *listed)
                      : face_order(local.data(), tets, nbrs, t, threads, tie_ids);
      };
      filling = cotree_filling_of_faces_contracted(local.data(), tets, nbrs, t, n, largest.data(),
                                                   order_of, cycle_view, threads);
    } else {
      filling = cotree_filling_of_faces(local.data(), tets, nbrs, t, n,
                                        View<FaceCode>{order.data(), order.size()}, cycle_view);
    }
    const std::size_t f = std::size_t(filling.info.n_tree + filling.info.n_cotree);
    result.n_triangles = std::int64_t(f);
    result.filling_fallback = filling.info.fallback;
    const auto in_chain = [&](FaceCode c) { return filling.chain[c >> 6] >> (c & 63) & 1u; };
    chosen_codes.swap(filling.codes);
    if (input.keep_order) result.order = order;
    if (input.keep_chain) {  // over dual_graph's rows: the listed codes, ascending
      result.chain.assign(f, 0);
      std::size_t row = 0;
      for (std::size_t i = 0; i < t; ++i)
        for (int k = 0; k < 4; ++k) {
          const Index j = nbrs[4 * i + k];
          if (j < 0 || std::size_t(j) > i) result.chain[row++] = in_chain(FaceCode(4 * i + k));
        }
    }
  }

  stages.start("output");
  if (cech) {
    result.faces.resize(3 * chosen.size());
    for (std::size_t i = 0; i < chosen.size(); ++i)
      for (int k = 0; k < 3; ++k) result.faces[3 * i + k] = tri[3 * std::size_t(chosen[i]) + k];
  } else {
    // the patch's faces in the order of the chain bitmap (the tetrahedra in
    // order: for the engine's own triangulation, canonical rows of Morton
    // numbered points, which keeps the orientation's passes local), and where
    // each goes in the output (the triangle order): through each code's rank
    // among the patch's codes (popcounts of the bitmap). The orientation takes
    // the rows in that order and writes them to their output rows.
    const std::vector<std::uint64_t>& bits = filling.chain;
    std::vector<std::uint32_t> before(bits.size() + 1, 0);
    for (std::size_t w = 0; w < bits.size(); ++w)
      before[w + 1] = before[w] + detail::popcount64(bits[w]);
    const std::size_t m = chosen_codes.size();
    const Index* tets = tets_in;
    spatial.resize(m);  // rank -> output row
    const int workers = std::max(threads, 1);
    detail::for_each_index(workers, m, [&](std::size_t i) {
      const FaceCode c = chosen_codes[i];
      const std::uint64_t below = bits[c >> 6] & ((std::uint64_t{1} << (c & 63)) - 1);
      spatial[before[c >> 6] + detail::popcount64(below)] = std::uint32_t(i);
    });
    by_rank.resize(3 * m);
    constexpr std::size_t kWords = 1 << 10;  // words of the bitmap a task
    detail::for_each_index(workers, (bits.size() + kWords - 1) / kWords, [&](std::size_t b) {
      std::size_t p = before[b * kWords];
      for (std::size_t w = b * kWords; w < std::min(bits.size(), (b + 1) * kWords); ++w)
        for (std::uint64_t x = bits[w]; x; x &= x - 1, ++p) {
          const FaceCode c = FaceCode(64 * w + std::size_t(__builtin_ctzll(x)));
          Index v[3];
          face_vertices(tets, c, v);
          for (int k = 0; k < 3; ++k) v[k] = row_of(v[k]);
          if (v[0] > v[1]) std::swap(v[0], v[1]);
          if (v[1] > v[2]) std::swap(v[1], v[2]);
          if (v[0] > v[1]) std::swap(v[0], v[1]);
          std::copy_n(v, 3, by_rank.data() + 3 * p);
        }
    }, 1);
    result.faces.resize(3 * m);  // (written by the orientation)
  }
  const std::size_t n_faces = result.faces.size() / 3;
  orient_open_patch(result.faces.data(), n_faces, directed.data(), directed.size() / 2, n,
                    spatial.empty() ? nullptr : spatial.data(), threads,
                    renumber ? prep.internal_ids.data() : nullptr,
                    by_rank.empty() ? nullptr : by_rank.data());
  std::vector<std::int32_t>().swap(by_rank);
  result.boundary_edges = std::move(directed);

  stages.start("topology");
  const std::size_t m = result.faces.size() / 3;
  result.topology = surface_topology(result.faces.data(), m, threads);
  result.points_used = result.topology.n_vertices;  // the vertices on a face
  stages.stop();
  result.message = std::string("open patch (") + (cech ? "cech" : "delaunay") + "): " +
                   std::to_string(m) + " faces through " + std::to_string(result.points_used) +
                   " of " + std::to_string(n) + " points, boundary of " +
                   std::to_string(result.boundary_edges.size() / 2) + " edges (" +
                   std::to_string(result.routed.size()) + " segment(s) routed), " +
                   std::to_string(result.topology.boundary_loops) + " boundary loop(s), " +
                   std::to_string(result.topology.non_manifold_edges) +
                   " non-manifold edge(s), " + detail::format_g4(seconds_since(t_call)) + " s";
  return result;
}

}  // namespace lexfilter
