// lexfilter.geometry._cgal_delaunay -- 3D Delaunay triangulation on CGAL.
//
// One function, delaunay_3d(points, parallel) -> (tetrahedra, neighbors,
// vertex_of_point), in the conventions of scipy.spatial.Delaunay:
//
//   tetrahedra      (t, 4) int64  indices into the input points; every row is
//                                 positively oriented (CGAL's orientation);
//   neighbors       (t, 4) int64  neighbors[j, k] is the finite tetrahedron
//                                 across the face opposite vertex k of
//                                 tetrahedron j, -1 across the convex hull;
//   vertex_of_point (n,)   int64  the input index of the vertex representing
//                                 input point i: i itself unless i exactly
//                                 duplicates another point, in which case
//                                 the smallest index among its copies.
//
// Canonical output, independent of insertion order and of the thread
// schedule: each row is the ascending vertex tuple (a, b, c, d), or
// (a, b, d, c) when that is what makes it positively oriented; rows are
// sorted by their sorted vertex tuple. CGAL resolves degenerate (cospherical)
// configurations by a symbolic perturbation that does not depend on the
// insertion order, so sequential and parallel builds return identical arrays.
//
// Kernel: Exact_predicates_inexact_constructions_kernel (exact orientation and
// in-sphere tests, so grids and cospherical points need no jiggling).
//
// CGAL's triangulation packages are GPL-3.0-or-later, like this project.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Delaunay_triangulation_cell_base_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/version.h>

#include <boost/iterator/counting_iterator.hpp>
#include <boost/iterator/transform_iterator.hpp>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#ifdef CGAL_LINKED_WITH_TBB
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#endif

// -DLEXFILTER_PROFILE prints the time of each phase to stderr.
#ifdef LEXFILTER_PROFILE
#include <chrono>
#include <cstdio>
#define LEXFILTER_TIC auto lexfilter_t0 = std::chrono::steady_clock::now()
#define LEXFILTER_TOC(what)                                                  \
  do {                                                                       \
    auto t1 = std::chrono::steady_clock::now();                              \
    std::fprintf(stderr, "lexfilter profile: %-24s %8.3f s\n", what,          \
                 std::chrono::duration<double>(t1 - lexfilter_t0).count());  \
    lexfilter_t0 = t1;                                                       \
  } while (0)
#else
#define LEXFILTER_TIC
#define LEXFILTER_TOC(what)
#endif

namespace py = pybind11;

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Index = std::int64_t;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<Index, K>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<
    Index, K, CGAL::Delaunay_triangulation_cell_base_3<K>>;

using SequentialTds =
    CGAL::Triangulation_data_structure_3<Vb, Cb, CGAL::Sequential_tag>;
using SequentialDelaunay = CGAL::Delaunay_triangulation_3<K, SequentialTds>;

#ifdef CGAL_LINKED_WITH_TBB
using ParallelTds =
    CGAL::Triangulation_data_structure_3<Vb, Cb, CGAL::Parallel_tag>;
using ParallelDelaunay =
    CGAL::Delaunay_triangulation_3<K, ParallelTds, CGAL::Default,
                                   CGAL::Spatial_lock_grid_3<CGAL::Tag_priority_blocking>>;
#endif

// Plain C++ results of the build; handed to NumPy without a copy.
struct Result {
  std::vector<Index> tetrahedra;  // t * 4
  std::vector<Index> neighbors;   // t * 4
  std::vector<Index> vertex_of_point;  // n
};

// Raised (as ValueError) for input that admits no 3D triangulation.
struct Degenerate : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// (point, index) pairs generated on the fly: no n-sized vector of pairs.
struct MakePair {
  const double* xyz;
  std::pair<Point, Index> operator()(Index i) const {
    return {Point(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]), i};
  }
};

