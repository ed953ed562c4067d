#include "errors.h"

#include "bindings.h"

namespace py = pybind11;

namespace edac::python {

void bind_errors(py::module_& m) {
  // Created once; the translator below raises it (pybind11 keeps the reference alive).
  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  error.attr("__module__") = "edac";  // shown as edac.Error in tracebacks
  error.doc() = "An error edac reports (bad input, a malformed file or config); a ValueError.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const MissingFile& e) {
      // str(e) is exactly edac's message (which names the path).
      PyErr_SetString(PyExc_FileNotFoundError, e.what());
    } catch (const Error& e) {
      error(e.what());
    }
  });
}

}  // namespace edac::python
