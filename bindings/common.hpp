// Shared helpers of the binding files: validation failures become ValueError naming the field.
#pragma once

#include <string>
#include <vector>

#include <pybind11/pybind11.h>

#include "quadform/detail/validate.hpp"
#include "quadform/sim/batch.hpp"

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

/// Validates every scenario on `threads` worker threads (the GIL released); raises ValueError naming the first
/// bad run by its index and the field.
template <typename Scenario>
void validate_all(const std::vector<Scenario>& scenarios, unsigned threads) {
  std::vector<Validation> errors(scenarios.size());
  {
    py::gil_scoped_release release;
    parallel_for(scenarios.size(), threads, [&](std::size_t i) { errors[i] = scenarios[i].validate(); });
  }
  for (std::size_t i = 0; i < errors.size(); ++i) raise_if_invalid(errors[i], "run " + std::to_string(i) + ": ");
}

void bind_adrc(py::module_& m);
void bind_plant(py::module_& m);
void bind_control(py::module_& m);
void bind_sim(py::module_& m);
void bind_formation(py::module_& m);

}  // namespace bindings
}  // namespace quadform
