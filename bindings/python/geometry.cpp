// Geometry of the engine for Python: Delaunay, triangle order, dual graph,
// the closed pipeline. Conversions only; the GIL is released while the
// engine runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "bind.hpp"
#include "lexfilter/delaunay.hpp"
#include "lexfilter/threads.hpp"
#include "numpy_util.hpp"

namespace py = pybind11;

namespace lexfilter_python {

namespace {

py::tuple delaunay_3d(CArray<double> points, int threads, py::object queries) {
  require_shape(points, 3, "points");
  CArray<double> q;
  lexfilter::DelaunayOptions options;
  options.threads = threads;
  if (!queries.is_none()) {
    q = CArray<double>::ensure(queries);
    if (!q) throw py::error_already_set();
    require_shape(q, 3, "queries");
    options.queries = q.data();
    options.n_queries = static_cast<std::size_t>(q.shape(0));
  }
  const auto n = static_cast<std::size_t>(points.shape(0));
  lexfilter::Tetrahedralization tt;
  {
    py::gil_scoped_release nogil;
    tt = lexfilter::delaunay_3d(points.data(), n, options);
  }
  const auto t = static_cast<py::ssize_t>(tt.n_tetrahedra());
  const int used = tt.threads_used;
  return py::make_tuple(to_numpy(std::move(tt.tetrahedra), {t, 4}),
                        to_numpy(std::move(tt.neighbors), {t, 4}),
                        to_numpy(std::move(tt.vertex_of_point), {py::ssize_t(n)}),
                        to_numpy(std::move(tt.located), {py::ssize_t(options.n_queries)}), used);
}

}  // namespace

void bind_geometry(py::module_& m) {
  m.def("delaunay_3d", &delaunay_3d, py::arg("points"), py::arg("threads") = 0,
        py::arg("queries") = py::none(),
        R"doc(3D Delaunay triangulation of (n, 3) float64 points on CGAL.

Returns (tetrahedra (t, 4) int32, neighbors (t, 4) int32, vertex_of_point
(n,) int32, located (q,) int32, threads_used): scipy.spatial.Delaunay's
conventions, rows positively oriented and in canonical order (sorted by
sorted vertex tuple), the same for any thread count. `located` is the
tetrahedron containing each query point (-1 beyond the hull). threads=0:
the engine's default (LEXFILTER_THREADS, else parallel only for large
inputs on idle cores).)doc");
  m.def("stage_threads", &lexfilter::stage_threads, py::arg("requested"), py::arg("work"),
        "Threads the engine uses for `work` items when `requested` (0 = default).");
  m.attr("HAS_TBB") = lexfilter::has_tbb();
  m.attr("CGAL_VERSION") = lexfilter::cgal_version();
}

}  // namespace lexfilter_python
