// lexfilter._engine: the Python face of the C++ engine (engine/).
// Only conversions live here (NumPy <-> arrays); no algorithm.
#include "bind.hpp"
#include "lexfilter/version.hpp"

PYBIND11_MODULE(_engine, m) {
  m.doc() = "The lexfilter C++ engine (CGAL); use it through the lexfilter API.";
  m.def("version", &lexfilter::engine_version, "The engine's version (lexfilter.__version__).");
  lexfilter_python::bind_errors(m);
  lexfilter_python::bind_graph(m);
  lexfilter_python::bind_geometry(m);
  lexfilter_python::bind_open(m);
  lexfilter_python::bind_selection(m);
  lexfilter_python::bind_cleanups(m);
  lexfilter_python::bind_chains(m);
  lexfilter_python::bind_closed(m);
  lexfilter_python::bind_autolabel(m);
}
