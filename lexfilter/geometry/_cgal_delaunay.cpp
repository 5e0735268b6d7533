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
#include <tbb/parallel_sort.h>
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

// Sort rows by their sorted vertex tuple and renumber the neighbours.
void canonical_order(Result& out, Index n, bool parallel) {
  const std::size_t t = out.tetrahedra.size() / 4;
  struct Key {
    std::uint64_t hi, lo;  // sorted tuple, 32 bits per label
    Index row;
  };
  std::vector<Key> keys(t);
  const Index* tet = out.tetrahedra.data();
  for (std::size_t r = 0; r < t; ++r, tet += 4) {
    // rows are (a, b, c, d) or (a, b, d, c) with a < b < c < d
    std::uint64_t c = std::uint64_t(std::min(tet[2], tet[3]));
    std::uint64_t d = std::uint64_t(std::max(tet[2], tet[3]));
    keys[r] = {(std::uint64_t(tet[0]) << 32) | std::uint64_t(tet[1]),
               (c << 32) | d, Index(r)};
  }
  (void)n;
  auto less = [](const Key& a, const Key& b) {
    return a.hi != b.hi ? a.hi < b.hi : a.lo < b.lo;
  };
#ifdef CGAL_LINKED_WITH_TBB
  if (parallel)
    tbb::parallel_sort(keys.begin(), keys.end(), less);
  else
#endif
    std::sort(keys.begin(), keys.end(), less);
  (void)parallel;

  std::vector<Index> order(t), rank(t);
  for (std::size_t r = 0; r < t; ++r) {
    order[r] = keys[r].row;
    rank[keys[r].row] = Index(r);
  }
  std::vector<Key>().swap(keys);
  for (Index& v : out.neighbors)
    if (v >= 0) v = rank[v];
  std::vector<Index>().swap(rank);
  // new row r = old row order[r], permuted in place along the cycles
  Index* T = out.tetrahedra.data();
  Index* N = out.neighbors.data();
  for (std::size_t i = 0; i < t; ++i) {
    if (order[i] == Index(i)) continue;
    Index tmp_t[4], tmp_n[4];
    std::copy(T + 4 * i, T + 4 * i + 4, tmp_t);
    std::copy(N + 4 * i, N + 4 * i + 4, tmp_n);
    std::size_t j = i;
    for (;;) {
      std::size_t k = std::size_t(order[j]);
      order[j] = Index(j);
      if (k == i) {
        std::copy(tmp_t, tmp_t + 4, T + 4 * j);
        std::copy(tmp_n, tmp_n + 4, N + 4 * j);
        break;
      }
      std::copy(T + 4 * k, T + 4 * k + 4, T + 4 * j);
      std::copy(N + 4 * k, N + 4 * k + 4, N + 4 * j);
      j = k;
    }
  }
}

template <class DT, class... LockArgs>
Result build(const double* xyz, Index n, bool parallel, LockArgs... lock) {
  Result out;
  {
    auto make = MakePair{xyz};
    auto first = boost::make_transform_iterator(
        boost::counting_iterator<Index>(0), make);
    auto last = boost::make_transform_iterator(
        boost::counting_iterator<Index>(n), make);
    DT dt(lock...);
    dt.insert(first, last);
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
    export_cells(dt, out);
  }  // the triangulation is freed here, before the sort
  canonical_order(out, n, parallel);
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
