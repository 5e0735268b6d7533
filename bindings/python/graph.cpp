// The engine's graph algorithms (lexmincut.hpp, cotree.hpp) for lexfilter.core.
//
// NumPy arrays in without copies: int32 or int64, C-contiguous (the Python
// API converts anything else first); outputs are allocated here as NumPy
// arrays and filled in place. The GIL is released during every pass.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "bind.hpp"
#include "lexfilter/cotree.hpp"
#include "lexfilter/errors.hpp"
#include "lexfilter/lexmincut.hpp"
#include "lexfilter/union_find.hpp"

namespace py = pybind11;

namespace lexfilter_python {
namespace {

// A C-contiguous int32/int64 array of `width` columns (0 = 1-dimensional).
void check_index_array(const py::array& a, const char* name, py::ssize_t width) {
  const bool ok_dtype = a.dtype().kind() == 'i' && (a.itemsize() == 4 || a.itemsize() == 8);
  const bool ok_shape = width ? (a.ndim() == 2 && a.shape(1) == width) : a.ndim() == 1;
  if (!ok_dtype || !ok_shape || !(a.flags() & py::array::c_style))
    throw lexfilter::InvalidInputError(
        std::string("`") + name + "` must be a C-contiguous int32 or int64 array of shape " +
        (width ? "(m, " + std::to_string(width) + ")" : std::string("(m,)")));
}

template <class T>
lexfilter::View<T> view(const py::array& a) {
  return {static_cast<const T*>(a.data()), static_cast<std::size_t>(a.size())};
}

// f(tag of the int type) for an int32 or int64 array
template <class F>
decltype(auto) on_int_type(const py::array& a, F&& f) {
  if (a.itemsize() == 4) return f(std::int32_t{});
  return f(std::int64_t{});
}

template <class F>
decltype(auto) on_graph(std::int64_t n, const py::array& edges, const py::array& order,
                        const char* edges_name, F&& f) {
  check_index_array(edges, edges_name, 2);
  check_index_array(order, "order", 0);
  return on_int_type(edges, [&](auto i) -> decltype(auto) {
    using I = decltype(i);
    return on_int_type(order, [&](auto r) -> decltype(auto) {
      using R = decltype(r);
      lexfilter::OrderedGraph<I, R> g;
      g.n_vertices = n;
      g.edges = view<I>(edges);
      g.order = view<R>(order);
      g.edges_name = edges_name;
      return f(g);
    });
  });
}

lexfilter::LabelledSeeds seeds_of(const py::array_t<std::int32_t>& seeds,
                                  const py::array_t<std::int32_t>& labels) {
  if (seeds.ndim() != 1 || labels.ndim() != 1)
    throw lexfilter::InvalidInputError("`seeds` and `labels` must be 1-dimensional");
  return {{seeds.data(), static_cast<std::size_t>(seeds.size())},
          {labels.data(), static_cast<std::size_t>(labels.size())}};
}

// f(L*) for a labels output array of int8, int32 or int64
template <class F>
std::int64_t on_labels(py::array& out, F&& f) {
  void* p = out.mutable_data();
  switch (out.itemsize()) {
    case 1: return f(static_cast<std::int8_t*>(p));
    case 4: return f(static_cast<std::int32_t*>(p));
    default: return f(static_cast<std::int64_t*>(p));
  }
}

py::array labels_array(const py::dtype& dtype, std::int64_t n) {
  if (dtype.kind() != 'i' || !(dtype.itemsize() == 1 || dtype.itemsize() == 4 ||
                               dtype.itemsize() == 8))
    throw lexfilter::InvalidInputError("`labels_dtype` must be int8, int32 or int64");
  return py::array(dtype, std::vector<py::ssize_t>{static_cast<py::ssize_t>(std::max<std::int64_t>(n, 0))});
}

py::tuple partition(std::int64_t n, const py::array& edges, const py::array& order,
                    const py::array_t<std::int32_t>& seeds,
                    const py::array_t<std::int32_t>& labels, const py::dtype& labels_dtype) {
  const lexfilter::LabelledSeeds s = seeds_of(seeds, labels);
  py::array lab = labels_array(labels_dtype, n);
  py::array_t<bool> cut(edges.ndim() == 2 ? edges.shape(0) : 0);
  std::uint8_t* cut_p = reinterpret_cast<std::uint8_t*>(cut.mutable_data());
  const std::int64_t n_cut = on_graph(n, edges, order, "edges", [&](const auto& g) {
    return on_labels(lab, [&](auto* out) {
      py::gil_scoped_release release;
      return lexfilter::lexicographic_partition(g, s, out, cut_p);
    });
  });
  return py::make_tuple(lab, cut, n_cut);
}

py::array_t<std::int32_t> spanning_forest(std::int64_t n, const py::array& edges,
                                          const py::array& order) {
  const py::ssize_t m = edges.ndim() == 2 ? edges.shape(0) : 0;
  const py::ssize_t cap = std::max<py::ssize_t>(std::min<py::ssize_t>(m, n - 1), 0);
  py::array_t<std::int32_t> tree({cap, py::ssize_t{2}});
  std::int32_t* t = tree.mutable_data();
  const std::int64_t k = on_graph(n, edges, order, "edges", [&](const auto& g) {
    py::gil_scoped_release release;
    return lexfilter::maximum_spanning_forest(g, t);
  });
  if (k == cap) return tree;
  // fewer edges than the bound (a disconnected graph): the first k rows
  return py::array_t<std::int32_t>(
      py::array(tree[py::slice(0, static_cast<py::ssize_t>(k), 1)]).attr("copy")());
}

py::array_t<bool> spanning_forest_mask(std::int64_t n, const py::array& edges,
                                       const py::array& order) {
  py::array_t<bool> mask(edges.ndim() == 2 ? edges.shape(0) : 0);
  std::uint8_t* p = reinterpret_cast<std::uint8_t*>(mask.mutable_data());
  on_graph(n, edges, order, "edges", [&](const auto& g) {
    py::gil_scoped_release release;
    return lexfilter::maximum_spanning_forest_mask(g, p);
  });
  return mask;
}

py::tuple forest_partition(std::int64_t n, const py::array_t<std::int32_t>& tree,
                           const py::array& edges, const py::array_t<std::int32_t>& seeds,
                           const py::array_t<std::int32_t>& labels,
                           const py::dtype& labels_dtype) {
  check_index_array(edges, "edges", 2);
  if (tree.ndim() != 2 || tree.shape(1) != 2 || !(tree.flags() & py::array::c_style))
    throw lexfilter::InvalidInputError("`forest.tree` must be a C-contiguous (k, 2) int32 array");
  const lexfilter::LabelledSeeds s = seeds_of(seeds, labels);
  py::array lab = labels_array(labels_dtype, n);
  py::array_t<bool> cut(edges.shape(0));
  std::uint8_t* cut_p = reinterpret_cast<std::uint8_t*>(cut.mutable_data());
  const lexfilter::View<std::int32_t> t{tree.data(), static_cast<std::size_t>(tree.size())};
  const std::int64_t n_cut = on_int_type(edges, [&](auto i) {
    using I = decltype(i);
    const lexfilter::View<I> e = view<I>(edges);
    return on_labels(lab, [&](auto* out) {
      py::gil_scoped_release release;
      return lexfilter::partition_on_forest(n, t, e, s, out, cut_p);
    });
  });
  return py::make_tuple(lab, cut, n_cut);
}

py::tuple cotree(std::int64_t n, const py::array& dual_edges, py::array triangles,
                 const py::array& order, const py::array_t<std::int64_t>& cycle_edges,
                 std::int64_t max_peel_steps) {
  check_index_array(dual_edges, "dual_edges", 2);
  check_index_array(triangles, "triangles", 3);
  if (triangles.itemsize() != dual_edges.itemsize())  // one index type for both (rare: a copy)
    triangles = py::array(triangles.attr("astype")(dual_edges.dtype()));
  if (cycle_edges.ndim() != 2 || cycle_edges.shape(1) != 2)
    throw lexfilter::InvalidInputError("`cycle_edges` must have shape (r, 2)");
  const lexfilter::View<std::int64_t> cyc{cycle_edges.data(),
                                          static_cast<std::size_t>(cycle_edges.size())};
  py::array_t<bool> chain(triangles.shape(0));
  std::uint8_t* chain_p = reinterpret_cast<std::uint8_t*>(chain.mutable_data());
  const lexfilter::CotreeInfo info =
      on_graph(n, dual_edges, order, "dual_edges", [&](const auto& g) {
        using I = std::remove_cv_t<std::remove_pointer_t<decltype(g.edges.data)>>;
        const lexfilter::View<I> tri = view<I>(triangles);
        py::gil_scoped_release release;
        return lexfilter::cotree_filling(g, tri, cyc, max_peel_steps, chain_p);
      });
  return py::make_tuple(chain, py::make_tuple(info.n_edges, info.n_tree, info.n_cotree,
                                              info.n_peeled, info.n_core, info.fallback));
}

// Test hook: unite the pairs in sequence (the union tagged `tag[i]`), then
// return every element's root (after a find) and its set's tag.
py::tuple disjoint_sets_for_test(std::int64_t n, const py::array_t<std::int64_t>& pairs,
                                 const py::array_t<std::int32_t>& tags) {
  if (n < 1 || n >= (std::int64_t{1} << 31) - 1)
    throw lexfilter::InvalidInputError("`n` out of range");
  if (pairs.ndim() != 2 || pairs.shape(1) != 2 || tags.ndim() != 1 ||
      tags.shape(0) != pairs.shape(0))
    throw lexfilter::InvalidInputError("`pairs` (k, 2) and `tags` (k,) expected");
  lexfilter::PackedDisjointSets sets(static_cast<std::size_t>(n));
  auto p = pairs.unchecked<2>();
  auto t = tags.unchecked<1>();
  for (py::ssize_t i = 0; i < pairs.shape(0); ++i) {
    const std::int64_t a = p(i, 0), b = p(i, 1);
    if (a < 0 || b < 0 || a >= n || b >= n || t(i) < -1 ||
        t(i) > lexfilter::PackedDisjointSets::kMaxTag)
      throw lexfilter::InvalidInputError("pair or tag out of range");
    const std::int32_t ra = sets.find(static_cast<std::int32_t>(a));
    const std::int32_t rb = sets.find(static_cast<std::int32_t>(b));
    if (ra != rb) sets.link(ra, rb, t(i));
  }
  py::array_t<std::int32_t> roots(n), all_tags(n);
  auto r = roots.mutable_unchecked<1>();
  for (std::int64_t x = 0; x < n; ++x) r(x) = sets.find(static_cast<std::int32_t>(x));
  sets.tags_of_all(all_tags.mutable_data());
  return py::make_tuple(roots, all_tags);
}

}  // namespace

void bind_graph(py::module_& m) {
  m.attr("MAX_LABEL") = lexfilter::kMaxLabel;
  m.def("lexicographic_partition", &partition, py::arg("n_vertices"), py::arg("edges"),
        py::arg("order"), py::arg("seeds"), py::arg("labels"), py::arg("labels_dtype"),
        "k-label lexicographic cut (Alg 5 with k labels): (labels (n,), cut (m,) bool, n_cut).");
  m.def("maximum_spanning_forest", &spanning_forest, py::arg("n_vertices"), py::arg("edges"),
        py::arg("order"), "Kruskal's maximum spanning forest: (k, 2) int32 endpoints, smallest first.");
  m.def("maximum_spanning_forest_mask", &spanning_forest_mask, py::arg("n_vertices"),
        py::arg("edges"), py::arg("order"), "(m,) bool: the edges of the maximum spanning forest.");
  m.def("partition_on_forest", &forest_partition, py::arg("n_vertices"), py::arg("tree"),
        py::arg("edges"), py::arg("seeds"), py::arg("labels"), py::arg("labels_dtype"),
        "lexicographic_partition through the maximum spanning forest: (labels, cut, n_cut).");
  m.def("cotree_filling", &cotree, py::arg("n_dual_vertices"), py::arg("dual_edges"),
        py::arg("triangles"), py::arg("order"), py::arg("cycle_edges"),
        py::arg("max_peel_steps"),
        "Co-tree filling: (chain (f,) bool, (n_edges, n_tree, n_cotree, n_peeled, n_core, "
        "fallback)).");
  m.def("_disjoint_sets_for_test", &disjoint_sets_for_test, py::arg("n"), py::arg("pairs"),
        py::arg("tags"));
}

}  // namespace lexfilter_python
