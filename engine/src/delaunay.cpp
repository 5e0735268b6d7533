// 3D Delaunay on CGAL, moved from lexfilter/geometry/_cgal_delaunay.cpp
// (same canonical output) into the engine, in int32 indices.
//
// CGAL's triangulation packages are GPL-3.0-or-later, like this project.
#include "lexfilter/delaunay.hpp"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Delaunay_triangulation_cell_base_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/version.h>

#include <boost/iterator/counting_iterator.hpp>
#include <boost/iterator/transform_iterator.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numeric>
#include <string>
#include <utility>

#include "format.hpp"
#include "lexfilter/errors.hpp"
#include "lexfilter/large_array.hpp"
#include "lexfilter/threads.hpp"
#include "parallel.hpp"

#ifdef CGAL_LINKED_WITH_TBB
#include <tbb/task_arena.h>
#endif

namespace lexfilter {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<Index, K>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<
    Index, K, CGAL::Delaunay_triangulation_cell_base_3<K>>;

using SequentialTds = CGAL::Triangulation_data_structure_3<Vb, Cb, CGAL::Sequential_tag>;
using SequentialDelaunay = CGAL::Delaunay_triangulation_3<K, SequentialTds>;

#ifdef CGAL_LINKED_WITH_TBB
using ParallelTds = CGAL::Triangulation_data_structure_3<Vb, Cb, CGAL::Parallel_tag>;
using ParallelDelaunay =
    CGAL::Delaunay_triangulation_3<K, ParallelTds, CGAL::Default,
                                   CGAL::Spatial_lock_grid_3<CGAL::Tag_priority_blocking>>;
#endif

constexpr double kMaxCoordinate = 1e50;  // lexfilter.core._validation.MAX_COORDINATE
constexpr std::size_t kMaxIndex = 2147483646;  // 2**31 - 2: Index and -1 fit

// (point, index) pairs generated on the fly: no n-sized vector of pairs.
struct MakePair {
  const double* xyz;
  std::pair<Point, Index> operator()(Index i) const {
    return {Point(xyz[3 * std::size_t(i)], xyz[3 * std::size_t(i) + 1],
                  xyz[3 * std::size_t(i) + 2]),
            i};
  }
};

// vertex_of_point from the vertex infos. With exact duplicates, CGAL keeps
// one vertex per group of equal points and leaves in its info the index of
// whichever copy was inserted last (order-dependent); rewrite it to the
// smallest index of the group, so the result is canonical.
template <class DT>
std::vector<Index> resolve_duplicates(DT& dt, const double* xyz, std::size_t n) {
  std::vector<Index> rep(n, -1);
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v)
    rep[v->info()] = v->info();
  if (dt.number_of_vertices() == n) return rep;

  std::vector<Index> idx(n);
  std::iota(idx.begin(), idx.end(), Index(0));
  auto less = [xyz](Index a, Index b) {
    const double* p = xyz + 3 * std::size_t(a);
    const double* q = xyz + 3 * std::size_t(b);
    if (p[0] != q[0]) return p[0] < q[0];
    if (p[1] != q[1]) return p[1] < q[1];
    if (p[2] != q[2]) return p[2] < q[2];
    return a < b;
  };
  auto equal = [xyz](Index a, Index b) {
    const double* p = xyz + 3 * std::size_t(a);
    const double* q = xyz + 3 * std::size_t(b);
    return p[0] == q[0] && p[1] == q[1] && p[2] == q[2];
  };
  std::sort(idx.begin(), idx.end(), less);
  for (std::size_t lo = 0; lo < idx.size();) {
    std::size_t hi = lo + 1;
    while (hi < idx.size() && equal(idx[lo], idx[hi])) ++hi;
    if (hi - lo > 1) {
      const Index canon = idx[lo];  // smallest index of the group
      int found = 0;
      for (std::size_t j = lo; j < hi; ++j) found += (rep[idx[j]] == idx[j]);
      if (found != 1)
        throw Error("internal error: a group of duplicate points has " + std::to_string(found) +
                    " CGAL vertices instead of 1");
      for (std::size_t j = lo; j < hi; ++j) rep[idx[j]] = canon;
    }
    lo = hi;
  }
  // rep[old vertex info] is now the group minimum; relabel the vertices
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v)
    v->info() = rep[v->info()];
  for (std::size_t i = 0; i < n; ++i)
    if (rep[i] < 0)
      throw Error("internal error: input point " + std::to_string(i) + " has no CGAL vertex");
  return rep;
}

