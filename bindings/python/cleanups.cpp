// The topology measures and the clean-ups (make_manifold,
// insert_skipped_points) for Python. Conversions only; the GIL is released
// while the engine runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>
#include <vector>

#include "bind.hpp"
#include "cleanup_reports.hpp"
#include "lexfilter/cleanups.hpp"
#include "lexfilter/errors.hpp"
#include "lexfilter/topology.hpp"
#include "numpy_util.hpp"

namespace py = pybind11;

namespace lexfilter_python {

namespace {

using lexfilter::Index;

// (m, 3) int64 faces of any integer dtype or nested list
CArray<std::int64_t> faces_array(py::object faces) {
  auto f = CArray<std::int64_t>::ensure(faces);
  if (!f) throw py::error_already_set();
  if (f.size() == 0) return CArray<std::int64_t>(std::vector<py::ssize_t>{0, 3});
  if (f.ndim() != 2 || f.shape(1) != 3) f = f.reshape({py::ssize_t(-1), py::ssize_t(3)});
  return f;
}

template <class T>
py::array_t<T> vector_to_numpy(std::vector<T>&& v) {
  const auto k = static_cast<py::ssize_t>(v.size());
  return to_numpy(std::move(v), {k});
}

py::dict surface_analysis(py::object faces, bool components, int threads) {
  auto f = faces_array(faces);
  const auto m = static_cast<std::size_t>(f.shape(0));
  lexfilter::SurfaceAnalysis a;
  {
    py::gil_scoped_release nogil;
    a = lexfilter::analyse_surface(f.data(), m, components, threads);
  }
  // fans and on_nm over every vertex number 0 .. n - 1
  std::vector<std::int64_t> fans;
  std::vector<std::uint8_t> on_nm;
  if (a.vertices.empty()) {
    fans = std::move(a.fans);
    on_nm = std::move(a.on_nm);
  } else {
    fans.assign(std::size_t(a.n), 0);
    on_nm.assign(std::size_t(a.n), 0);
    for (std::size_t i = 0; i < a.vertices.size(); ++i) {
      fans[a.vertices[i]] = a.fans[i];
      on_nm[a.vertices[i]] = a.on_nm[i];
    }
  }
  py::dict d;
  d["n"] = a.n;
  d["n_edges"] = a.n_edges;
  d["boundary"] = a.boundary;
  d["n_used"] = a.n_used;
  d["oriented"] = a.oriented;
  d["nm_keys"] = vector_to_numpy(std::move(a.nm_keys));
  d["fans"] = vector_to_numpy(std::move(fans));
  d["on_nm"] = vector_to_numpy(std::move(on_nm)).attr("astype")("bool");
  d["edge_face"] = vector_to_numpy(std::move(a.edge_face));
  const bool with = components || a.components >= 0;
  d["face_root"] = with ? py::object(vector_to_numpy(std::move(a.face_root))) : py::none();
  d["components"] = with ? py::object(py::int_(a.components)) : py::none();
  d["loops"] = with ? py::object(py::int_(a.loops)) : py::none();
  return d;
}

py::tuple surface_counts(py::object faces, int threads) {
  auto f = faces_array(faces);
  lexfilter::Topology t;
  {
    py::gil_scoped_release nogil;
    t = lexfilter::surface_topology(f.data(), std::size_t(f.shape(0)), threads);
  }
  return py::make_tuple(t.n_faces, t.n_edges, t.n_vertices, t.boundary_edges,
                        t.non_manifold_edges, t.non_manifold_vertices, t.connected_components,
                        t.euler_characteristic, t.boundary_loops, t.watertight, t.two_manifold,
                        t.oriented, t.genus < 0 ? py::object(py::none()) : py::int_(t.genus));
}

py::tuple pinches(py::object faces, int threads) {
  auto f = faces_array(faces);
  lexfilter::Pinches p;
  {
    py::gil_scoped_release nogil;
    p = lexfilter::pinches(f.data(), std::size_t(f.shape(0)), threads);
  }
  const auto k = static_cast<py::ssize_t>(p.edges.size() / 2);
  return py::make_tuple(to_numpy(std::move(p.edges), {k, 2}),
                        vector_to_numpy(std::move(p.vertices)));
}

// int32 (rows, width) array (copied from int64), named in errors
CArray<Index> index_array(py::object a, py::ssize_t width, const char* name) {
  auto x = CArray<Index>::ensure(a);
  if (!x) throw py::error_already_set();
  if (width > 0) require_shape(x, width, name);
  return x;
}

struct Mesh {
  CArray<Index> tets, nbrs, triangles, dual_edges;
  lexfilter::TetMesh view;
};

Mesh mesh_of(py::object tetrahedra, py::object neighbors, py::object triangles,
             py::object dual_edges, std::size_t n_vertices) {
  Mesh m{index_array(tetrahedra, 4, "tetrahedra"),
         neighbors.is_none() ? CArray<Index>() : index_array(neighbors, 4, "neighbors"),
         index_array(triangles, 3, "triangles"), index_array(dual_edges, 2, "dual_edges"), {}};
  const auto t = static_cast<std::size_t>(m.tets.shape(0));
  if (m.triangles.shape(0) != m.dual_edges.shape(0))
    throw py::value_error("`triangles` and `dual_edges` must have the same number of rows");
  if (!neighbors.is_none() && m.nbrs.shape(0) != m.tets.shape(0))
    throw py::value_error("`tetrahedra` and `neighbors` must have the same number of rows");
  for (py::ssize_t i = 0; i < m.tets.size(); ++i)
    if (m.tets.data()[i] < 0 || std::size_t(m.tets.data()[i]) >= n_vertices)
      throw py::value_error("`tetrahedra` has a vertex outside [0, n_vertices)");
  for (py::ssize_t i = 0; i < m.dual_edges.size(); ++i)
    if (m.dual_edges.data()[i] < 0 || std::size_t(m.dual_edges.data()[i]) > t)
      throw py::value_error("`dual_edges` has a dual vertex outside [0, t]");
  m.view.tetrahedra = m.tets.data();
  m.view.neighbors = neighbors.is_none() ? nullptr : m.nbrs.data();
  m.view.n_tets = t;
  m.view.n_vertices = n_vertices;
  m.view.triangles = m.triangles.data();
  m.view.dual_edges = m.dual_edges.data();
  m.view.n_triangles = static_cast<std::size_t>(m.triangles.shape(0));
  return m;
}

std::vector<std::int32_t> label_vector(py::object labels, std::size_t t) {
  auto l = CArray<std::int32_t>::ensure(labels);
  if (!l) throw py::error_already_set();
  if (l.ndim() != 1 || std::size_t(l.shape(0)) != t + 1)
    throw py::value_error("`labels` must have shape (t + 1,)");
  return {l.data(), l.data() + l.size()};
}

py::array_t<std::int64_t> labels_out(const std::vector<std::int32_t>& lab) {
  std::vector<std::int64_t> out(lab.begin(), lab.end());
  return vector_to_numpy(std::move(out));
}

py::tuple make_manifold_labels(py::object tetrahedra, py::object triangles, py::object dual_edges,
                               std::size_t n_vertices, py::object labels, int max_rounds) {
  Mesh m = mesh_of(tetrahedra, py::none(), triangles, dual_edges, n_vertices);
  std::vector<std::int32_t> lab = label_vector(labels, m.view.n_tets);
  lexfilter::ManifoldReport r;
  {
    py::gil_scoped_release nogil;
    const auto around = lexfilter::vertex_tetrahedra(m.view.tetrahedra, m.view.n_tets, n_vertices);
    r = lexfilter::make_manifold_labels(m.view, around, lab, max_rounds);
  }
  return py::make_tuple(labels_out(lab), manifold_report_dict(r));
}

py::tuple make_manifold_chain(py::object tetrahedra, py::object neighbors, py::object triangles,
                              py::object dual_edges, std::size_t n_vertices, py::object mask,
                              int max_rounds) {
  Mesh m = mesh_of(tetrahedra, neighbors, triangles, dual_edges, n_vertices);
  auto in = CArray<bool>::ensure(mask);
  if (!in) throw py::error_already_set();
  if (in.ndim() != 1 || std::size_t(in.shape(0)) != m.view.n_triangles)
    throw py::value_error("`mask` must have one entry per triangle");
  std::vector<std::uint8_t> cur(in.data(), in.data() + in.size());
  lexfilter::ChainReport r;
  {
    py::gil_scoped_release nogil;
    const auto around = lexfilter::vertex_tetrahedra(m.view.tetrahedra, m.view.n_tets, n_vertices);
    r = lexfilter::make_manifold_chain(m.view, around, cur, max_rounds);
  }
  py::dict report;
  report["rounds"] = r.rounds;
  report["tetrahedra_toggled"] = r.tetrahedra_toggled;
  report["nonmanifold_edges_before"] = r.nonmanifold_edges_before;
  report["nonmanifold_edges_after"] = r.nonmanifold_edges_after;
  return py::make_tuple(vector_to_numpy(std::move(cur)).attr("astype")("bool"), report);
}

py::tuple insert_skipped_points(py::object tetrahedra, py::object neighbors, py::object triangles,
                                py::object dual_edges, std::size_t n_vertices, py::object rank,
                                py::object input_row, py::object fixed, py::object labels,
                                int max_passes) {
  Mesh m = mesh_of(tetrahedra, neighbors, triangles, dual_edges, n_vertices);
  auto rk = index_array(rank, 0, "rank");
  if (rk.ndim() != 1 || std::size_t(rk.shape(0)) != m.view.n_triangles)
    throw py::value_error("`rank` must have one entry per triangle");
  CArray<Index> rows;
  if (!input_row.is_none()) {
    rows = index_array(input_row, 0, "input_row");
    if (rows.ndim() != 1 || std::size_t(rows.shape(0)) < n_vertices)
      throw py::value_error("`input_row` must have one entry per vertex");
  }
  auto fx = index_array(fixed, 0, "fixed").attr("ravel")().cast<CArray<Index>>();
  for (py::ssize_t i = 0; i < fx.size(); ++i)
    if (fx.data()[i] < 0 || std::size_t(fx.data()[i]) > m.view.n_tets)
      throw py::value_error("`fixed` has a dual vertex outside [0, t]");
  std::vector<std::int32_t> lab = label_vector(labels, m.view.n_tets);
  lexfilter::InsertionReport r;
  {
    py::gil_scoped_release nogil;
    const auto around = lexfilter::vertex_tetrahedra(m.view.tetrahedra, m.view.n_tets, n_vertices);
    r = lexfilter::insert_skipped_points(m.view, around, rk.data(),
                                         input_row.is_none() ? nullptr : rows.data(), fx.data(),
                                         std::size_t(fx.size()), lab, max_passes);
  }
  return py::make_tuple(labels_out(lab), insertion_report_dict(r));
}

}  // namespace

void bind_cleanups(py::module_& m) {
  m.def("surface_analysis", &surface_analysis, py::arg("faces"), py::arg("components") = true,
        py::arg("threads") = 0,
        "The edge table pass behind surface_topology and pinches (a dict of counts and arrays); "
        "the same for every thread count (0 = default).");
  m.def("surface_counts", &surface_counts, py::arg("faces"), py::arg("threads") = 0,
        "The fields of SurfaceTopology, in order, of (m, 3) integer faces.");
  m.def("pinches", &pinches, py::arg("faces"), py::arg("threads") = 0,
        "(non-manifold edges (k, 2) int64, pinched vertices not on them (int64)).");
  m.def("make_manifold_labels", &make_manifold_labels, py::arg("tetrahedra"),
        py::arg("triangles"), py::arg("dual_edges"), py::arg("n_vertices"), py::arg("labels"),
        py::arg("max_rounds") = 50,
        "(labels (t + 1,) int64, report dict): _manifold.make_manifold_labels on arrays.");
  m.def("make_manifold_chain", &make_manifold_chain, py::arg("tetrahedra"), py::arg("neighbors"),
        py::arg("triangles"), py::arg("dual_edges"), py::arg("n_vertices"), py::arg("mask"),
        py::arg("max_rounds") = 20,
        "(mask (f,) bool, report dict): _manifold.make_manifold_chain on arrays.");
  m.def("insert_skipped_points", &insert_skipped_points, py::arg("tetrahedra"),
        py::arg("neighbors"), py::arg("triangles"), py::arg("dual_edges"), py::arg("n_vertices"),
        py::arg("rank"), py::arg("input_row"), py::arg("fixed"), py::arg("labels"),
        py::arg("max_passes") = 100,
        "(labels (t + 1,) int64, report dict): _interpolate.insert_skipped_points on arrays.");
}

}  // namespace lexfilter_python
