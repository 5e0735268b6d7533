// Engine exceptions -> lexfilter.LexfilterError subclasses, same message.
#include <pybind11/pybind11.h>

#include "bind.hpp"
#include "lexfilter/errors.hpp"

namespace py = pybind11;

namespace lexfilter_python {

void bind_errors(py::module_& m) {
  // the Python classes are looked up lazily, at the first error, so that
  // importing the engine does not import the package's error module first
  py::register_exception_translator([](std::exception_ptr p) {
    if (!p) return;
    auto raise = [](const char* name, const std::exception& e) {
      py::object cls = py::module_::import("lexfilter._errors").attr(name);
      PyErr_SetString(cls.ptr(), e.what());
    };
    try {
      std::rethrow_exception(p);
    } catch (const lexfilter::InvalidInputError& e) {
      raise("InvalidInputError", e);
    } catch (const lexfilter::NotABoundaryError& e) {
      raise("NotABoundaryError", e);
    } catch (const lexfilter::NotACycleError& e) {
      raise("NotACycleError", e);
    } catch (const lexfilter::SeedError& e) {
      raise("SeedError", e);
    } catch (const lexfilter::BoundaryError& e) {
      raise("BoundaryError", e);
    } catch (const lexfilter::DegenerateInputError& e) {
      raise("DegenerateInputError", e);
    } catch (const lexfilter::Error& e) {
      raise("LexfilterError", e);
    }
  });
  // a hook for the tests: raise each engine error by name
  m.def("_raise_for_test", [](const std::string& name, const std::string& msg) {
    if (name == "InvalidInputError") throw lexfilter::InvalidInputError(msg);
    if (name == "NotABoundaryError") throw lexfilter::NotABoundaryError(msg);
    if (name == "NotACycleError") throw lexfilter::NotACycleError(msg);
    if (name == "SeedError") throw lexfilter::SeedError(msg);
    if (name == "BoundaryError") throw lexfilter::BoundaryError(msg);
    if (name == "DegenerateInputError") throw lexfilter::DegenerateInputError(msg);
    throw lexfilter::Error(msg);
  });
}

}  // namespace lexfilter_python