// Export the finite cells in CGAL's iteration order, each row in canonical
// positively oriented vertex order, neighbours as iteration indices.
template <class DT>
void export_cells(DT& dt, Tetrahedralization& out) {
  // hull cells get info -1, so that a neighbour's info is its index or -1
  // without reading its vertices; counting them spares a pass over the cells
  std::vector<typename DT::Cell_handle> hull;
  dt.incident_cells(dt.infinite_vertex(), std::back_inserter(hull));
  for (auto cell : hull) cell->info() = -1;
  const std::size_t t = dt.number_of_cells() - hull.size();
  if (t > kMaxIndex)
    throw InvalidInputError("the triangulation has " + std::to_string(t) +
                            " tetrahedra; at most 2**31 - 2 are supported");
  Index c = 0;
  for (auto cell = dt.finite_cells_begin(); cell != dt.finite_cells_end(); ++cell)
    cell->info() = c++;
  // read in random order by every stage after this one
  resize_on_huge_pages(out.tetrahedra, 4 * t);
  resize_on_huge_pages(out.neighbors, 4 * t);
  Index* tet = out.tetrahedra.data();
  Index* nb = out.neighbors.data();
  for (auto cell = dt.finite_cells_begin(); cell != dt.finite_cells_end();
       ++cell, tet += 4, nb += 4) {
    Index w[4];
    int pos[4] = {0, 1, 2, 3};
    for (int k = 0; k < 4; ++k) w[k] = cell->vertex(k)->info();
    // insertion sort of the 4 positions by label, counting swaps (parity)
    int swaps = 0;
    for (int i = 1; i < 4; ++i)
      for (int j = i; j > 0 && w[pos[j - 1]] > w[pos[j]]; --j) {
        std::swap(pos[j - 1], pos[j]);
        ++swaps;
      }
    // an odd permutation would flip the orientation: swap the last two back
    if (swaps & 1) std::swap(pos[2], pos[3]);
    for (int k = 0; k < 4; ++k) {
      tet[k] = w[pos[k]];
      nb[k] = cell->neighbor(pos[k])->info();
    }
  }
}

// The cell containing each query, as export indices (-1 beyond the hull).
template <class DT>
std::vector<Index> locate_queries(const DT& dt, const DelaunayOptions& options) {
  std::vector<Index> out(options.n_queries, -1);
  typename DT::Cell_handle hint;
  for (std::size_t i = 0; i < options.n_queries; ++i) {
    const double* q = options.queries + 3 * i;
    typename DT::Locate_type lt;
    int li, lj;
    auto cell = dt.locate(Point(q[0], q[1], q[2]), lt, li, lj);
    if (lt == DT::OUTSIDE_CONVEX_HULL || lt == DT::OUTSIDE_AFFINE_HULL || dt.is_infinite(cell))
      continue;
    out[i] = cell->info();
  }
  return out;
}

// Sort rows by their sorted vertex tuple and renumber the neighbours (and
// the located cells). Rows are (a, b, c, d) or (a, b, d, c) with
// a < b < c < d, so the first column is the smallest label: a counting sort
// on it, then a small comparison sort inside each bucket (about t/n rows),
// then the rows are gathered into new arrays one array at a time.
void canonical_order(Tetrahedralization& out, std::size_t n, int threads) {
  using U = std::uint32_t;
  const std::size_t t = out.n_tetrahedra();
  const Index* T = out.tetrahedra.data();
  std::vector<U> start(n + 1, 0);
  for (std::size_t r = 0; r < t; ++r) ++start[T[4 * r] + 1];
  for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  struct Rest {
    U b, c, d, row;
  };
  std::vector<Rest> rest(t);
  {
    std::vector<U> fill(start.begin(), start.end() - 1);
    for (std::size_t r = 0; r < t; ++r) {
      const Index* p = T + 4 * r;
      rest[fill[p[0]]++] = {U(p[1]), U(std::min(p[2], p[3])), U(std::max(p[2], p[3])), U(r)};
    }
  }
  auto less = [](const Rest& x, const Rest& y) {
    if (x.b != y.b) return x.b < y.b;
    if (x.c != y.c) return x.c < y.c;
    return x.d < y.d;
  };
  detail::for_each_index(threads, n, [&](std::size_t v) {
    if (start[v + 1] - start[v] > 1)
      std::sort(rest.begin() + start[v], rest.begin() + start[v + 1], less);
  });
  std::vector<U>().swap(start);
  std::vector<U> order(t), rank(t);
  for (std::size_t r = 0; r < t; ++r) {
    order[r] = rest[r].row;
    rank[rest[r].row] = U(r);
  }
  std::vector<Rest>().swap(rest);

  std::vector<Index> sorted;
  resize_on_huge_pages(sorted, 4 * t);
  detail::for_each_index(threads, t, [&](std::size_t r) {
    std::copy_n(T + 4 * std::size_t(order[r]), 4, sorted.data() + 4 * r);
  });
  out.tetrahedra.swap(sorted);
  const Index* N = out.neighbors.data();
  detail::for_each_index(threads, t, [&](std::size_t r) {
    const Index* q = N + 4 * std::size_t(order[r]);
    for (int k = 0; k < 4; ++k) sorted[4 * r + k] = q[k] < 0 ? Index(-1) : Index(rank[q[k]]);
  });
  out.neighbors.swap(sorted);
  for (Index& c : out.located)
    if (c >= 0) c = Index(rank[c]);
}

