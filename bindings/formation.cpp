// Bindings of the formation/ and comm/ layers and the Simulation-2 closed loop.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "common.hpp"
#include "quadform/comm/link.hpp"
#include "quadform/formation/pair_controller.hpp"
#include "quadform/formation/relative_motion.hpp"
#include "quadform/formation/schedule.hpp"
#include "quadform/formation/trajectory.hpp"
#include "quadform/sim/batch.hpp"
#include "quadform/sim/formation_sim.hpp"

namespace quadform {
namespace bindings {

namespace {
py::dict to_dict(FormationRecord<double>&& rec) {
  py::dict out;
  out["t"] = std::move(rec.t);
  out["state"] = std::move(rec.state);
  out["reference"] = std::move(rec.reference);
  out["control"] = std::move(rec.control);
  out["rotor_speed"] = std::move(rec.rotor_speed);
  out["lam"] = std::move(rec.lambda);
  out["lam_ref"] = std::move(rec.lambda_ref);
  out["leader"] = std::move(rec.leader);
  out["separation"] = std::move(rec.separation);
  out["failsafe"] = std::move(rec.failsafe);
  out["vehicles"] = rec.vehicles;
  out["diverged"] = rec.diverged;
  out["diverged_at"] = rec.diverged ? py::object(py::float_(rec.diverged_at)) : py::object(py::none());
  out["failed_leader"] = rec.failed_leader;
  out["new_leader"] = rec.new_leader;
  out["failed_at"] = rec.failed_leader >= 0 ? py::object(py::float_(rec.failed_at)) : py::object(py::none());
  return out;
}
}  // namespace

void bind_formation(py::module_& m) {
  m.def("relative_state", &relative_state<double>, py::arg("leader"), py::arg("follower"),
        "Eq 2: (lambda_x, lambda_y, lambda_z, lambda_psi) of a follower in the leader's yaw frame.");
  m.def("relative_rate", &relative_rate<double>, py::arg("leader"), py::arg("follower"), "Eq 3.");
  m.def("formation_f", &formation_f<double>, py::arg("lam"), py::arg("leader"), "Eq 7's f (erratum 4 fixed).");
  m.def("follower_input", &follower_input<double>, py::arg("leader"), py::arg("follower"), "Eq 7's u.");
  m.def("to_earth_frame", &to_earth_frame<double>, py::arg("m"), py::arg("psi_leader"), "Eq 13.");

  using F = FormationParams<double>;
  py::class_<F>(m, "FormationParams", "Table 2: the pair controller (section `formation`); channels x, y, z, psi.")
      .def(py::init<>())
      .def_readwrite("alpha_ob", &F::alpha_ob)
      .def_readwrite("delta_ob", &F::delta_ob)
      .def_readwrite("beta_1", &F::beta_1)
      .def_readwrite("beta_2", &F::beta_2)
      .def_readwrite("alpha", &F::alpha)
      .def_readwrite("delta", &F::delta)
      .def_readwrite("k", &F::k)
      .def_readwrite("td_r", &F::td_r)
      .def_readwrite("td_h0", &F::td_h0)
      .def_readwrite("predictor", &F::predictor)
      .def_readwrite("reference_leash", &F::reference_leash, "[m] anti-windup of the integrated reference; inf: off")
      .def("internal_loop_multiplier", &F::internal_loop_multiplier, py::arg("channel"), py::arg("h"),
           "1 - h beta_1 - h k delta^(alpha-1): the ESO closed with law (9); |.| >= 1 grows without bound.")
      .def("validate", [](const F& p, double h) { return validation_to_python(p.validate(h)); }, py::arg("h"));

  py::class_<PairController<double>>(m, "PairController", "The ground station's controller of one pair (eq 8-12).")
      .def(py::init([](const F& p, double h, double tau) {
             raise_if_invalid(p.validate(h), "formation.");
             raise_if_invalid(Link<double>::validate_delay(tau, h), "tau: ");
             PairController<double> c;
             c.configure(p, h, tau);
             return c;
           }),
           py::arg("params"), py::arg("h"), py::arg("tau"))
      .def("reset", &PairController<double>::reset, py::arg("lam"), py::arg("command") = Vector4<double>::Zero().eval())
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
      .def_readwrite("psi_deg", &L::psi_deg)
      .def(
          "sample",
          [](const L& l, double t) {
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
      .def_readwrite("vehicles", &S::vehicles)
      .def_readwrite("schedule", &S::schedule)
      .def("validate", [](const S& sc) { return validation_to_python(sc.validate()); });

  m.def(
      "simulate_formation",
      [](const S& sc) {
        raise_if_invalid(sc.validate());
        FormationRecord<double> rec;
        {
          py::gil_scoped_release release;
          rec = simulate_formation(sc);
        }
        return to_dict(std::move(rec));
      },
      py::arg("scenario"), R"doc(Run Simulation 2 in the compiled engine.

Parameters
----------
scenario : FormationScenario
    Validated first; a bad field raises ValueError naming its dotted path.

Returns
-------
dict
    2-D arrays with the vehicles side by side (``state`` (n, 12 N), ``lam`` (n, 4 N), ...), ``leader`` (n,)
    0-based, ``diverged``, ``diverged_at``, ``failed_leader``, ``new_leader``, ``failed_at``.
)doc");

  m.def(
      "simulate_formation_batch",
      [](const std::vector<S>& scenarios, unsigned threads, bool validate) {
        if (validate) validate_all(scenarios, threads);
        std::vector<FormationRecord<double>> recs;
        {
          py::gil_scoped_release release;
          recs = simulate_formation_batch(scenarios, threads);
        }
        py::list out;
        for (auto& r : recs) out.append(to_dict(std::move(r)));
        return out;
      },
      py::arg("scenarios"), py::arg("threads") = 0u, py::arg("validate") = true,
      "Simulation 2 for each scenario on a pool of threads (0: all); results do not depend on the thread count.");
  m.def("validate_batch", &validate_all<S>, py::arg("scenarios"), py::arg("threads") = 0u,
        "Validate every scenario in parallel; ValueError names the first bad run and its field.");
}

}  // namespace bindings
}  // namespace quadform
