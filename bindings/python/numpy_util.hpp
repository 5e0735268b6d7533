// NumPy <-> engine arrays: views of C-contiguous inputs, vectors handed
// over to NumPy without a copy.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace lexfilter_python {

namespace py = pybind11;

template <class T>
using CArray = py::array_t<T, py::array::c_style | py::array::forcecast>;

// The vector becomes the array's memory (freed with the array).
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

// (rows, width) check with the Python API's message
template <class T>
void require_shape(const CArray<T>& a, py::ssize_t width, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != width)
    throw py::value_error(std::string("`") + name + "` must have shape (n, " +
                          std::to_string(width) + "), got " +
                          std::string(py::str(py::getattr(a, "shape"))));
}

// (t, 4) tetrahedra and neighbours as int32 with the same row count
inline std::pair<CArray<std::int32_t>, CArray<std::int32_t>> tets_and_neighbors(
    py::object tetrahedra, py::object neighbors) {
  auto tets = CArray<std::int32_t>::ensure(tetrahedra);
  auto nbrs = CArray<std::int32_t>::ensure(neighbors);
  if (!tets || !nbrs) throw py::error_already_set();
  require_shape(tets, 4, "tetrahedra");
  require_shape(nbrs, 4, "neighbors");
  if (tets.shape(0) != nbrs.shape(0))
    throw py::value_error("`tetrahedra` and `neighbors` must have the same number of rows");
  return {tets, nbrs};
}

}  // namespace lexfilter_python
