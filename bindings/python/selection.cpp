// Selections as seeds and boundaries for Python (lexfilter/selection.hpp):
// the same functions the MeshLab plugins call. Conversions only.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <array>
#include <string>

#include "bind.hpp"
#include "lexfilter/selection.hpp"
#include "numpy_util.hpp"

namespace py = pybind11;

namespace lexfilter_python {

namespace {

CArray<std::int32_t> indices(py::object selected, const char* name) {
  auto a = CArray<std::int32_t>::ensure(selected);
  if (!a) throw py::error_already_set();
  if (a.ndim() != 1)
    throw py::value_error(std::string("`") + name + "` must be a 1-D array of indices, got shape " +
                          std::string(py::str(py::getattr(a, "shape"))));
  return a;
}

py::array_t<double> part_seed(CArray<double> points, py::object selected) {
  require_shape(points, 3, "points");
  auto sel = indices(selected, "selected");
  std::array<double, 3> seed;
  {
    py::gil_scoped_release nogil;
    seed = lexfilter::selected_part_seed(points.data(), std::size_t(points.shape(0)), sel.data(),
                                         std::size_t(sel.size()));
  }
  py::array_t<double> out(3);
  std::copy(seed.begin(), seed.end(), out.mutable_data());
  return out;
}

py::tuple region_ring(CArray<double> points, py::object selected, double max_edge) {
  require_shape(points, 3, "points");
  auto sel = indices(selected, "selected");
  lexfilter::RegionRing r;
  {
    py::gil_scoped_release nogil;
    r = lexfilter::selected_region_ring(points.data(), std::size_t(points.shape(0)), sel.data(),
                                        std::size_t(sel.size()), max_edge);
  }
  const auto k = static_cast<py::ssize_t>(r.ring.size());
  return py::make_tuple(to_numpy(std::move(r.ring), {k}), r.max_edge, r.dug);
}

}  // namespace

void bind_selection(py::module_& m) {
  m.def("selected_part_seed", &part_seed, py::arg("points"), py::arg("selected"),
        "Seed point (3,) float64 of a selected part of the cloud: the centroid of the "
        "largest-volume tetrahedron of the selected vertices' Delaunay triangulation.");
  m.def("selected_region_ring", &region_ring, py::arg("points"), py::arg("selected"),
        py::arg("max_edge") = 0.0,
        "(ring (k,) int32, max_edge, dug): the outer ring of a selected region, the chi-shape "
        "of its 2D Delaunay triangulation in its least-squares plane, in a canonical order.");
}

}  // namespace lexfilter_python
