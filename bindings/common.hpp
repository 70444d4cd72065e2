// Shared helpers of the binding files: validation failures become ValueError naming the field.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include <pybind11/pybind11.h>

#include "quadform/detail/validate.hpp"
#include "quadform/sim/batch.hpp"
#include "slabs.hpp"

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
/// `<kind>_preset(name)`: the C++ copy of a shipped preset, `lookup` being presets::tracking or ::formation.
template <typename Lookup>
void def_preset(py::module_& m, const char* function, Lookup lookup) {
  m.def(
      function,
      [lookup](const std::string& name) {
        auto sc = lookup(name);
        if (!sc) throw py::value_error("preset '" + name + "': not one of paper, tuned, robust");
        return *sc;
      },
      py::arg("name"), R"doc(The C++ copy of a shipped preset (quadform/sim/presets.hpp), for C++ users and tests.

The TOML files in quadform/presets are the source of truth; tests/test_presets.py pins this copy equal to
them field by field.
)doc");
}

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

/// Runs `work(stop)` with the GIL released on a thread of its own while this thread looks for signals every
/// 50 ms: on Ctrl-C (any Python signal handler that raises) `stop` is set, the work ends within a few
/// thousand steps of each run, and the exception (KeyboardInterrupt) is raised here, the interpreter usable.
/// An exception of the work is raised here too. Without a thread to spare, the work runs here, uninterruptible.
template <typename Work>
void run_interruptible(const Work& work) {
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::condition_variable finished;
  bool done = false;
  std::exception_ptr error;
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    const auto body = [&]() noexcept {
      try {
        work(stop);
      } catch (...) {
        error = std::current_exception();
      }
      const std::lock_guard<std::mutex> lock(mutex);
      done = true;
      finished.notify_all();
    };
    std::thread runner;
    try {
      runner = std::thread(body);
    } catch (const std::system_error&) {
      body();
    }
    std::unique_lock<std::mutex> lock(mutex);
    while (!done) {
      if (finished.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; })) break;
      lock.unlock();
      {
        py::gil_scoped_acquire acquire;
        if (!interrupted && PyErr_CheckSignals() != 0) {
          interrupted = true;  // the exception stays set on this thread until it is raised below
          stop = true;
        }
      }
      lock.lock();
    }
    lock.unlock();
    if (runner.joinable()) runner.join();
  }
  if (interrupted) throw py::error_already_set();
  if (error) std::rethrow_exception(error);
}

// Per simulation, in its binding file: the dict of a run's summary (the arrays None); slabs.hpp adds arrays.
py::dict to_dict(const TrackingSummary<double>& run);
py::dict to_dict(const FormationSummary<double>& run);

/// A finished run with its arrays: the record and its summary (computed on the thread that ran it).
template <typename Scenario>
struct RunWithArrays {
  using Record = typename SimulationOf<Scenario>::Record;
  Record record;
  decltype(summarize(std::declval<const Scenario&>(), std::declval<const Record&>())) summary;
};

template <typename Scenario>
RunWithArrays<Scenario> run_with_arrays(const Scenario& sc, const std::atomic<bool>* stop = nullptr,
                                        unsigned threads = 1) {
  RunWithArrays<Scenario> run;
  run.record = simulate(sc, stop, threads);
  run.summary = summarize(sc, run.record);
  return run;
}

template <typename Scenario>
py::dict to_dict(RunWithArrays<Scenario>&& run) {
  py::dict out = to_dict(run.summary);
  add_arrays(out, std::move(run.record));
  return out;
}

/// One run for Python: validated (ValueError naming the field), run with the GIL released, as a dict;
/// `threads` share its vehicles (simulate); without arrays, the summary only (the record freed before return).
template <typename Scenario>
py::dict simulate_to_python(const Scenario& sc, unsigned threads = 1, bool keep_arrays = true) {
  raise_if_invalid(sc.validate());
  RunWithArrays<Scenario> run;
  run_interruptible([&](const std::atomic<bool>& stop) {
    run = run_with_arrays(sc, &stop, threads);
    if (!keep_arrays) run.record = typename RunWithArrays<Scenario>::Record{};
  });
  return keep_arrays ? to_dict(std::move(run)) : to_dict(run.summary);
}

/// Many runs for Python on `threads` worker threads (0: all), the GIL released, dicts in the order of
/// `scenarios`. Each thread records into one buffer that it reuses (summarize_batch); with arrays, it copies
/// each finished run's rows into its slabs (slabs.hpp), which the run's arrays then view (a slab, 8 MB or one
/// run's arrays if larger, is freed with the last array that views it). Every scenario is validated, whatever
/// `validate` says: the engine requires it (an invalid run may read out of bounds), and it costs little next
/// to a run.
template <typename Scenario>
py::list simulate_batch_to_python(const std::vector<Scenario>& scenarios, unsigned threads, bool /*validate*/,
                                  bool keep_arrays) {
  using Record = typename SimulationOf<Scenario>::Record;
  validate_all(scenarios, threads);
  decltype(summarize_batch(scenarios, threads)) summaries;
  std::vector<std::vector<SlabArray>> arrays(keep_arrays ? scenarios.size() : 0);
  run_interruptible([&](const std::atomic<bool>& stop) {
    if (!keep_arrays) {
      summaries = summarize_batch(scenarios, threads, &stop);
      return;
    }
    summaries = summarize_batch(scenarios, threads, &stop, [&](std::size_t i, Record& rec) {
      // The pool's threads end with the batch; one that outlives it (no thread to spare) keeps its last slab.
      thread_local SlabCursor slabs;
      arrays[i] = copy_into_slabs(rec, slabs);
    });
  });
  py::list out;
  for (std::size_t i = 0; i < summaries.size(); ++i) {
    py::dict run = to_dict(summaries[i]);
    if (keep_arrays && !arrays[i].empty()) {
      add_arrays(run, std::move(arrays[i]));
    } else if (keep_arrays) {  // a run that never started (stopped): empty arrays, as a run of no rows
      add_arrays(run, Record{});
    }
    out.append(std::move(run));
  }
  return out;
}

void bind_adrc(py::module_& m);
void bind_plant(py::module_& m);
void bind_control(py::module_& m);
void bind_sim(py::module_& m);
void bind_formation(py::module_& m);

}  // namespace bindings
}  // namespace quadform
