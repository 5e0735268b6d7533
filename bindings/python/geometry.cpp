// Geometry of the engine for Python: Delaunay, triangle order, dual graph,
// the closed pipeline. Conversions only; the GIL is released while the
// engine runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "bind.hpp"
#include "lexfilter/closed.hpp"
#include "lexfilter/delaunay.hpp"
#include "lexfilter/dual.hpp"
#include "lexfilter/locate.hpp"
#include "lexfilter/order.hpp"
#include "lexfilter/orientation.hpp"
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

// (rows, 3) int32 triangles with every index below n
CArray<std::int32_t> checked_triangles(py::object triangles, std::size_t n, py::ssize_t width,
                                       const char* name) {
  auto tri = CArray<std::int32_t>::ensure(triangles);
  if (!tri) throw py::error_already_set();
  require_shape(tri, width, name);
  const std::int32_t* p = tri.data();
  for (py::ssize_t i = 0; i < tri.size(); ++i)
    if (p[i] < 0 || std::size_t(p[i]) >= n)
      throw py::value_error(std::string("`") + name + "` has vertex " + std::to_string(p[i]) +
                            " outside [0, " + std::to_string(n) + ")");
  return tri;
}

py::tuple triangle_radii(CArray<double> points, py::object triangles, int threads) {
  require_shape(points, 3, "points");
  auto tri = checked_triangles(triangles, std::size_t(points.shape(0)), 3, "triangles");
  const auto m = static_cast<std::size_t>(tri.shape(0));
  std::vector<double> rb(m), rc(m);
  {
    py::gil_scoped_release nogil;
    lexfilter::triangle_radii(points.data(), tri.data(), m, rb.data(), rc.data(),
                              lexfilter::stage_threads(threads, m));
  }
  return py::make_tuple(to_numpy(std::move(rb), {py::ssize_t(m)}),
                        to_numpy(std::move(rc), {py::ssize_t(m)}));
}

py::array_t<std::int32_t> triangle_order(CArray<double> points, py::object triangles,
                                         int threads) {
  require_shape(points, 3, "points");
  auto tri = checked_triangles(triangles, std::size_t(points.shape(0)), 3, "triangles");
  const auto m = static_cast<std::size_t>(tri.shape(0));
  std::vector<std::int32_t> order;
  {
    py::gil_scoped_release nogil;
    order = lexfilter::triangle_order(points.data(), tri.data(), m,
                                      lexfilter::stage_threads(threads, m));
  }
  return to_numpy(std::move(order), {py::ssize_t(m)});
}

py::tuple tetrahedron_radii(CArray<double> points, py::object tetrahedra) {
  require_shape(points, 3, "points");
  auto tets = checked_triangles(tetrahedra, std::size_t(points.shape(0)), 4, "tetrahedra");
  const auto m = static_cast<std::size_t>(tets.shape(0));
  std::vector<double> rb(m), rc(m);
  {
    py::gil_scoped_release nogil;
    lexfilter::tetrahedron_radii(points.data(), tets.data(), m, rb.data(), rc.data());
  }
  return py::make_tuple(to_numpy(std::move(rb), {py::ssize_t(m)}),
                        to_numpy(std::move(rc), {py::ssize_t(m)}));
}

py::array_t<std::int8_t> propagate_orientation(py::object tetrahedra, py::object neighbors,
                                               std::size_t start, int start_sign) {
  auto [tets, nbrs] = tets_and_neighbors(tetrahedra, neighbors);
  const auto t = static_cast<std::size_t>(tets.shape(0));
  if (t && start >= t) throw py::value_error("`start` is not a row of `tetrahedra`");
  std::vector<std::int8_t> sign;
  {
    py::gil_scoped_release nogil;
    sign = lexfilter::propagate_orientation(tets.data(), nbrs.data(), t, start,
                                            std::int8_t(start_sign < 0 ? -1 : 1));
  }
  return to_numpy(std::move(sign), {py::ssize_t(t)});
}

// the (t,) signs of (t, 4) tetrahedra
CArray<std::int8_t> checked_signs(py::object signs, py::ssize_t t) {
  auto s = CArray<std::int8_t>::ensure(signs);
  if (!s) throw py::error_already_set();
  if (s.ndim() != 1 || s.shape(0) != t)
    throw py::value_error("`signs` must have shape (t,) for (t, 4) tetrahedra");
  return s;
}

