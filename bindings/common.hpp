// Shared helpers of the binding files: validation failures become ValueError naming the field.
#pragma once

#include <string>

#include <pybind11/pybind11.h>

#include "quadform/detail/validate.hpp"

namespace quadform {
namespace bindings {

namespace py = pybind11;

/// Raises ValueError("<prefix><field> <message>") if `v` holds an error.
inline void raise_if_invalid(const Validation& v, const std::string& prefix = "") {
  if (v) throw py::value_error(prefix + v->field + " " + v->message);
}

/// `validate()` exposed to Python: None when valid, else (field, message).
inline py::object validation_to_python(const Validation& v) {
  if (!v) return py::none();
  return py::make_tuple(v->field, v->message);
}

void bind_adrc(py::module_& m);
void bind_plant(py::module_& m);
void bind_control(py::module_& m);
void bind_sim(py::module_& m);
void bind_formation(py::module_& m);

}  // namespace bindings
}  // namespace quadform