// vertex_of_point from the vertex infos. With exact duplicates, CGAL keeps one
// vertex per group of equal points and leaves in its info the index of
// whichever copy was inserted last (order-dependent); rewrite it to the
// smallest index of the group, so the result is canonical.
template <class DT>
std::vector<Index> resolve_duplicates(DT& dt, const double* xyz, Index n) {
  std::vector<Index> rep(static_cast<std::size_t>(n), -1);
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v)
    rep[v->info()] = v->info();
  if (static_cast<Index>(dt.number_of_vertices()) == n) return rep;

  std::vector<Index> idx(static_cast<std::size_t>(n));
  std::iota(idx.begin(), idx.end(), Index(0));
  auto less = [xyz](Index a, Index b) {
    const double* p = xyz + 3 * a;
    const double* q = xyz + 3 * b;
    if (p[0] != q[0]) return p[0] < q[0];
    if (p[1] != q[1]) return p[1] < q[1];
    if (p[2] != q[2]) return p[2] < q[2];
    return a < b;
  };
  auto equal = [xyz](Index a, Index b) {
    const double* p = xyz + 3 * a;
    const double* q = xyz + 3 * b;
    return p[0] == q[0] && p[1] == q[1] && p[2] == q[2];
  };
  std::sort(idx.begin(), idx.end(), less);
  for (std::size_t lo = 0; lo < idx.size();) {
    std::size_t hi = lo + 1;
    while (hi < idx.size() && equal(idx[lo], idx[hi])) ++hi;
    if (hi - lo > 1) {
      const Index canon = idx[lo];  // smallest index of the group
      Index found = 0;
      for (std::size_t j = lo; j < hi; ++j) found += (rep[idx[j]] == idx[j]);
      if (found != 1)
        throw std::runtime_error(
            "internal error: a group of duplicate points has " +
            std::to_string(found) + " CGAL vertices instead of 1");
      for (std::size_t j = lo; j < hi; ++j) rep[idx[j]] = canon;
    }
    lo = hi;
  }
  // rep[old vertex info] is now the group minimum; relabel the vertices.
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v)
    v->info() = rep[v->info()];
  for (Index i = 0; i < n; ++i)
    if (rep[i] < 0)
      throw std::runtime_error("internal error: input point " +
                               std::to_string(i) + " has no CGAL vertex");
  return rep;
}

// Export the finite cells in CGAL's iteration order, each row in canonical
// positively oriented vertex order, neighbours as iteration indices.
template <class DT>
void export_cells(DT& dt, Result& out) {
  const std::size_t t = dt.number_of_finite_cells();
  Index c = 0;
  for (auto cell = dt.finite_cells_begin(); cell != dt.finite_cells_end(); ++cell)
    cell->info() = c++;
  out.tetrahedra.resize(4 * t);
  out.neighbors.resize(4 * t);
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
      auto nc = cell->neighbor(pos[k]);
      nb[k] = dt.is_infinite(nc) ? Index(-1) : nc->info();
    }
  }
}

// f(i) for i in [0, n), on TBB's threads when `parallel` (f must be
// independent across i).
template <class F>
void for_each_index(bool parallel, std::size_t n, const F& f) {
#ifdef CGAL_LINKED_WITH_TBB
  if (parallel) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&f](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) f(i);
                      });
    return;
  }
#endif
  (void)parallel;
  for (std::size_t i = 0; i < n; ++i) f(i);
}

