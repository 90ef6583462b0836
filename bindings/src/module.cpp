// imos._core: the native half of the `imos` Python package. This file only wires the stages
// together; each bind_<stage>() lives in bindings/src/<stage>.cpp.
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "io/io_error.h"

namespace py = pybind11;

PYBIND11_MODULE(_core, m) {
  m.doc() = "imos native core: body model, math, I/O (see the `imos` package for the documented API)";
  m.attr("__version__") = IMOS_VERSION;
  // imos.IoError is an OSError carrying the message (file, key, what was expected).
  py::register_exception<imos::IoError>(m, "IoError", PyExc_OSError);
  imos::py_bindings::bind_math(m);
  imos::py_bindings::bind_io(m);
  imos::py_bindings::bind_body(m);
  imos::py_bindings::bind_objects(m);
  imos::py_bindings::bind_data(m);
  imos::py_bindings::bind_text(m);
  imos::py_bindings::bind_synth(m);
}