std::string dimension_message(int dim) {
  return "points span only a " + std::to_string(dim) + "-dimensional affine subspace (" +
         (dim == 2 ? std::string("all coplanar")
                   : dim == 1 ? std::string("all collinear") : std::string("all identical")) +
         "); a 3D Delaunay triangulation needs 4 affinely independent points";
}

template <class DT, class... LockArgs>
Tetrahedralization build(const double* xyz, std::size_t n, const DelaunayOptions& options,
                         int threads, LockArgs... lock) {
  Tetrahedralization out;
  out.threads_used = threads;
  {
    auto make = MakePair{xyz};
    auto first = boost::make_transform_iterator(boost::counting_iterator<Index>(0), make);
    auto last = boost::make_transform_iterator(boost::counting_iterator<Index>(Index(n)), make);
    DT dt(lock...);
    dt.insert(first, last);
    if (dt.dimension() < 3) throw DegenerateInputError("`points`: " + dimension_message(dt.dimension()));
    out.vertex_of_point = resolve_duplicates(dt, xyz, n);
    export_cells(dt, out);
    out.located = locate_queries(dt, options);
  }  // the triangulation is freed here, before the sort
  canonical_order(out, n, threads);
  return out;
}

}  // namespace

void check_points(const double* xyz, std::size_t n, const char* name, std::size_t min_points) {
  std::size_t non_finite = 0, big = 0, first_non_finite = 0, first_big = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = xyz + 3 * i;
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) {
      if (non_finite++ == 0) first_non_finite = i;
    } else if (std::max({std::abs(p[0]), std::abs(p[1]), std::abs(p[2])}) > kMaxCoordinate) {
      if (big++ == 0) first_big = i;
    }
  }
  const std::string arg = std::string("`") + name + "`";
  if (non_finite)
    throw InvalidInputError(arg + " has " + std::to_string(non_finite) +
                            " point(s) with NaN or infinite coordinates (first: row " +
                            std::to_string(first_non_finite) + ")");
  if (big)
    throw InvalidInputError(arg + " has " + std::to_string(big) +
                            " point(s) with a coordinate beyond \u00b11e+50 (first: row " +
                            std::to_string(first_big) + ", " +
                            detail::python_point(xyz + 3 * first_big) +
                            "); squared distances would overflow: rescale the cloud");
  if (n < min_points)
    throw DegenerateInputError(arg + " needs at least 4 points for a 3D triangulation, got " +
                               std::to_string(n));
}

Tetrahedralization delaunay_3d(const double* xyz, std::size_t n, const DelaunayOptions& options) {
  if (n < 4)
    throw DegenerateInputError("`points` needs at least 4 points for a 3D triangulation, got " +
                               std::to_string(n));
  if (n > kMaxIndex)
    throw InvalidInputError("`points` has " + std::to_string(n) +
                            " rows; at most 2**31 - 2 are supported");
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    hi[k] = -lo[k];
  }
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const double x = xyz[3 * i + k];
      if (!std::isfinite(x))
        throw InvalidInputError("`points` row " + std::to_string(i) +
                                " has a NaN or infinite coordinate");
      lo[k] = std::min(lo[k], x);
      hi[k] = std::max(hi[k], x);
    }
  for (std::size_t i = 0; i < 3 * options.n_queries; ++i)
    if (!std::isfinite(options.queries[i]))
      throw InvalidInputError("query " + std::to_string(i / 3) +
                              " has a NaN or infinite coordinate");
  const int threads = stage_threads(options.threads, n);
#ifdef CGAL_LINKED_WITH_TBB
  if (threads > 1) {
    // lock grid over the bounding box, 50^3 cells as in CGAL's examples
    double pad = 0;
    for (int k = 0; k < 3; ++k) pad = std::max(pad, hi[k] - lo[k]);
    pad = pad * 1e-3 + 1e-12;
    tbb::task_arena arena(threads);
    Tetrahedralization out;
    arena.execute([&] {
      ParallelDelaunay::Lock_data_structure locks(
          CGAL::Bbox_3(lo[0] - pad, lo[1] - pad, lo[2] - pad, hi[0] + pad, hi[1] + pad,
                       hi[2] + pad),
          50);
      out = build<ParallelDelaunay>(xyz, n, options, threads, &locks);
    });
    return out;
  }
#endif
  return build<SequentialDelaunay>(xyz, n, options, 1);
}

bool has_tbb() {
#ifdef CGAL_LINKED_WITH_TBB
  return true;
#else
  return false;
#endif
}

const char* cgal_version() { return CGAL_VERSION_STR; }

}  // namespace lexfilter
