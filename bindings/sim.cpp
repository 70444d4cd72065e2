// Bindings of the sim/ layer: the Simulation-1 scenario and its compiled closed loop.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <cmath>

#include "common.hpp"
#include "quadform/sim/batch.hpp"
#include "quadform/sim/presets.hpp"
#include "quadform/sim/tracking_metrics.hpp"
#include "quadform/sim/tracking_sim.hpp"

namespace quadform {
namespace bindings {

namespace {
/// The metrics dict of docs (the "axes" part and the whole-run numbers); the caller adds preset and flags.
py::dict metrics_to_dict(const TrackingSummary<double>& run) {
  const TrackingMetrics<double>& m = run.metrics;
  static const char* names[4] = {"x", "y", "z", "psi"};
  py::dict axes;
  for (int a = 0; a < 4; ++a) {
    py::dict ax;
    ax["settling_time_2pct"] = none_if_nan(m.axes[a].settling_time_2pct);
    ax["p2p_ss"] = none_if_nan(m.axes[a].p2p_ss);
    ax["max_abs_ss"] = none_if_nan(m.axes[a].max_abs_ss);
    ax["rms"] = none_if_nan(m.axes[a].rms);
    axes[names[a]] = ax;
  }
  py::dict out;
  out["diverged"] = run.diverged;
  out["diverged_at"] = none_if_nan(run.diverged_at);
  out["axes"] = axes;
  out["max_tilt_deg"] = none_if_nan(m.max_tilt_deg);
  out["thrust_min"] = none_if_nan(m.thrust_min);
  out["thrust_max"] = none_if_nan(m.thrust_max);
  out["thrust_mean_ss"] = none_if_nan(m.thrust_mean_ss);
  out["rotor_limit_hits"] = m.rotor_limit_hits;
  out["ground_violation_at"] = none_if_nan(m.ground_violation_at);
  return out;
}

}  // namespace

py::dict to_dict(const TrackingSummary<double>& run) {
  py::dict out;
  out["metrics"] = metrics_to_dict(run);
  for (const char* name : {"t", "state", "measured", "reference", "control", "rotor_speed", "disturbance_estimate_x"})
    out[name] = py::none();
  out["diverged"] = run.diverged;
  out["diverged_at"] = none_if_nan(run.diverged_at);
  out["saturated_steps"] = run.saturated_steps;
  out["gate_rejections"] = run.gate_rejections;
  out["gate_reinits"] = run.gate_reinits;
  return out;
}

void bind_sim(py::module_& m) {
  using S = SimParams<double>;
  py::class_<S>(m, "SimParams", "Section `sim` of a scenario.")
      .def(py::init<>())
      .def_readwrite("duration", &S::duration, "[s] [control_period, 1e6], and the record within record_budget_mb")
      .def_readwrite("control_period", &S::control_period, "[s] (0, 1]")
      .def_readwrite("plant_substeps", &S::plant_substeps, "RK4 sub-steps per control period, [1, 1000]")
      .def_readwrite("seed", &S::seed, "seed of the run's random numbers, [0, 2^63)")
      .def_readwrite("collision_distance", &S::collision_distance,
                     "[m] two vehicles closer than this count as a collision (formation metrics), [0, inf)")
      .def_readwrite("record_budget_mb", &S::record_budget_mb,
                     "[MB] the largest record one run may allocate (refused before the run otherwise), [1, 1e9]")
      .def_readwrite("record_every", &S::record_every,
                     "record the rows k = 0, e, 2e, ... and the last one (the metrics on those), [1, 1e6]")
      .def_readwrite("lanes", &S::lanes,
                     "formation only: its vehicles stepped this many at a time in SIMD lanes, 1, 2, 4 or 8 "
                     "(1: one at a time; the records agree to rounding)");

  using In = InitialState<double>;
  py::class_<In>(m, "InitialState", "Section `initial` of a scenario.")
      .def(py::init<>())
      .def_readwrite("position", &In::position, "[m]")
      .def_readwrite("velocity", &In::velocity, "[m/s]")
      .def_readwrite("attitude_deg", &In::attitude_deg, "[deg] roll and pitch in (-80, 80)")
      .def_readwrite("rates", &In::rates, "[rad/s]")
      .def("state", &In::state, "The 12-state vector (angles in rad).");

  using R = StepReference<double>;
  py::class_<R>(m, "StepReference", "Section `reference` of a tracking scenario.")
      .def(py::init<>())
      .def_readwrite("position", &R::position, "[m]")
      .def_readwrite("psi_deg", &R::psi_deg, "[deg]");

  using T = TrackingScenario<double>;
  py::class_<T>(m, "TrackingScenario", "One Simulation-1 run; the sections mirror the scenario file.")
      .def(py::init<>())
      .def(py::init<const T&>(), py::arg("other"), "A copy.")
      .def_readwrite("sim", &T::sim)
      .def_readwrite("plant", &T::plant)
      .def_readwrite("control", &T::control)
      .def_readwrite("disturbance", &T::disturbance)
      .def_readwrite("initial", &T::initial)
      .def_readwrite("reference", &T::reference)
      .def_readwrite("truth", &T::truth)
      .def_readwrite("wind", &T::wind)
      .def_readwrite("sensors", &T::sensors)
      .def("validate", [](const T& sc) { return validation_to_python(sc.validate()); },
           "None if valid, else (dotted path, message).");

  def_preset(m, "tracking_preset", [](const std::string& name) { return presets::tracking<double>(name); });

  m.def(
      "simulate_tracking",
      [](const T& sc) { return simulate_to_python(sc); },
      py::arg("scenario"), R"doc(Run Simulation 1 in the compiled engine.

Parameters
----------
scenario : TrackingScenario
    Validated first; a bad field raises ValueError naming its dotted path.

Returns
-------
dict
    ``t`` (n,), ``state`` (n, 12), ``reference`` (n, 12), ``control`` (n, 4, applied F and torques),
    ``rotor_speed`` (n, 4), ``diverged``, ``diverged_at``, ``saturated_steps``, ``gate_rejections`` (steps at
    which the measurement gate replaced a component), ``gate_reinits``, ``metrics`` (the metrics dict of the
    README, computed in C++). Ctrl-C ends the run within about a thousand steps and raises KeyboardInterrupt.
)doc");

  m.def(
      "simulate_tracking_batch",
      &simulate_batch_to_python<T>,
      py::arg("scenarios"), py::arg("threads") = 0u, py::arg("validate") = true, py::arg("keep_arrays") = true,
      R"doc(Simulation 1 for each scenario on a pool of threads.

Parameters
----------
scenarios : list of TrackingScenario
threads : int
    0: all hardware threads. The results do not depend on it.
validate : bool
    Ignored: every scenario is validated (an invalid one is a ValueError naming its run and field).
keep_arrays : bool
    Each thread records into one buffer that it reuses, so the batch allocates a record per thread instead of
    one per run. True copies each run's rows into slabs (8 MB, or one run's arrays if larger; huge pages where
    the system has them) that its arrays view; a slab is freed with the last array viewing it. False returns
    the metrics and flags only (the arrays are None).

Returns
-------
list of dict
    As :func:`simulate_tracking`, in the order of `scenarios`.
)doc");
  m.def("validate_batch", &validate_all<T>, py::arg("scenarios"), py::arg("threads") = 0u,
        "Validate every scenario in parallel; ValueError names the first bad run and its field.");
}

}  // namespace bindings
}  // namespace quadform
