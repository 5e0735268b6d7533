// The closed pipeline for Python: ClosedComplex (kept stages, many seeds)
// and reconstruct_closed. Conversions only; the GIL is released while the
// engine runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bind.hpp"
#include "cleanup_reports.hpp"
#include "lexfilter/closed.hpp"
#include "numpy_util.hpp"

namespace py = pybind11;

namespace lexfilter_python {

py::dict topology_dict(const lexfilter::Topology& t);  // geometry.cpp

namespace {

std::vector<double> marker_vector(py::object markers, const char* name) {
  if (markers.is_none()) return {};
  auto a = CArray<double>::ensure(markers);
  if (!a) throw py::error_already_set();
  if (a.ndim() == 1 && a.shape(0) == 3) return {a.data(), a.data() + 3};
  if (a.ndim() == 2 && a.shape(0) == 0) return {};
  require_shape(a, 3, name);
  return {a.data(), a.data() + a.size()};
}

template <class T>
py::array_t<T> copy_of(const std::vector<T>& v, std::vector<py::ssize_t> shape) {
  return to_numpy(std::vector<T>(v), std::move(shape));
}

py::tuple void_tuple(const lexfilter::Void& v) {
  return py::make_tuple(v.tetrahedron, v.birth, v.death, v.persistence, v.death_triangle);
}

lexfilter::Void void_of(py::tuple t) {
  lexfilter::Void v;
  v.tetrahedron = t[0].cast<lexfilter::Index>();
  v.birth = t[1].cast<double>();
  v.death = t[2].cast<double>();
  v.persistence = t[3].cast<double>();
  v.death_triangle = t[4].cast<lexfilter::Index>();
  return v;
}

// The seed arguments of a call (the points are the complex's).
struct Call {
  lexfilter::ClosedInput input;
  CArray<double> normals;  // kept alive during the call
};

Call make_call(std::size_t n, const std::string& seeds, py::object inside, py::object outside,
               py::object normals, py::object regions, double min_persistence,
               std::size_t max_normal_seeds, std::size_t top_voids) {
  Call c;
  c.input.seeds = seeds;
  c.input.inside = marker_vector(inside, "inside");
  c.input.outside = marker_vector(outside, "outside");
  if (!regions.is_none()) {
    std::size_t k = 0;
    for (py::handle g : regions) {
      const std::string name = "regions[" + std::to_string(k++) + "]";
      c.input.regions.push_back(marker_vector(py::reinterpret_borrow<py::object>(g),
                                              name.c_str()));
    }
  }
  if (!normals.is_none()) {
    c.normals = CArray<double>::ensure(normals);
    if (!c.normals) throw py::error_already_set();
    require_shape(c.normals, 3, "normals");
    if (std::size_t(c.normals.shape(0)) != n)
      throw py::value_error("`normals` must have one row per point (" + std::to_string(n) +
                            "), got " + std::to_string(c.normals.shape(0)));
    c.input.normals = c.normals.data();
  }
  c.input.min_persistence = min_persistence;
  c.input.max_normal_seeds = max_normal_seeds;
  c.input.top_voids = top_voids;
  return c;
}

py::dict seeds_dict(lexfilter::SeedReport&& s) {
  py::dict d;
  d["source"] = s.source;
  const auto k = py::ssize_t(s.tetrahedra.size());
  d["tetrahedra"] = to_numpy(std::move(s.tetrahedra), {k});
  d["labels"] = to_numpy(std::move(s.labels), {k});
  py::list voids;
  for (std::size_t i = 0; i < s.voids.size(); ++i) {
    const auto m = py::ssize_t(s.void_members[i].size());
    voids.append(py::make_tuple(void_tuple(s.voids[i]),
                                to_numpy(std::move(s.void_members[i]), {m})));
  }
  d["voids"] = voids;
  d["n_used_voids"] = s.n_used_voids;
  d["n_conflicts"] = s.n_conflicts;
  d["message"] = s.message;
  py::list warnings;
  for (const auto& w : s.warnings) warnings.append(w);
  d["warnings"] = warnings;
  return d;
}

py::dict result_dict(lexfilter::ClosedResult&& r, bool make_manifold = false,
                     bool insert_skipped_points = false) {
  py::dict d;
  const auto m = static_cast<py::ssize_t>(r.faces.size() / 3);
  d["faces"] = to_numpy(std::move(r.faces), {m, 3});
  d["points_used"] = r.points_used;
  d["points_dropped"] = r.points_dropped;
  const auto k = static_cast<py::ssize_t>(r.dropped_points.size());
  d["dropped_points"] = to_numpy(std::move(r.dropped_points), {k});
  d["inside_seeds"] = r.inside_seeds;
  d["outside_seeds"] = r.outside_seeds;
  d["seed_message"] = r.seed_message;
  d["n_tetrahedra"] = r.n_tetrahedra;
  d["n_triangles"] = r.n_triangles;
  d["topology"] = topology_dict(r.topology);
  const auto t = static_cast<py::ssize_t>(r.tet_labels.size());
  d["tet_labels"] = to_numpy(std::move(r.tet_labels), {t});
  d["seeds"] = seeds_dict(std::move(r.seeds));
  if (make_manifold) d["repair"] = manifold_report_dict(r.manifold);
  if (insert_skipped_points) d["insertion"] = insertion_report_dict(r.insertion);
  py::dict timings;
  for (const auto& [name, seconds] : r.timings) timings[py::str(name)] = seconds;
  d["timings"] = timings;
  return d;
}

using Complex = lexfilter::ClosedComplex;

std::unique_ptr<Complex> make_complex(CArray<double> points, int threads) {
  require_shape(points, 3, "points");
  py::gil_scoped_release nogil;
  return std::make_unique<Complex>(points.data(), std::size_t(points.shape(0)), threads);
}

std::unique_ptr<Complex> adopt(CArray<double> points, CArray<double> local,
                               CArray<std::int32_t> point_ids, CArray<double> centroid,
                               double scale, CArray<std::int32_t> tetrahedra,
                               CArray<std::int32_t> neighbors,
                               CArray<std::int32_t> vertex_of_point, py::object signs,
                               int threads) {
  require_shape(points, 3, "points");
  require_shape(local, 3, "local");
  require_shape(tetrahedra, 4, "tetrahedra");
  require_shape(neighbors, 4, "neighbors");
  const auto n = std::size_t(points.shape(0)), t = std::size_t(tetrahedra.shape(0));
  if (std::size_t(local.shape(0)) != n || std::size_t(point_ids.size()) != n ||
      std::size_t(vertex_of_point.size()) != n || centroid.size() != 3 ||
      std::size_t(neighbors.shape(0)) != t)
    throw py::value_error("adopt: inconsistent array sizes");
  CArray<std::int8_t> sg;
  lexfilter::AdoptedTriangulation a;
  if (!signs.is_none()) {
    sg = CArray<std::int8_t>::ensure(signs);
    if (!sg || std::size_t(sg.size()) != t) throw py::value_error("adopt: `signs` needs t entries");
    a.signs = sg.data();
  }
  a.points = points.data();
  a.n_points = n;
  a.local = local.data();
  a.point_ids = point_ids.data();
  for (int k = 0; k < 3; ++k) a.centroid[k] = centroid.data()[k];
  a.scale = scale;
  a.tetrahedra = tetrahedra.data();
  a.neighbors = neighbors.data();
  a.n_tets = t;
  a.vertex_of_point = vertex_of_point.data();
  py::gil_scoped_release nogil;
  return std::make_unique<Complex>(a, threads);
}

// progress(stage, None) when a stage starts and progress(stage, seconds) when
// it ends, called with the GIL held; an exception in it stops the engine
lexfilter::Progress python_progress(py::object progress) {
  if (progress.is_none()) return {};
  // stages nest (the seeds locate points, find voids): one start time per name
  using Clock = std::chrono::steady_clock;
  auto started = std::make_shared<std::map<std::string, Clock::time_point>>();
  return [progress, started](const char* stage, double fraction) {
    py::gil_scoped_acquire gil;
    if (fraction == 0.0) {
      (*started)[stage] = Clock::now();
      progress(stage, py::none());
    } else {
      const double seconds =
          std::chrono::duration<double>(Clock::now() - (*started)[stage]).count();
      progress(stage, seconds);
    }
    return true;
  };
}

py::dict reconstruct(Complex& c, const std::string& seeds, py::object inside,
                     py::object outside, py::object normals, py::object regions,
                     double min_persistence, std::size_t max_normal_seeds,
                     std::size_t top_voids, bool reuse, py::object progress,
                     bool make_manifold, bool insert_skipped_points, bool noise_labels) {
  Call call = make_call(c.n_points(), seeds, inside, outside, normals, regions, min_persistence,
                        max_normal_seeds, top_voids);
  call.input.noise_labels = noise_labels;
  call.input.make_manifold = make_manifold;
  call.input.insert_skipped_points = insert_skipped_points;
  lexfilter::ClosedResult r;
  const lexfilter::Progress report = python_progress(progress);
  {
    py::gil_scoped_release nogil;
    r = c.reconstruct(call.input, reuse, report);
  }
  return result_dict(std::move(r), make_manifold, insert_skipped_points);
}

}  // namespace

void bind_closed(py::module_& m) {
  py::class_<Complex>(m, "ClosedComplex", R"doc(The kept stages of one cloud (engine/include/lexfilter/closed.hpp).

ClosedComplex(points (n, 3) float64, threads=0): numbers the points along
the Morton curve, centres (and scales) them and triangulates on CGAL; the
triangle order, dual graph, filtration values, voids, locator and spanning
forest follow on first use. Arrays are in the internal numbering
(point_ids maps internal vertex -> input row) unless said otherwise.)doc")
      .def(py::init(&make_complex), py::arg("points"), py::arg("threads") = 0)
      .def_static("adopt", &adopt, py::arg("points"), py::arg("local"), py::arg("point_ids"),
                  py::arg("centroid"), py::arg("scale"), py::arg("tetrahedra"),
                  py::arg("neighbors"), py::arg("vertex_of_point"), py::arg("signs") = py::none(),
                  py::arg("threads") = 0,
                  "A complex on a triangulation computed elsewhere (internal numbering).")
      .def_property_readonly("n_points", &Complex::n_points)
      .def_property_readonly("point_ids", [](const Complex& c) {
        const auto& v = c.prepared().point_ids;
        return copy_of(v, {py::ssize_t(v.size())});
      })
      .def_property_readonly("local_points", [](const Complex& c) {
        const auto& v = c.prepared().local;
        return copy_of(v, {py::ssize_t(v.size() / 3), 3});
      })
      .def_property_readonly("centroid", [](const Complex& c) {
        const double* x = c.prepared().centroid;
        return copy_of(std::vector<double>(x, x + 3), {3});
      })
      .def_property_readonly("dropped_points", [](const Complex& c) {
        const auto& v = c.dropped_points();
        return copy_of(v, {py::ssize_t(v.size())});
      }, "Input rows that are not vertices (duplicates), ascending.")
      .def_property_readonly("scale", [](const Complex& c) { return c.prepared().scale; })
      .def("tetrahedralization", [](const Complex& c) {
        const auto& t = c.tetrahedralization();
        const auto k = py::ssize_t(t.n_tetrahedra());
        return py::make_tuple(copy_of(t.tetrahedra, {k, 4}), copy_of(t.neighbors, {k, 4}),
                              copy_of(t.vertex_of_point, {py::ssize_t(t.vertex_of_point.size())}));
      }, "(tetrahedra (t, 4), neighbors (t, 4), vertex_of_point (n,)) int32 copies.")
      .def("dual_graph", [](Complex& c) {
        const lexfilter::DualGraph* d;
        {
          py::gil_scoped_release nogil;
          d = &c.dual();  // built on first use
        }
        const auto& g = *d;
        const auto f = py::ssize_t(g.n_triangles());
        return py::make_tuple(copy_of(g.triangles, {f, 3}), copy_of(g.dual_edges, {f, 2}),
                              copy_of(g.opposite, {f, 2}), g.n_tets);
      }, "(triangles, dual_edges, opposite, n_tets) copies, as _engine.dual_graph.")
      .def("order", [](Complex& c) {
        const std::vector<lexfilter::Index>* o;
        {
          py::gil_scoped_release nogil;
          o = &c.order();
        }
        return copy_of(*o, {py::ssize_t(o->size())});
      }, "Triangle indices, smallest first (int32 copy).")
      .def("filtration_values", [](Complex& c) {
        // every call that takes the complex's lock does so without the GIL
        // (a running reconstruct holds the lock and wants the GIL for progress)
        const std::vector<double>* tv;
        const std::vector<double>* fv;
        {
          py::gil_scoped_release nogil;
          tv = &c.tet_values();
          fv = &c.triangle_values();
        }
        return py::make_tuple(copy_of(*tv, {py::ssize_t(tv->size())}),
                              copy_of(*fv, {py::ssize_t(fv->size())}));
      }, "(tet_values, triangle_values) float64 copies (voids.hpp).")
      .def("voids", [](Complex& c, std::size_t top) {
        const std::vector<lexfilter::Void>* v;
        {
          py::gil_scoped_release nogil;
          v = &c.voids(top);
        }
        py::list out;
        for (const auto& x : *v) out.append(void_tuple(x));
        return out;
      }, py::arg("top") = 16,
         "The top voids as (tetrahedron, birth, death, persistence, death_triangle).")
      .def("void_members", [](Complex& c, py::tuple v) {
        const lexfilter::Void x = void_of(v);
        std::vector<lexfilter::Index> m;
        {
          py::gil_scoped_release nogil;
          m = c.void_members(x);
        }
        const auto k = py::ssize_t(m.size());
        return to_numpy(std::move(m), {k});
      }, py::arg("void"), "Ascending tetrahedra of a void (a tuple from voids()).")
      .def("locate", [](Complex& c, CArray<double> q) {
        if (q.ndim() == 2 && q.shape(0) == 0)
          return to_numpy(std::vector<lexfilter::Index>(), {0});
        require_shape(q, 3, "queries");
        std::vector<lexfilter::Index> t;
        {
          py::gil_scoped_release nogil;
          t = c.locate(q.data(), std::size_t(q.shape(0)));
        }
        const auto k = py::ssize_t(t.size());
        return to_numpy(std::move(t), {k});
      }, py::arg("queries"), "Tetrahedron of each query (input coordinates), -1 beyond the hull.")
      .def("reconstruct", &reconstruct, py::arg("seeds") = "auto",
           py::arg("inside") = py::none(), py::arg("outside") = py::none(),
           py::arg("normals") = py::none(), py::arg("regions") = py::none(),
           py::arg("min_persistence") = 2.0, py::arg("max_normal_seeds") = 4096,
           py::arg("top_voids") = 16, py::arg("reuse") = false,
           py::arg("progress") = py::none(),
           py::arg("make_manifold") = false, py::arg("insert_skipped_points") = false,
           py::arg("noise_labels") = true,
           "Seeds, cut, faces, topology: a dict (see reconstruct_closed). progress(stage, "
           "None) / progress(stage, seconds) around each stage, GIL held. noise_labels=False: "
           "the labelling without its scale-aware seeds for noisy clouds (tests).")
      .def("oriented_faces", [](Complex& c, CArray<std::int32_t> labels) {
        if (labels.ndim() != 1 ||
            std::size_t(labels.shape(0)) != c.tetrahedralization().n_tetrahedra() + 1)
          throw py::value_error("`labels` must have one entry per dual vertex (t + 1)");
        std::vector<std::int32_t> f;
        {
          py::gil_scoped_release nogil;
          f = c.oriented_faces(labels.data());
        }
        const auto m = py::ssize_t(f.size() / 3);
        return to_numpy(std::move(f), {m, 3});
      }, py::arg("labels"), "Cut faces of a labelling (input rows, oriented, triangle order).")
      .def("stage_timings", [](const Complex& c) {
        py::list out;
        for (const auto& [name, seconds] : c.stage_timings()) out.append(py::make_tuple(name, seconds));
        return out;
      });

  m.def("reconstruct_closed", [](CArray<double> points, py::object inside, py::object outside,
                                 int threads, const std::string& seeds, py::object normals,
                                 py::object regions, double min_persistence,
                                 std::size_t max_normal_seeds, std::size_t top_voids,
                                 bool make_manifold, bool insert_skipped_points) {
    require_shape(points, 3, "points");
    const auto n = std::size_t(points.shape(0));
    Call call = make_call(n, seeds, inside, outside, normals, regions, min_persistence,
                          max_normal_seeds, top_voids);
    call.input.points = points.data();
    call.input.n_points = n;
    call.input.threads = threads;
    call.input.make_manifold = make_manifold;
    call.input.insert_skipped_points = insert_skipped_points;
    lexfilter::ClosedResult r;
    {
      py::gil_scoped_release nogil;
      r = lexfilter::reconstruct_closed(call.input);
    }
    return result_dict(std::move(r), make_manifold, insert_skipped_points);
  }, py::arg("points"), py::arg("inside") = py::none(), py::arg("outside") = py::none(),
     py::arg("threads") = 0, py::arg("seeds") = "auto", py::arg("normals") = py::none(),
     py::arg("regions") = py::none(), py::arg("min_persistence") = 2.0,
     py::arg("max_normal_seeds") = 4096, py::arg("top_voids") = 16,
     py::arg("make_manifold") = false, py::arg("insert_skipped_points") = false,
     R"doc(The engine's closed pipeline, every seed source (closed.hpp).

Returns a dict: faces (m, 3) int32 (oriented outwards, in the triangle
order), points_used, points_dropped, dropped_points, inside_seeds,
outside_seeds, seed_message, n_tetrahedra, n_triangles, topology (dict),
tet_labels (t,) int32, seeds (dict: source, tetrahedra, labels, voids as
((tet, birth, death, persistence, death_triangle), members), n_used_voids,
n_conflicts, message), timings (seconds per stage); with make_manifold /
insert_skipped_points also repair / insertion (the clean-ups' reports).)doc");
}

}  // namespace lexfilter_python
