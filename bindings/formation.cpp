// Bindings of the formation/ and comm/ layers and the Simulation-2 closed loop.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <cmath>

#include "common.hpp"
#include "quadform/comm/link.hpp"
#include "quadform/formation/pair_controller.hpp"
#include "quadform/formation/relative_motion.hpp"
#include "quadform/formation/schedule.hpp"
#include "quadform/formation/trajectory.hpp"
#include "quadform/sim/batch.hpp"
#include "quadform/sim/formation_metrics.hpp"
#include "quadform/sim/formation_sim.hpp"
#include "quadform/sim/presets.hpp"
#include "quadform/sim/swarm.hpp"

namespace quadform {
namespace bindings {

namespace {
/// The metrics dict of a run (docs: pairs, intervals, axes; vehicle numbers from 1); the caller adds presets
/// and flags.
py::dict metrics_to_dict(const FormationSummary<double>& run) {
  using namespace py::literals;
  static const char* names[4] = {"x", "y", "z", "psi"};
  const FormationMetrics<double>& m = run.metrics;
  py::list pairs;
  for (const auto& p : m.pairs) {
    py::list intervals;
    for (const auto& iv : p.intervals) {
      py::dict axes;
      for (int c = 0; c < 4; ++c) {
        const FormationAxisMetrics<double>& a = iv.axes[c];
        py::dict ax;
        ax["overshoot"] = a.overshoot;
        ax["t_within_coarse"] = none_if_nan(a.t_within_coarse);
        ax["t_within_fine"] = none_if_nan(a.t_within_fine);
        ax["rms_last5"] = none_if_nan(a.rms_last5);
        axes[names[c]] = ax;
      }
      intervals.append(py::dict("t0"_a = iv.t0, "t1"_a = iv.t1, "axes"_a = axes));
    }
    pairs.append(py::dict("leader"_a = p.leader, "follower"_a = p.follower, "tau"_a = p.tau, "intervals"_a = intervals));
  }
  py::dict out;
  out["diverged"] = run.diverged;
  out["diverged_at"] = none_if_nan(run.diverged_at);
  out["min_separation"] = none_if_nan(m.min_separation);
  out["collisions"] = m.collisions;
  out["ground_violation_at"] = none_if_nan(m.ground_violation_at);
  out["pairs"] = pairs;
  return out;
}

}  // namespace

py::dict to_dict(const FormationSummary<double>& run) {
  py::dict out;
  out["metrics"] = metrics_to_dict(run);
  for (const char* name :
       {"t", "state", "measured", "reference", "control", "rotor_speed", "lam", "lam_ref", "leader", "separation",
        "failsafe"})
    out[name] = py::none();
  out["vehicles"] = run.vehicles;
  out["diverged"] = run.diverged;
  out["diverged_at"] = none_if_nan(run.diverged_at);
  out["failed_leader"] = run.failed_leader;
  out["new_leader"] = run.new_leader;
  out["failed_at"] = none_if_nan(run.failed_at);
  out["gate_rejections"] = run.gate_rejections;
  out["gate_reinits"] = run.gate_reinits;
  return out;
}

void bind_formation(py::module_& m) {
  m.def(
      "relative_state", [](const State12<double>& l, const State12<double>& f) { return relative_state(l, f); },
      py::arg("leader"), py::arg("follower"),
      "Eq 2: (lambda_x, lambda_y, lambda_z, lambda_psi) of a follower in the leader's yaw frame.");
  m.def("relative_rate", &relative_rate<double>, py::arg("leader"), py::arg("follower"), "Eq 3.");
  m.def(
      "formation_f", [](const Vector4<double>& lam, const State12<double>& l) { return formation_f(lam, l); },
      py::arg("lam"), py::arg("leader"), "Eq 7's f (erratum 4 fixed).");
  m.def("follower_input", &follower_input<double>, py::arg("leader"), py::arg("follower"), "Eq 7's u.");
  m.def(
      "to_earth_frame", [](const Vector4<double>& v, double psi) { return to_earth_frame(v, psi); }, py::arg("m"),
      py::arg("psi_leader"), "Eq 13.");

  using PP = PairControllerParams<double>;
  py::class_<PP>(m, "PairControllerParams", "Table 2: one pair controller (eq 8-12); channels x, y, z, psi.")
      .def(py::init<>())
      .def_readwrite("alpha_ob", &PP::alpha_ob)
      .def_readwrite("delta_ob", &PP::delta_ob)
      .def_readwrite("beta_1", &PP::beta_1)
      .def_readwrite("beta_2", &PP::beta_2)
      .def_readwrite("alpha", &PP::alpha)
      .def_readwrite("delta", &PP::delta)
      .def_readwrite("k", &PP::k)
      .def_readwrite("td_r", &PP::td_r)
      .def_readwrite("td_h0", &PP::td_h0)
      .def_property(
          "predictor", [](const PP& p) { return p.predictor; },
          [](PP& p, const py::object& v) {  // true / false: the paper's switch of eq 10-12
            if (py::isinstance<py::bool_>(v)) {
              p.predictor = v.cast<bool>() ? "paper" : "none";
            } else if (py::isinstance<py::str>(v)) {
              p.predictor = v.cast<std::string>();
            } else {
              throw py::type_error("predictor: expected paper, none, smith, true or false");
            }
          },
          "paper (eq 10-12; true) | none (false) | smith")
      .def_readwrite("acceleration_feedforward", &PP::acceleration_feedforward, "derivative | rate | none")
      .def("internal_loop_multiplier", &PP::internal_loop_multiplier, py::arg("channel"), py::arg("h"),
           "1 - h beta_1 - h k delta^(alpha-1): the ESO closed with law (9); a magnitude >= 1 grows without bound.")
      .def(
          "validate", [](const PP& p, double h) { return validation_to_python(p.validate(h)); }, py::arg("h"),
          "None if valid at the pair's sample period h, else (field, message).");

  using F = FormationParams<double>;
  py::class_<F, PP>(m, "FormationParams",
                    "Section `formation`: the ground station's pair controllers (PairControllerParams, Table 2) and "
                    "what the station does around them.")
      .def(py::init<>())
      .def_readwrite("leader_feedforward", &F::leader_feedforward,
                     "none | measured | reference: the leader's velocity and yaw rate (eq 7's f) fed forward")
      .def_readwrite("reference_leash", &F::reference_leash, "[m] anti-windup of the integrated reference; inf: off")
      .def_readwrite("leader_yaw_rate_max_deg", &F::leader_yaw_rate_max_deg,
                     "[deg/s] the fastest the leader's yaw reference (the formation's frame) may turn; inf: off")
      .def_readwrite("period", &F::period,
                     "[s] the ground station's own period: a whole multiple or divisor of the control period; 0: it")
      .def("station_period", &F::station_period, py::arg("h"), "The ground station's period with control period h.")
      .def(
          "validate", [](const F& p, double h) { return validation_to_python(p.validate(h)); }, py::arg("h"),
          "None if valid with the vehicles' control period h, else (field, message).");

  py::class_<PairController<double>>(m, "PairController", "The ground station's controller of one pair (eq 8-12).")
      .def(py::init([](const PP& p, double h, double tau) {
             raise_if_invalid(Link<double>::validate_delay(tau, h), "tau: ");
             PairController<double> c;
             raise_if_invalid(c.configure(p, h, tau), "formation.");
             return c;
           }),
           py::arg("params"), py::arg("h"), py::arg("tau"))
      .def(
          "reset",
          [](PairController<double>& c, const Vector4<double>& lam, const Vector4<double>& command) {
            if (!lam.allFinite()) throw py::value_error("PairController.reset: lam must be 4 finite numbers");
            if (!command.allFinite()) throw py::value_error("PairController.reset: command must be 4 finite numbers");
            c.reset(lam, command);
          },
          py::arg("lam"), py::arg("command") = Vector4<double>::Zero().eval(),
          "Reset at lambda and the current command; ValueError (nothing reset) if either is not finite.")
      .def(
          "step",
          [](PairController<double>& c, const Vector4<double>& lam, const Vector4<double>& ref) {
            const auto out = c.step(lam, ref);
            return py::make_tuple(out.u, out.u_rate, out.virtual_control);
          },
          py::arg("lam"), py::arg("lam_ref"), "One sample: (u, u_rate, U) in the leader frame.")
      .def_property_readonly("disturbance", &PairController<double>::disturbance_estimate,
                             "The ESOs' estimates of f + Delta (eq 7).");

  using L = LeaderTrajectory<double>;
  py::class_<L>(m, "LeaderTrajectory", "Section `leader`: the mission trajectory (ramp, circle, waypoints).")
      .def(py::init<>())
      .def_readwrite("trajectory", &L::trajectory, "ramp | circle | waypoints")
      .def_readwrite("start", &L::start)
      .def_readwrite("velocity", &L::velocity)
      .def_readwrite("center", &L::center)
      .def_readwrite("radius", &L::radius)
      .def_readwrite("angular_rate", &L::angular_rate)
      .def_readwrite("waypoints", &L::waypoints, "[[t, x, y, z], ...]")
      .def_readwrite("psi_deg", &L::psi_deg, "[deg] yaw (along_path: an offset to the heading)")
      .def_readwrite("yaw", &L::yaw, "constant | along_path")
      .def(
          "sample",
          [](const L& l, double t) {
            raise_if_invalid(l.validate(), "leader.");  // sample() requires a valid trajectory (waypoints: a row)
            const auto p = l.sample(t);
            return py::make_tuple(p.position, p.velocity, p.acceleration, p.yaw);
          },
          py::arg("t"), "(position, velocity, acceleration, yaw) at time t.");

  using N = NoiseParams<double>;
  py::class_<N>(m, "NoiseParams", "Section `noise`: the ground station's measurement error.")
      .def(py::init<>())
      .def_readwrite("position_std", &N::position_std, "[m]")
      .def_readwrite("yaw_std_deg", &N::yaw_std_deg, "[deg]");

  using E = EventParams<double>;
  py::class_<E>(m, "EventParams", "Section `events`.")
      .def(py::init<>())
      .def_readwrite("leader_failure_at", &E::leader_failure_at, "[s] inf: never")
      .def_readwrite("link_outages", &E::link_outages, "[[vehicle, start, end], ...], vehicles numbered from 1");

  using LP = LinkParams<double>;
  py::class_<LP>(m, "LinkParams", "Section `link`: faults of every radio link, and the vehicles' failsafe.")
      .def(py::init<>())
      .def_readwrite("loss_probability", &LP::loss_probability, "[0, 1)")
      .def_readwrite("loss_burst_length", &LP::loss_burst_length, "mean packets per run of losses, [1, inf)")
      .def_readwrite("jitter_max", &LP::jitter_max, "[s] delay tau + U[0, jitter_max]")
      .def_readwrite("failsafe_timeout", &LP::failsafe_timeout, "[s] silence before a vehicle holds position");

  using V = VehicleConfig<double>;
  py::class_<V>(m, "VehicleConfig", "One entry of `vehicles` (the first is the leader).")
      .def(py::init<>())
      .def_readwrite("position", &V::position, "[m]")
      .def_readwrite("psi_deg", &V::psi_deg, "[deg]")
      .def_readwrite("delay", &V::delay, "[s] tau of its link");

  using I = FormationInterval<double>;
  py::class_<I>(m, "FormationInterval", "One entry of `schedule`: lists with one entry per follower.")
      .def(py::init<>())
      .def_readwrite("t0", &I::t0, "[s]")
      .def_readwrite("lambda_x", &I::lambda_x, "[m]")
      .def_readwrite("lambda_y", &I::lambda_y, "[m]")
      .def_readwrite("lambda_z", &I::lambda_z, "[m]")
      .def_readwrite("lambda_psi_deg", &I::lambda_psi_deg, "[deg]");

  using S = FormationScenario<double>;
  py::class_<S>(m, "FormationScenario", "One Simulation-2 run; the defaults are the paper's set-up.")
      .def(py::init<>())
      .def(py::init<const S&>(), py::arg("other"), "A copy.")
      .def_readwrite("sim", &S::sim)
      .def_readwrite("plant", &S::plant)
      .def_readwrite("control", &S::control)
      .def_readwrite("disturbance", &S::disturbance)
      .def_readwrite("formation", &S::formation)
      .def_readwrite("leader", &S::leader)
      .def_readwrite("noise", &S::noise)
      .def_readwrite("link", &S::link)
      .def_readwrite("events", &S::events)
      .def_readwrite("truth", &S::truth)
      .def_readwrite("wind", &S::wind)
      .def_readwrite("sensors", &S::sensors)
      .def_readwrite("vehicles", &S::vehicles)
      .def_readwrite("schedule", &S::schedule)
      .def("validate", [](const S& sc) { return validation_to_python(sc.validate()); });

  def_preset(m, "formation_preset", [](const std::string& name) { return presets::formation<double>(name); });

  m.def(
      "simulate_formation",
      &simulate_to_python<S>,
      py::arg("scenario"), py::arg("threads") = 1u, py::arg("keep_arrays") = true,
      R"doc(Run Simulation 2 in the compiled engine.

Parameters
----------
scenario : FormationScenario
    Validated first; a bad field raises ValueError naming its dotted path.
threads : int
    Threads that share the vehicles of each step (1: this one only; at most one per vehicle). The results are
    bitwise the same for any number.
keep_arrays : bool
    False returns the metrics and flags only (the arrays None; the record is freed before the return).

Returns
-------
dict
    2-D arrays with the vehicles side by side (``state`` (n, 12 N), ``lam`` (n, 4 N), ...), ``leader`` (n,)
    0-based, ``diverged``, ``diverged_at``, ``failed_leader``, ``new_leader``, ``failed_at``,
    ``gate_rejections``, ``gate_reinits`` (summed over the vehicles), ``metrics`` (the formation metrics dict of
    the README, computed in C++). Ctrl-C ends the run within about a thousand steps and raises KeyboardInterrupt.
)doc");

  m.def(
      "grid_formation",
      [](const S& base, std::size_t followers, double spacing, std::size_t columns) {
        if (followers < 1 || followers >= kMaxVehicles)
          throw py::value_error("followers = " + std::to_string(followers) + " is out of range: allowed 1.." +
                                std::to_string(kMaxVehicles - 1));
        if (!(std::isfinite(spacing) && spacing > 0.0))
          throw py::value_error("spacing = " + detail::num(spacing) + " is out of range: allowed (0, inf)");
        return grid_formation(base, followers, spacing, columns);
      },
      py::arg("base"), py::arg("followers"), py::arg("spacing") = 4.0, py::arg("columns") = 0u,
      "`base` with a leader at the origin and `followers` on a grid behind it, `columns` per row (0: square), "
      "`spacing` m apart, held as one interval; delays 0.05 .. 0.15 s (quadform::grid_formation).");

  m.def(
      "simulate_formation_batch",
      &simulate_batch_to_python<S>,
      py::arg("scenarios"), py::arg("threads") = 0u, py::arg("validate") = true, py::arg("keep_arrays") = true,
      "Simulation 2 for each scenario on a pool of threads (0: all); results do not depend on the thread count. "
      "Each thread reuses one record; keep_arrays=True copies each run's rows into slabs its arrays view, "
      "keep_arrays=False returns the metrics and flags only (arrays None).");
  m.def("validate_batch", &validate_all<S>, py::arg("scenarios"), py::arg("threads") = 0u,
        "Validate every scenario in parallel; ValueError names the first bad run and its field.");
}

}  // namespace bindings
}  // namespace quadform