py::array_t<std::int32_t> outward_faces(py::object tetrahedra, py::object signs,
                                        py::object tet_index, py::object opposite_vertex) {
  auto tets = CArray<std::int32_t>::ensure(tetrahedra);
  auto ti = CArray<std::int32_t>::ensure(tet_index);
  auto ov = CArray<std::int32_t>::ensure(opposite_vertex);
  if (!tets || !ti || !ov) throw py::error_already_set();
  require_shape(tets, 4, "tetrahedra");
  auto s = checked_signs(signs, tets.shape(0));
  if (ti.ndim() != 1 || ov.ndim() != 1 || ti.shape(0) != ov.shape(0))
    throw py::value_error("`tet_index` and `opposite_vertex` must have the same shape (m,)");
  const auto m = static_cast<std::size_t>(ti.shape(0));
  for (std::size_t i = 0; i < m; ++i)
    if (ti.data()[i] < 0 || ti.data()[i] >= tets.shape(0))
      throw py::value_error("`tet_index` has a row outside `tetrahedra`");
  std::vector<std::int32_t> out(3 * m);
  {
    py::gil_scoped_release nogil;
    lexfilter::outward_faces(tets.data(), s.data(), ti.data(), ov.data(), m, out.data());
  }
  return to_numpy(std::move(out), {py::ssize_t(m), 3});
}

py::array_t<bool> sorted_faces_outward(py::object tetrahedra, py::object signs,
                                       py::object dual_edges, py::object opposite,
                                       py::object triangles, int threads) {
  auto tets = CArray<std::int32_t>::ensure(tetrahedra);
  auto edges = CArray<std::int32_t>::ensure(dual_edges);
  auto opp = CArray<std::int32_t>::ensure(opposite);
  auto tri = CArray<std::int32_t>::ensure(triangles);
  if (!tets || !edges || !opp || !tri) throw py::error_already_set();
  require_shape(tets, 4, "tetrahedra");
  auto s = checked_signs(signs, tets.shape(0));
  require_shape(edges, 2, "dual_edges");
  require_shape(opp, 2, "opposite");
  require_shape(tri, 3, "triangles");
  const auto f = static_cast<std::size_t>(edges.shape(0));
  if (opp.shape(0) != edges.shape(0) || tri.shape(0) != edges.shape(0))
    throw py::value_error("`dual_edges`, `opposite` and `triangles` must have the same rows");
  std::vector<std::uint8_t> out(f);
  {
    py::gil_scoped_release nogil;
    lexfilter::sorted_faces_outward(tets.data(), s.data(), edges.data(), opp.data(), tri.data(),
                                    f, out.data(), lexfilter::stage_threads(threads, f));
  }
  py::array_t<bool> result{py::ssize_t(f)};
  std::copy(out.begin(), out.end(), result.mutable_data());
  return result;
}

py::array_t<std::int64_t> walk_locate(CArray<double> points, py::object tetrahedra,
                                      py::object neighbors, CArray<double> queries,
                                      py::object starts, std::int64_t max_steps) {
  require_shape(points, 3, "points");
  require_shape(queries, 3, "queries");
  auto [tets, nbrs] = tets_and_neighbors(tetrahedra, neighbors);
  auto st = CArray<std::int32_t>::ensure(starts);
  if (!st) throw py::error_already_set();
  const auto nq = static_cast<std::size_t>(queries.shape(0));
  if (st.ndim() != 1 || std::size_t(st.shape(0)) != nq)
    throw py::value_error("`starts` must have one tetrahedron per query");
  for (std::size_t i = 0; i < nq; ++i)
    if (st.data()[i] < 0 || st.data()[i] >= tets.shape(0))
      throw py::value_error("`starts` has a row outside `tetrahedra`");
  std::vector<std::int64_t> out(nq);
  {
    py::gil_scoped_release nogil;
    lexfilter::walk_locate(points.data(), tets.data(), nbrs.data(), queries.data(), st.data(),
                           nq, max_steps, out.data());
  }
  return to_numpy(std::move(out), {py::ssize_t(nq)});
}

py::tuple dual_graph(py::object tetrahedra, py::object neighbors, int threads) {
  auto [tets, nbrs] = tets_and_neighbors(tetrahedra, neighbors);
  const auto t = static_cast<std::size_t>(tets.shape(0));
  lexfilter::DualGraph g;
  {
    py::gil_scoped_release nogil;
    g = lexfilter::dual_graph(tets.data(), nbrs.data(), t, lexfilter::stage_threads(threads, t));
  }
  const auto f = static_cast<py::ssize_t>(g.n_triangles());
  return py::make_tuple(to_numpy(std::move(g.triangles), {f, 3}),
                        to_numpy(std::move(g.dual_edges), {f, 2}),
                        to_numpy(std::move(g.opposite), {f, 2}), g.n_tets);
}

