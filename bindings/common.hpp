// Shared helpers of the binding files: validation failures become ValueError naming the field.
#pragma once

#include <cmath>
#include <string>
#include <utility>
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

/// None for NaN (a metric that has no value: a window with no row, a band never reached), else the float.
inline py::object none_if_nan(double x) { return std::isnan(x) ? py::object(py::none()) : py::object(py::float_(x)); }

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

// Per simulation, in its binding file: the dict of a run's summary (the arrays None), and its arrays added.
py::dict to_dict(const TrackingSummary<double>& run);
py::dict to_dict(const FormationSummary<double>& run);
void add_arrays(py::dict& out, TrackingRecord<double>&& rec);
void add_arrays(py::dict& out, FormationRecord<double>&& rec);

/// A finished run with its arrays: the record and its summary (computed on the thread that ran it).
template <typename Scenario>
struct RunWithArrays {
  using Record = typename SimulationOf<Scenario>::Record;
  Record record;
  decltype(summarize(std::declval<const Scenario&>(), std::declval<const Record&>())) summary;
};

template <typename Scenario>
RunWithArrays<Scenario> run_with_arrays(const Scenario& sc) {
  RunWithArrays<Scenario> run;
  run.record = simulate(sc);
  run.summary = summarize(sc, run.record);
  return run;
}

template <typename Scenario>
py::dict to_dict(RunWithArrays<Scenario>&& run) {
  py::dict out = to_dict(run.summary);
  add_arrays(out, std::move(run.record));
  return out;
}

/// One run for Python: validated (ValueError naming the field), run with the GIL released, as a dict.
template <typename Scenario>
py::dict simulate_to_python(const Scenario& sc) {
  raise_if_invalid(sc.validate());
  RunWithArrays<Scenario> run;
  {
    py::gil_scoped_release release;
    run = run_with_arrays(sc);
  }
  return to_dict(std::move(run));
}

/// Many runs for Python on `threads` worker threads (0: all), the GIL released, dicts in the order of
/// `scenarios`. Without arrays, each thread records into one buffer that it reuses (summarize_batch).
/// Every scenario is validated, whatever `validate` says: the engine requires it (an invalid run may read
/// out of bounds), and it costs little next to a run.
template <typename Scenario>
py::list simulate_batch_to_python(const std::vector<Scenario>& scenarios, unsigned threads, bool /*validate*/,
                                  bool keep_arrays) {
  validate_all(scenarios, threads);
  py::list out;
  if (!keep_arrays) {
    decltype(summarize_batch(scenarios, threads)) summaries;
    {
      py::gil_scoped_release release;
      summaries = summarize_batch(scenarios, threads);
    }
    for (const auto& s : summaries) out.append(to_dict(s));
    return out;
  }
  std::vector<RunWithArrays<Scenario>> runs(scenarios.size());
  {
    py::gil_scoped_release release;
    parallel_for(scenarios.size(), threads, [&](std::size_t i) { runs[i] = run_with_arrays(scenarios[i]); });
  }
  for (auto& r : runs) out.append(to_dict(std::move(r)));
  return out;
}

void bind_adrc(py::module_& m);
void bind_plant(py::module_& m);
void bind_control(py::module_& m);
void bind_sim(py::module_& m);
void bind_formation(py::module_& m);

}  // namespace bindings
}  // namespace quadform
