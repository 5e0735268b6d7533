// One bind_* function per engine topic; module.cpp calls them all.
#pragma once

#include <pybind11/pybind11.h>

namespace lexfilter_python {
void bind_errors(pybind11::module_& m);
void bind_graph(pybind11::module_& m);
void bind_geometry(pybind11::module_& m);
void bind_open(pybind11::module_& m);
void bind_selection(pybind11::module_& m);
void bind_cleanups(pybind11::module_& m);
void bind_chains(pybind11::module_& m);
void bind_closed(pybind11::module_& m);
void bind_autolabel(pybind11::module_& m);
}  // namespace lexfilter_python
