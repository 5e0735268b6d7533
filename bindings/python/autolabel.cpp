// The automatic inside/outside labelling (engine/include/lexfilter/autolabel.hpp)
// for Python. Conversions only; the GIL is released while the engine runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "bind.hpp"
#include "lexfilter/autolabel.hpp"
#include "numpy_util.hpp"

namespace py = pybind11;

namespace lexfilter_python {

namespace {

py::dict auto_label(CArray<double> points, py::object tetrahedra, py::object neighbors,
                    py::object normals, double tau, double pole_weight, double min_confidence,
                    double min_island_share, std::int64_t min_island_tets, int max_iterations,
                    double tolerance, int threads, bool noise_labels) {
  require_shape(points, 3, "points");
  auto [tets, nbrs] = tets_and_neighbors(tetrahedra, neighbors);
  lexfilter::AutoLabelOptions opt;
  CArray<double> nrm;
  if (!normals.is_none()) {
    nrm = CArray<double>::ensure(normals);
    if (!nrm) throw py::error_already_set();
    require_shape(nrm, 3, "normals");
    if (nrm.shape(0) != points.shape(0))
      throw py::value_error("`normals` must have one row per point (" +
                            std::to_string(points.shape(0)) + "), got " +
                            std::to_string(nrm.shape(0)));
    opt.normals = nrm.data();
  }
  opt.tau = tau;
  opt.pole_weight = pole_weight;
  opt.min_confidence = min_confidence;
  opt.min_island_share = min_island_share;
  opt.min_island_tets = min_island_tets;
  opt.max_iterations = max_iterations;
  opt.tolerance = tolerance;
  opt.threads = threads;
  opt.noise_labels = noise_labels;
  const auto n = static_cast<std::size_t>(points.shape(0));
  const auto t = static_cast<std::size_t>(tets.shape(0));
  lexfilter::AutoLabels r;
  {
    py::gil_scoped_release nogil;
    r = lexfilter::auto_label(points.data(), n, tets.data(), nbrs.data(), t, opt);
  }
  py::dict d;
  const auto k = static_cast<py::ssize_t>(t + 1);
  d["labels"] = to_numpy(std::move(r.labels), {k});
  d["confidence"] = to_numpy(std::move(r.confidence), {k});
  d["seed"] = to_numpy(std::move(r.seed), {k});
  d["inside_seeds"] = r.inside_seeds;
  d["outside_seeds"] = r.outside_seeds;
  d["uncertain"] = r.uncertain;
  d["island_tets_dropped"] = r.island_tets_dropped;
  d["conflicts"] = r.conflicts;
  d["pole_pairs"] = r.pole_pairs;
  d["clusters_voted"] = r.clusters_voted;
  d["vote_iterations"] = r.vote_iterations;
  d["two_sided_share"] = r.two_sided_share;
  d["noise_mode"] = r.noise_mode;
  d["thickness"] = r.thickness;
  d["enclosed_components"] = r.enclosed_components;
  d["enclosed_outside_share"] = r.enclosed_outside_share;
  d["outliers"] = r.outliers;
  d["ball_two_sided_share"] = r.ball_two_sided_share;
  py::dict timings;
  for (const auto& [name, seconds] : r.timings) timings[py::str(name)] = seconds;
  d["timings"] = timings;
  return d;
}

}  // namespace

void bind_autolabel(py::module_& m) {
  lexfilter::AutoLabelOptions defaults;
  m.def("auto_label", &auto_label, py::arg("points"), py::arg("tetrahedra"),
        py::arg("neighbors"), py::arg("normals") = py::none(), py::arg("tau") = defaults.tau,
        py::arg("pole_weight") = defaults.pole_weight,
        py::arg("min_confidence") = defaults.min_confidence,
        py::arg("min_island_share") = defaults.min_island_share,
        py::arg("min_island_tets") = defaults.min_island_tets,
        py::arg("max_iterations") = defaults.max_iterations,
        py::arg("tolerance") = defaults.tolerance, py::arg("threads") = 0,
        py::arg("noise_labels") = defaults.noise_labels,
        R"doc(Inside/outside labels of the Delaunay tetrahedra (engine autolabel.hpp).

Returns a dict: labels (t + 1,) int8 (1 inside, 0 outside; index t is the
infinite vertex), confidence (t + 1,) float32 in [0, 1], seed (t + 1,) uint8,
and the counts inside_seeds, outside_seeds, uncertain, island_tets_dropped,
conflicts, pole_pairs, clusters_voted, vote_iterations, two_sided_share,
noise_mode, thickness, enclosed_components, enclosed_outside_share, outliers,
ball_two_sided_share (the
scale-aware check of engine/src/noise_labels.hpp), timings (seconds per step).)doc");
}

}  // namespace lexfilter_python
