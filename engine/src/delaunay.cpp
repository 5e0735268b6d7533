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
#include <atomic>
#include <cmath>
#include <cstdint>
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

// The row of a cell: its vertex labels in ascending order, the last two
// swapped back when the sort was an odd permutation (so the row keeps
// CGAL's positive orientation); pos[k] is the cell's index of row[k].
template <class Cell>
inline void cell_row(const Cell& cell, Index row[4], int pos[4]) {
  Index w[4];
  for (int k = 0; k < 4; ++k) {
    w[k] = cell->vertex(k)->info();
    pos[k] = k;
  }
  // insertion sort of the 4 positions by label, counting swaps (parity)
  int swaps = 0;
  for (int i = 1; i < 4; ++i)
    for (int j = i; j > 0 && w[pos[j - 1]] > w[pos[j]]; --j) {
      std::swap(pos[j - 1], pos[j]);
      ++swaps;
    }
  if (swaps & 1) std::swap(pos[2], pos[3]);
  for (int k = 0; k < 4; ++k) row[k] = w[pos[k]];
}

// The canonical order of the rows: sorted by their sorted vertex tuple. A
// counting sort on the first (smallest) label, then a small sort inside
// each bucket (about t/n rows) on the other three; the tuples are distinct,
// so the result does not depend on which thread filled a bucket in which
// order. The export (rows_by_first_label, while the triangulation exists)
// writes each row into its bucket; canonical_order (after the
// triangulation is freed) sorts the buckets and renumbers the neighbours.
//
// Between the two, bucket v is rows [first_row[v], first_row[v + 1]) of
// out.tetrahedra and out.neighbors, a row of out.tetrahedra reads (b, lo,
// hi, cell | kSwapped if the row has c > d): its other three labels, c and
// d as a sorted pair, and the cell's place in CGAL's order; out.neighbors
// and out.located hold places in CGAL's order.
constexpr std::uint32_t kSwapped = std::uint32_t(1) << 31;
constexpr std::size_t kCellChunk = 4096;  // cells a task, read in CGAL's order

// f(i, cell) for the finite cells in CGAL's order on the threads, from
// every kCellChunk-th iterator (so no n-sized array of handles)
template <class Iterator, class F>
void for_each_cell(const std::vector<Iterator>& chunk_begin, std::size_t t, int threads,
                   const F& f) {
  detail::for_each_index(threads, chunk_begin.size(), [&](std::size_t c) {
    Iterator cell = chunk_begin[c];
    const std::size_t end = std::min(t, (c + 1) * kCellChunk);
    for (std::size_t i = c * kCellChunk; i < end; ++i, ++cell) f(i, cell);
  }, 1);
}

template <class DT>
std::vector<std::uint32_t> rows_by_first_label(DT& dt, std::size_t n, int threads,
                                               Tetrahedralization& out) {
  using U = std::uint32_t;
  using Iterator = typename DT::Finite_cells_iterator;
  // hull cells get info -1, the others their place in CGAL's order, so that
  // a neighbour's info is its place or -1
  std::vector<typename DT::Cell_handle> hull;
  dt.incident_cells(dt.infinite_vertex(), std::back_inserter(hull));
  for (auto cell : hull) cell->info() = -1;
  const std::size_t t = dt.number_of_cells() - hull.size();
  if (t > kMaxIndex)
    throw InvalidInputError("the triangulation has " + std::to_string(t) +
                            " tetrahedra; at most 2**31 - 2 are supported");
  std::vector<typename DT::Cell_handle>().swap(hull);
  std::vector<Iterator> chunk_begin;
  {
    Index i = 0;
    for (Iterator cell = dt.finite_cells_begin(); cell != dt.finite_cells_end(); ++cell, ++i) {
      if (std::size_t(i) % kCellChunk == 0) chunk_begin.push_back(cell);
      cell->info() = i;
    }
  }
  // bucket sizes, and each cell's positions of its row (2 bits each)
  LargeArray<std::uint8_t> positions(t);
  std::vector<std::atomic<U>> fill(n + 1);
  for_each_cell(chunk_begin, t, threads, [&](std::size_t i, const Iterator& cell) {
    Index row[4];
    int pos[4];
    cell_row(cell, row, pos);
    positions[i] = std::uint8_t(pos[0] | pos[1] << 2 | pos[2] << 4 | pos[3] << 6);
    fill[std::size_t(row[0]) + 1].fetch_add(1, std::memory_order_relaxed);
  });
  std::vector<U> first_row(n + 1, 0);
  for (std::size_t v = 0; v < n; ++v) {
    first_row[v + 1] = first_row[v] + fill[v + 1].load(std::memory_order_relaxed);
    fill[v].store(first_row[v], std::memory_order_relaxed);
  }
  // read in random order by every later stage; zeroed on first touch and
  // by the resize (about 0.3 s for both at 1M points), so one on each thread
  detail::for_each_index(threads, 2, [&](std::size_t k) {
    resize_on_huge_pages(k == 0 ? out.tetrahedra : out.neighbors, 4 * t);
  }, 1);
  Index* tet = out.tetrahedra.data();
  Index* nb = out.neighbors.data();
  for_each_cell(chunk_begin, t, threads, [&](std::size_t i, const Iterator& cell) {
    const std::uint8_t p = positions[i];
    Index row[4], across[4];
    for (int k = 0; k < 4; ++k) {
      const int at = (p >> (2 * k)) & 3;
      row[k] = cell->vertex(at)->info();
      across[k] = cell->neighbor(at)->info();
    }
    const std::size_t r = fill[std::size_t(row[0])].fetch_add(1, std::memory_order_relaxed);
    const bool swapped = row[2] > row[3];
    tet[4 * r] = row[1];
    tet[4 * r + 1] = std::min(row[2], row[3]);
    tet[4 * r + 2] = std::max(row[2], row[3]);
    tet[4 * r + 3] = Index(U(i) | (swapped ? kSwapped : 0));
    std::copy(across, across + 4, nb + 4 * r);
  });
  return first_row;
}

