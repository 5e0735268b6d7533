// The engine's open patch for Python (open.hpp): conversions only; the GIL
// is released while the engine runs (and taken back for `progress`).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <string>
#include <tuple>
#include <vector>

#include "bind.hpp"
#include "lexfilter/open.hpp"
#include "lexfilter/threads.hpp"
#include "numpy_util.hpp"

namespace py = pybind11;

namespace lexfilter_python {

py::dict topology_dict(const lexfilter::Topology& t);  // geometry.cpp

namespace {

std::vector<std::int64_t> index_vector(py::object value, const char* name) {
  if (value.is_none()) return {};
  auto a = CArray<std::int64_t>::ensure(value);
  if (!a) throw py::error_already_set();
  return {a.data(), a.data() + a.size()};
}

py::dict reconstruct_open(CArray<double> points, py::object boundary,
                          py::object boundary_vertices, py::object boundary_edges,
                          const std::string& complex, double radius, int threads,
                          py::object tetrahedra, py::object neighbors, bool keep_chain,
                          py::object progress, py::object order, bool keep_order) {
  require_shape(points, 3, "points");
  lexfilter::OpenInput input;
  input.points = points.data();
  input.n_points = static_cast<std::size_t>(points.shape(0));
  if (!boundary.is_none())
    for (py::handle line : boundary) input.boundary.push_back(index_vector(
        py::reinterpret_borrow<py::object>(line), "boundary"));
  input.boundary_vertices = index_vector(boundary_vertices, "boundary_vertices");
  input.boundary_edges = index_vector(boundary_edges, "boundary_edges");
  if (complex == "delaunay") {
    input.complex = lexfilter::OpenComplex::delaunay;
  } else if (complex == "cech") {
    input.complex = lexfilter::OpenComplex::cech;
  } else {
    throw py::value_error("`complex` must be 'delaunay' or 'cech'");
  }
  input.radius = radius;
  input.threads = threads;
  input.keep_chain = keep_chain;
  CArray<std::int32_t> tets, nbrs;
  if (!tetrahedra.is_none()) {
    std::tie(tets, nbrs) = tets_and_neighbors(tetrahedra, neighbors);
    input.tetrahedra = tets.data();
    input.neighbors = nbrs.data();
    input.n_tetrahedra = static_cast<std::size_t>(tets.shape(0));
  }
  CArray<std::uint32_t> given_order;
  if (!order.is_none()) {
    given_order = CArray<std::uint32_t>::ensure(order);
    if (!given_order) throw py::error_already_set();
    if (given_order.ndim() != 1) throw py::value_error("`order` must be one-dimensional");
    input.order = given_order.data();
    input.n_order = static_cast<std::size_t>(given_order.size());
  }
  input.keep_order = keep_order;
  // progress(stage, None) when a stage starts, progress(stage, seconds) when
  // it ends, as Reconstructor's callback
  using Clock = std::chrono::steady_clock;
  Clock::time_point started;
  lexfilter::Progress report;
  if (!progress.is_none())
    report = [&](const char* stage, double fraction) {
      py::gil_scoped_acquire gil;
      if (fraction <= 0.0) {
        started = Clock::now();
        progress(stage, py::none());
      } else {
        progress(stage, std::chrono::duration<double>(Clock::now() - started).count());
      }
      return true;
    };
  lexfilter::OpenResult r;
  {
    py::gil_scoped_release nogil;
    r = lexfilter::reconstruct_open(input, report);
  }
  py::dict d;
  const auto m = static_cast<py::ssize_t>(r.faces.size() / 3);
  d["faces"] = to_numpy(std::move(r.faces), {m, 3});
  const auto e = static_cast<py::ssize_t>(r.boundary_edges.size() / 2);
  d["boundary_edges"] = to_numpy(std::move(r.boundary_edges), {e, 2});
  py::list routed;
  for (auto& s : r.routed)
    routed.append(py::make_tuple(s.a, s.b, py::tuple(py::cast(s.path))));
  d["routed_segments"] = py::tuple(routed);
  d["points_used"] = r.points_used;
  d["points_dropped"] = r.points_dropped;
  const auto k = static_cast<py::ssize_t>(r.dropped_points.size());
  d["dropped_points"] = to_numpy(std::move(r.dropped_points), {k});
  d["centroid"] = to_numpy(std::vector<double>(r.centroid, r.centroid + 3), {3});
  d["n_tetrahedra"] = r.n_tetrahedra;
  d["n_triangles"] = r.n_triangles;
  d["filling_fallback"] = r.filling_fallback;
  d["topology"] = topology_dict(r.topology);
  d["message"] = r.message;
  const auto c = static_cast<py::ssize_t>(r.chain.size());
  d["chain"] = keep_chain ? py::object(to_numpy(std::move(r.chain), {c})) : py::object(py::none());
  const auto o = static_cast<py::ssize_t>(r.order.size());
  d["order"] = keep_order ? py::object(to_numpy(std::move(r.order), {o})) : py::object(py::none());
  py::dict timings;
  for (const auto& [name, seconds] : r.timings) timings[py::str(name)] = seconds;
  d["timings"] = timings;
  return d;
}

py::list order_boundary_vertices(CArray<double> points, py::object vertices) {
  require_shape(points, 3, "points");
  const std::vector<std::int64_t> v = index_vector(vertices, "boundary_vertices");
  std::vector<std::vector<std::int64_t>> loops;
  {
    py::gil_scoped_release nogil;
    loops = lexfilter::order_boundary_vertices(points.data(), std::size_t(points.shape(0)),
                                               v.data(), v.size());
  }
  py::list out;
  for (auto& loop : loops) {
    const auto k = static_cast<py::ssize_t>(loop.size());
    out.append(to_numpy(std::move(loop), {k}));
  }
  return out;
}

py::array_t<std::int32_t> orient_open_patch(py::object faces, py::object directed,
                                            std::size_t n, py::object vertex_rank, int threads) {
  auto f = CArray<std::int32_t>::ensure(faces);
  auto d = CArray<std::int64_t>::ensure(directed);
  if (!f || !d) throw py::error_already_set();
  require_shape(f, 3, "faces");
  require_shape(d, 2, "directed");
  CArray<std::int32_t> rank;  // checked one to one: it numbers the edge buckets
  if (!vertex_rank.is_none()) {
    rank = CArray<std::int32_t>::ensure(vertex_rank);
    if (!rank) throw py::error_already_set();
    if (rank.ndim() != 1 || std::size_t(rank.shape(0)) != n)
      throw py::value_error("`vertex_rank` must have shape (n,)");
    std::vector<std::uint8_t> seen(n, 0);
    for (py::ssize_t i = 0; i < rank.size(); ++i) {
      const std::int32_t x = rank.data()[i];
      if (x < 0 || std::size_t(x) >= n || seen[std::size_t(x)]++)
        throw py::value_error("`vertex_rank` is not a permutation of 0 .. n-1");
    }
  }
  std::vector<std::int32_t> out(f.data(), f.data() + f.size());
  for (std::int32_t v : out)
    if (v < 0 || std::size_t(v) >= n) throw py::value_error("`faces` index out of range");
  for (py::ssize_t i = 0; i < d.size(); ++i)
    if (d.data()[i] < 0 || std::size_t(d.data()[i]) >= n)
      throw py::value_error("`directed` index out of range");
  const auto m = static_cast<std::size_t>(f.shape(0));
  {
    py::gil_scoped_release nogil;
    lexfilter::orient_open_patch(out.data(), m, d.data(), std::size_t(d.shape(0)), n, nullptr,
                                 lexfilter::stage_threads(threads, m),
                                 vertex_rank.is_none() ? nullptr : rank.data());
  }
  return to_numpy(std::move(out), {py::ssize_t(m), 3});
}

}  // namespace

void bind_open(py::module_& m) {
  m.def("reconstruct_open", &reconstruct_open, py::arg("points"),
        py::arg("boundary") = py::none(), py::arg("boundary_vertices") = py::none(),
        py::arg("boundary_edges") = py::none(), py::arg("complex") = "delaunay",
        py::arg("radius") = 0.0, py::arg("threads") = 0, py::arg("tetrahedra") = py::none(),
        py::arg("neighbors") = py::none(), py::arg("keep_chain") = false,
        py::arg("progress") = py::none(), py::arg("order") = py::none(),
        py::arg("keep_order") = false,
        R"doc(The engine's open patch (engine/include/lexfilter/open.hpp).

`boundary`: a list of closed polylines (int64 arrays); `boundary_vertices`
(k,) int64; `boundary_edges` (r, 2) int64 -- exactly one. `tetrahedra`,
`neighbors`: (t, 4) int32 in the input numbering, a triangulation computed
elsewhere (else CGAL here). Returns a dict: faces (m, 3) int32 (oriented,
in the triangle order), boundary_edges (r, 2) int64, routed_segments,
points_used, points_dropped, dropped_points, centroid (3,) float64 (the
mean of the rows, subtracted before triangulating), n_tetrahedra, n_triangles,
filling_fallback, topology (dict), message, chain (with keep_chain: (f,)
uint8 over the dual graph's triangles), order (with keep_order: the triangle
order as (f,) uint32 face codes, to give back as `order` with the same
points and `tetrahedra`), timings.)doc");
  m.def("order_boundary_vertices", &order_boundary_vertices, py::arg("points"),
        py::arg("vertices"),
        "Closed polylines (int64, first vertex repeated) through an unordered vertex set.");
  m.def("orient_open_patch", &orient_open_patch, py::arg("faces"), py::arg("directed"),
        py::arg("n"), py::arg("vertex_rank") = py::none(), py::arg("threads") = 1,
        "Faces (rows ascending) oriented along the directed boundary edges; vertex_rank "
        "(a permutation of the n vertices) and threads change how, not the result.");
}

}  // namespace lexfilter_python