// The arrays of face_order and heaviest_faces for the tests, checked.
struct OrderInput {
  CArray<std::int32_t> tets, nbrs, ids;
  std::size_t t = 0;
  const lexfilter::Index* id_data = nullptr;
};

OrderInput checked_order_input(CArray<double>& points, py::object tetrahedra,
                               py::object neighbors, py::object ids) {
  require_shape(points, 3, "points");
  OrderInput in;
  in.tets = checked_triangles(tetrahedra, std::size_t(points.shape(0)), 4, "tetrahedra");
  in.nbrs = CArray<std::int32_t>::ensure(neighbors);
  if (!in.nbrs) throw py::error_already_set();
  require_shape(in.nbrs, 4, "neighbors");
  in.t = static_cast<std::size_t>(in.tets.shape(0));
  if (std::size_t(in.nbrs.shape(0)) != in.t)
    throw py::value_error("`tetrahedra` and `neighbors` must have the same number of rows");
  for (py::ssize_t i = 0; i < in.nbrs.size(); ++i)
    if (in.nbrs.data()[i] < -1 || in.nbrs.data()[i] >= std::int32_t(in.t))
      throw py::value_error("`neighbors` has an index out of range [-1, t)");
  // ids: the vertex numbers the tie rule sees (a permutation of 0 .. n-1)
  if (!ids.is_none()) {
    in.ids = CArray<std::int32_t>::ensure(ids);
    if (!in.ids) throw py::error_already_set();
    const auto n = std::size_t(points.shape(0));
    if (in.ids.ndim() != 1 || std::size_t(in.ids.shape(0)) != n)
      throw py::value_error("`ids` must have one entry per point");
    std::vector<char> seen(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t v = in.ids.data()[i];
      if (v < 0 || std::size_t(v) >= n || seen[std::size_t(v)]++)
        throw py::value_error("`ids` must be a permutation of 0 .. n-1");
    }
    in.id_data = in.ids.data();
  }
  return in;
}

// face_order (order.hpp) for the tests: the face codes of the closed
// pipeline, smallest first, to compare with triangle_order on dual_graph;
// with part, those between different parts only
py::array_t<std::int64_t> face_order_for_test(CArray<double> points, py::object tetrahedra,
                                              py::object neighbors, int threads,
                                              py::object ids, py::object part) {
  const OrderInput in = checked_order_input(points, tetrahedra, neighbors, ids);
  CArray<std::int32_t> part_array;
  if (!part.is_none()) {
    part_array = CArray<std::int32_t>::ensure(part);
    if (!part_array) throw py::error_already_set();
    if (part_array.ndim() != 1 || std::size_t(part_array.shape(0)) != in.t + 1)
      throw py::value_error("`part` must have one entry per tetrahedron and one for the outside");
  }
  std::vector<lexfilter::FaceCode> codes;
  {
    py::gil_scoped_release nogil;
    codes = lexfilter::face_order(points.data(), in.tets.data(), in.nbrs.data(), in.t, threads,
                                  in.id_data, part.is_none() ? nullptr : part_array.data());
  }
  std::vector<std::int64_t> out(codes.begin(), codes.end());
  return to_numpy(std::move(out), {py::ssize_t(out.size())});
}

// heaviest_faces (order.hpp) for the tests
py::array_t<std::int8_t> heaviest_faces_for_test(CArray<double> points, py::object tetrahedra,
                                                  py::object neighbors, int threads,
                                                  py::object ids) {
  const OrderInput in = checked_order_input(points, tetrahedra, neighbors, ids);
  std::vector<std::int8_t> up;
  {
    py::gil_scoped_release nogil;
    up = lexfilter::heaviest_faces(points.data(), in.tets.data(), in.t, threads, in.id_data);
  }
  return to_numpy(std::move(up), {py::ssize_t(in.t)});
}
}  // namespace

py::dict topology_dict(const lexfilter::Topology& t) {
  py::dict d;
  d["n_faces"] = t.n_faces;
  d["n_edges"] = t.n_edges;
  d["n_vertices"] = t.n_vertices;
  d["boundary_edges"] = t.boundary_edges;
  d["nonmanifold_edges"] = t.non_manifold_edges;
  d["nonmanifold_vertices"] = t.non_manifold_vertices;
  d["components"] = t.connected_components;
  d["euler_characteristic"] = t.euler_characteristic;
  d["boundary_loops"] = t.boundary_loops;
  d["watertight"] = t.watertight;
  d["manifold"] = t.two_manifold;
  d["oriented"] = t.oriented;
  d["genus"] = t.genus < 0 ? py::object(py::none()) : py::object(py::int_(t.genus));
  return d;
}