void canonical_order(Tetrahedralization& out, const std::vector<std::uint32_t>& first_row,
                     int threads) {
  using U = std::uint32_t;
  const std::size_t n = first_row.size() - 1, t = out.n_tetrahedra();
  Index* tet = out.tetrahedra.data();
  Index* nb = out.neighbors.data();
  LargeArray<Index> row_of(t);  // by place in CGAL's order
  struct Entry {
    U b, lo, hi, cell;
    Index across[4];
  };
  auto less = [](const Entry& x, const Entry& y) {
    if (x.b != y.b) return x.b < y.b;
    if (x.lo != y.lo) return x.lo < y.lo;
    return x.hi < y.hi;
  };
  detail::for_each_index(threads, n, [&](std::size_t v) {
    const std::size_t lo = first_row[v], k = first_row[v + 1] - lo;
    constexpr std::size_t kOnStack = 64;
    Entry on_stack[kOnStack];
    std::vector<Entry> on_heap;
    Entry* e = on_stack;
    if (k > kOnStack) {
      on_heap.resize(k);
      e = on_heap.data();
    }
    for (std::size_t j = 0; j < k; ++j) {
      const Index* q = tet + 4 * (lo + j);
      e[j] = {U(q[0]), U(q[1]), U(q[2]), U(q[3]), {}};
      std::copy_n(nb + 4 * (lo + j), 4, e[j].across);
    }
    std::sort(e, e + k, less);
    for (std::size_t j = 0; j < k; ++j) {
      Index* row = tet + 4 * (lo + j);
      const bool swapped = e[j].cell & kSwapped;
      row[0] = Index(v);
      row[1] = Index(e[j].b);
      row[2] = Index(swapped ? e[j].hi : e[j].lo);
      row[3] = Index(swapped ? e[j].lo : e[j].hi);
      std::copy_n(e[j].across, 4, nb + 4 * (lo + j));
      row_of[e[j].cell & ~kSwapped] = Index(lo + j);
    }
  }, 256);
  detail::for_each_index(threads, 4 * t, [&](std::size_t x) {
    if (nb[x] >= 0) nb[x] = row_of[std::size_t(nb[x])];
  }, 1 << 16);
  for (Index& c : out.located)
    if (c >= 0) c = row_of[std::size_t(c)];
}

// The cell containing each query, as its info: its place in CGAL's order
// until canonical_order renumbers it (-1 beyond the hull).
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
  std::vector<std::uint32_t> first_row;
  {
    auto make = MakePair{xyz};
    auto first = boost::make_transform_iterator(boost::counting_iterator<Index>(0), make);
    auto last = boost::make_transform_iterator(boost::counting_iterator<Index>(Index(n)), make);
    DT dt(lock...);
    dt.insert(first, last);
    if (dt.dimension() < 3) throw DegenerateInputError("`points`: " + dimension_message(dt.dimension()));
    out.vertex_of_point = resolve_duplicates(dt, xyz, n);
    first_row = rows_by_first_label(dt, n, threads, out);
    out.located = locate_queries(dt, options);
  }  // the triangulation is freed here, before the sort
  canonical_order(out, first_row, threads);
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
