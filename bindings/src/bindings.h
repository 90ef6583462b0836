// One bind_<stage>() per core stage (Open3D's pattern); module.cpp calls them in dependency order.
#ifndef IMOS_BINDINGS_BINDINGS_H_
#define IMOS_BINDINGS_BINDINGS_H_

#include <pybind11/pybind11.h>

namespace imos::py_bindings {

void bind_math(pybind11::module_& m);
void bind_io(pybind11::module_& m);
void bind_body(pybind11::module_& m);
void bind_objects(pybind11::module_& m);
void bind_data(pybind11::module_& m);
void bind_text(pybind11::module_& m);
void bind_synth(pybind11::module_& m);

}  // namespace imos::py_bindings

#endif  // IMOS_BINDINGS_BINDINGS_H_