// Sort rows by their sorted vertex tuple and renumber the neighbours.
// Rows are (a, b, c, d) or (a, b, d, c) with a < b < c < d, so the first
// column is the smallest label: a counting sort on it (O(n + t)), then a
// small comparison sort inside each bucket (about t/n rows each), then the
// rows are gathered into new arrays one array at a time (independent loads;
// an in-place cycle walk was 8x slower at 10^6 points).
void canonical_order(Result& out, Index n, bool parallel) {
  using U = std::uint32_t;  // labels and rows: n, t < 2^32 is checked
  const std::size_t t = out.tetrahedra.size() / 4;
  if (t >= (std::size_t(1) << 32))
    throw std::runtime_error("more than 2**32 tetrahedra are not supported");
  const Index* T = out.tetrahedra.data();
  std::vector<U> start(static_cast<std::size_t>(n) + 1, 0);
  for (std::size_t r = 0; r < t; ++r) ++start[T[4 * r] + 1];
  for (Index v = 0; v < n; ++v) start[v + 1] += start[v];
  struct Rest {
    U b, c, d, row;
  };
  std::vector<Rest> rest(t);
  {
    std::vector<U> fill(start.begin(), start.end() - 1);
    for (std::size_t r = 0; r < t; ++r) {
      const Index* p = T + 4 * r;
      rest[fill[p[0]]++] = {U(p[1]), U(std::min(p[2], p[3])),
                            U(std::max(p[2], p[3])), U(r)};
    }
  }
  auto less = [](const Rest& x, const Rest& y) {
    if (x.b != y.b) return x.b < y.b;
    if (x.c != y.c) return x.c < y.c;
    return x.d < y.d;
  };
  for_each_index(parallel, std::size_t(n), [&](std::size_t v) {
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

  std::vector<Index> sorted(4 * t);
  for_each_index(parallel, t, [&](std::size_t r) {
    std::copy_n(T + 4 * std::size_t(order[r]), 4, sorted.data() + 4 * r);
  });
  out.tetrahedra.swap(sorted);
  const Index* N = out.neighbors.data();
  for_each_index(parallel, t, [&](std::size_t r) {
    const Index* q = N + 4 * std::size_t(order[r]);
    for (int k = 0; k < 4; ++k) sorted[4 * r + k] = q[k] < 0 ? Index(-1) : Index(rank[q[k]]);
  });
  out.neighbors.swap(sorted);
}

template <class DT, class... LockArgs>
Result build(const double* xyz, Index n, bool parallel, LockArgs... lock) {
  Result out;
  LEXFILTER_TIC;
  {
    auto make = MakePair{xyz};
    auto first = boost::make_transform_iterator(
        boost::counting_iterator<Index>(0), make);
    auto last = boost::make_transform_iterator(
        boost::counting_iterator<Index>(n), make);
    DT dt(lock...);
    dt.insert(first, last);
    LEXFILTER_TOC("insert");
    if (dt.dimension() < 3) {
      const int dim = dt.dimension();
      throw Degenerate(
          "points span only a " + std::to_string(dim) +
          "-dimensional affine subspace (" +
          (dim == 2 ? std::string("all coplanar")
                    : dim == 1 ? std::string("all collinear")
                               : std::string("all identical")) +
          "); a 3D Delaunay triangulation needs 4 affinely independent points");
    }
    out.vertex_of_point = resolve_duplicates(dt, xyz, n);
    LEXFILTER_TOC("duplicates");
    export_cells(dt, out);
    LEXFILTER_TOC("export");
  }  // the triangulation is freed here, before the sort
  LEXFILTER_TOC("free");
  canonical_order(out, n, parallel);
  LEXFILTER_TOC("canonical order");
  return out;
}

template <class T>
py::array_t<T> to_numpy(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<T>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t s = sizeof(T);
  for (std::size_t k = shape.size(); k-- > 0;) {
    strides[k] = s;
    s *= shape[k];
  }
  return py::array_t<T>(shape, strides, heap->data(), owner);
}

py::tuple delaunay_3d(
    py::array_t<double, py::array::c_style | py::array::forcecast> points,
    bool parallel) {
  if (points.ndim() != 2 || points.shape(1) != 3)
    throw py::value_error("`points` must have shape (n, 3), got " +
                          std::string(py::str(py::getattr(points, "shape"))));
  const Index n = points.shape(0);
  if (n < 4)
    throw py::value_error("a 3D Delaunay triangulation needs at least 4 points, got " +
                          std::to_string(n));
  if (n >= (Index(1) << 32))
    throw py::value_error("at most 2**32 - 1 points are supported, got " +
                          std::to_string(n));
  const double* xyz = points.data();

  Result res;
  std::string error;
  {
    py::gil_scoped_release nogil;
    try {
      double lo[3], hi[3];
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::numeric_limits<double>::infinity();
        hi[k] = -lo[k];
      }
      for (Index i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) {
          const double x = xyz[3 * i + k];
          if (!std::isfinite(x))
            throw Degenerate("`points` row " + std::to_string(i) +
                             " has a NaN or infinite coordinate");
          lo[k] = std::min(lo[k], x);
          hi[k] = std::max(hi[k], x);
        }
#ifdef CGAL_LINKED_WITH_TBB
      if (parallel) {
        // lock grid over the bounding box, 50^3 cells as in CGAL's examples
        double pad = 0;
        for (int k = 0; k < 3; ++k) pad = std::max(pad, hi[k] - lo[k]);
        pad = pad * 1e-3 + 1e-12;
        ParallelDelaunay::Lock_data_structure locks(
            CGAL::Bbox_3(lo[0] - pad, lo[1] - pad, lo[2] - pad, hi[0] + pad,
                         hi[1] + pad, hi[2] + pad),
            50);
        res = build<ParallelDelaunay>(xyz, n, true, &locks);
      } else
#endif
        res = build<SequentialDelaunay>(xyz, n, false);
    } catch (const Degenerate& e) {
      error = e.what();
    }
  }
  if (!error.empty()) throw py::value_error(error);

  const py::ssize_t t = py::ssize_t(res.tetrahedra.size() / 4);
  return py::make_tuple(to_numpy(std::move(res.tetrahedra), {t, 4}),
                        to_numpy(std::move(res.neighbors), {t, 4}),
                        to_numpy(std::move(res.vertex_of_point), {py::ssize_t(n)}));
}

}  // namespace

PYBIND11_MODULE(_cgal_delaunay, m) {
  m.doc() = "3D Delaunay triangulation on CGAL (lexfilter's fast backend).";
  m.def("delaunay_3d", &delaunay_3d, py::arg("points"), py::arg("parallel") = true,
        R"doc(3D Delaunay triangulation of (n, 3) float64 points.

Returns (tetrahedra (t, 4) int64, neighbors (t, 4) int64, vertex_of_point (n,)
int64) in scipy.spatial.Delaunay's conventions: neighbors[j, k] is opposite
vertex k of tetrahedron j, -1 across the hull. Rows are positively oriented
and in canonical order (sorted by sorted vertex tuple). The GIL is released
during the build. Raises ValueError for fewer than 4 points, non-finite
coordinates, or points spanning less than 3 dimensions. parallel=True uses
CGAL's Parallel_tag with TBB when the module was built with TBB (HAS_TBB),
else it is ignored.)doc");
#ifdef CGAL_LINKED_WITH_TBB
  m.attr("HAS_TBB") = true;
#else
  m.attr("HAS_TBB") = false;
#endif
  m.attr("CGAL_VERSION") = CGAL_VERSION_STR;
}
