// The paper's Algorithms 1-4 (reduction.hpp) for lexfilter.core._reduction:
// CSC int64 arrays in, CSC arrays out. The Python side validates the
// Z2Matrix; the GIL is released during the reduction.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "bind.hpp"
#include "lexfilter/reduction.hpp"
#include "numpy_util.hpp"

namespace py = pybind11;

namespace lexfilter_python {
namespace {

CArray<std::int64_t> vector_of(py::object a, const char* name) {
  auto v = CArray<std::int64_t>::ensure(a);
  if (!v) throw py::error_already_set();
  if (v.ndim() != 1) throw py::value_error(std::string("`") + name + "` must be 1-dimensional");
  return v;
}

py::tuple reduce_columns(py::object indptr, py::object indices, std::size_t n_rows,
                         bool track_v) {
  auto ptr = vector_of(indptr, "indptr");
  auto ind = vector_of(indices, "indices");
  if (ptr.shape(0) < 1 || ptr.data()[ptr.shape(0) - 1] != ind.shape(0))
    throw py::value_error("`indptr` does not match `indices`");
  const auto n_cols = static_cast<std::size_t>(ptr.shape(0) - 1);
  lexfilter::ColumnReduction r;
  {
    py::gil_scoped_release nogil;
    r = lexfilter::reduce_columns(ptr.data(), ind.data(), n_rows, n_cols, track_v);
  }
  const auto nr = py::ssize_t(r.r_ind.size()), nv = py::ssize_t(r.v_ind.size());
  py::object v_ptr = py::none(), v_ind = py::none();
  if (track_v) {
    v_ptr = to_numpy(std::move(r.v_ptr), {py::ssize_t(n_cols + 1)});
    v_ind = to_numpy(std::move(r.v_ind), {nv});
  }
  return py::make_tuple(to_numpy(std::move(r.r_ptr), {py::ssize_t(n_cols + 1)}),
                        to_numpy(std::move(r.r_ind), {nr}), v_ptr, v_ind,
                        to_numpy(std::move(r.low), {py::ssize_t(n_cols)}),
                        to_numpy(std::move(r.pivot_of_row), {py::ssize_t(n_rows)}));
}

// (mask, acc, fail): copies of the masks after the sweep
py::tuple sweep_columns(py::array_t<bool, py::array::c_style | py::array::forcecast> mask,
                        py::object pivot, py::object a_ptr, py::object a_ind, py::object b_ptr,
                        py::object b_ind, py::object acc, bool strict) {
  auto piv = vector_of(pivot, "pivot");
  auto ap = vector_of(a_ptr, "a_ptr");
  auto ai = vector_of(a_ind, "a_ind");
  const auto n = static_cast<std::size_t>(mask.size());
  if (std::size_t(piv.shape(0)) != n) throw py::value_error("`pivot` must match `mask`");
  std::vector<std::uint8_t> m(mask.data(), mask.data() + n);
  const bool use_b = !b_ptr.is_none();
  CArray<std::int64_t> bp, bi;
  std::vector<std::uint8_t> a;
  if (use_b) {
    bp = vector_of(b_ptr, "b_ptr");
    bi = vector_of(b_ind, "b_ind");
    auto acc_in = py::array_t<bool, py::array::c_style | py::array::forcecast>::ensure(acc);
    if (!acc_in) throw py::error_already_set();
    a.assign(acc_in.data(), acc_in.data() + acc_in.size());
  }
  std::int64_t fail;
  {
    py::gil_scoped_release nogil;
    fail = lexfilter::sweep_columns(m.data(), n, piv.data(), ap.data(), ai.data(),
                                    use_b ? bp.data() : nullptr, use_b ? bi.data() : nullptr,
                                    use_b ? a.data() : nullptr, strict);
  }
  auto to_bool = [](const std::vector<std::uint8_t>& v) {
    py::array_t<bool> out{py::ssize_t(v.size())};
    std::copy(v.begin(), v.end(), out.mutable_data());
    return out;
  };
  return py::make_tuple(to_bool(m), use_b ? py::object(to_bool(a)) : py::object(py::none()),
                        fail);
}

}  // namespace

void bind_chains(py::module_& m) {
  m.def("reduce_columns", &reduce_columns, py::arg("indptr"), py::arg("indices"),
        py::arg("n_rows"), py::arg("track_v"),
        "Algorithm 1 on CSC int64 columns: (r_ptr, r_ind, v_ptr, v_ind, low, pivot_of_row).");
  m.def("sweep_columns", &sweep_columns, py::arg("mask"), py::arg("pivot"), py::arg("a_ptr"),
        py::arg("a_ind"), py::arg("b_ptr"), py::arg("b_ind"), py::arg("acc"),
        py::arg("strict"),
        "The top-down sweep of Algorithms 2-4: (mask, acc, failed row or -1).");
}

}  // namespace lexfilter_python