namespace {

py::dict surface_topology(py::object faces, int threads) {
  auto f = CArray<std::int32_t>::ensure(faces);
  if (!f) throw py::error_already_set();
  require_shape(f, 3, "faces");
  for (py::ssize_t i = 0; i < f.size(); ++i)
    if (f.data()[i] < 0) throw py::value_error("`faces` has a negative vertex index");
  lexfilter::Topology t;
  {
    py::gil_scoped_release nogil;
    t = lexfilter::surface_topology(f.data(), std::size_t(f.shape(0)), threads);
  }
  return topology_dict(t);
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
  m.def("triangle_radii", &triangle_radii, py::arg("points"), py::arg("triangles"),
        py::arg("threads") = 1,
        "R_B and R_C (float64) of (m, 3) triangles, the arithmetic of lexfilter's _order.");
  m.def("triangle_order", &triangle_order, py::arg("points"), py::arg("triangles"),
        py::arg("threads") = 1,
        "Indices (int32) of the triangles, smallest first: (R_B asc, R_C desc, sorted triple).");
  m.def("tetrahedron_radii", &tetrahedron_radii, py::arg("points"), py::arg("tetrahedra"),
        "R_B and R_C (float64) of (m, 4) tetrahedra, the arithmetic of lexfilter's _order.");
  m.def("propagate_orientation", &propagate_orientation, py::arg("tetrahedra"),
        py::arg("neighbors"), py::arg("start"), py::arg("start_sign"),
        "(t,) int8 signs: start's orientation carried across shared faces (0: not reached).");
  m.def("outward_faces", &outward_faces, py::arg("tetrahedra"), py::arg("signs"),
        py::arg("tet_index"), py::arg("opposite_vertex"),
        "(m, 3) int32 faces pointing out of the given tetrahedra, smallest vertex first.");
  m.def("sorted_faces_outward", &sorted_faces_outward, py::arg("tetrahedra"), py::arg("signs"),
        py::arg("dual_edges"), py::arg("opposite"), py::arg("triangles"), py::arg("threads") = 1,
        "(f,) bool: does each sorted triangle face out of its first tetrahedron?");
  m.def("walk_locate", &walk_locate, py::arg("points"), py::arg("tetrahedra"),
        py::arg("neighbors"), py::arg("queries"), py::arg("starts"), py::arg("max_steps"),
        "(q,) int64 tetrahedron reached by a walk from each start (-1 outside, -2 gave up).");
  m.def("_face_order_for_test", &face_order_for_test, py::arg("points"),
        py::arg("tetrahedra"), py::arg("neighbors"), py::arg("threads") = 1,
        py::arg("ids") = py::none(), py::arg("part") = py::none(),
        "face_order (engine/include/lexfilter/order.hpp): face codes 4 i + k, smallest first; "
        "ids: the vertex numbers the tie rule sees (None: the vertices); part ((t + 1,) int32): "
        "only the faces between different parts.");
  m.def("_heaviest_faces_for_test", &heaviest_faces_for_test, py::arg("points"),
        py::arg("tetrahedra"), py::arg("neighbors"), py::arg("threads") = 1,
        py::arg("ids") = py::none(),
        "heaviest_faces (order.hpp): per tetrahedron its largest face k (opposite vertex k; "
        "-1: its largest faces tie in R_B and R_C).");
  m.def("dual_graph", &dual_graph, py::arg("tetrahedra"), py::arg("neighbors"),
        py::arg("threads") = 1,
        "(triangles, dual_edges, opposite, n_tets) of the tetrahedralisation plus infinity.");
  m.def("surface_topology", &surface_topology, py::arg("faces"), py::arg("threads") = 0,
        "Topology measures of a triangle mesh (the fields of SurfaceTopology); the same for "
        "every thread count (0 = default).");
  m.def("stage_threads", &lexfilter::stage_threads, py::arg("requested"), py::arg("work"),
        "Threads the engine uses for `work` items when `requested` (0 = default).");
  m.attr("HAS_TBB") = lexfilter::has_tbb();
  m.attr("CGAL_VERSION") = lexfilter::cgal_version();
}

}  // namespace lexfilter_python
