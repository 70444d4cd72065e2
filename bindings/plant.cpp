// Bindings of the plant/ layer: parameters, eq 6 mixing, eq 5 dynamics and its integrator, gusts.
#include <optional>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "common.hpp"
#include "quadform/plant/gust.hpp"
#include "quadform/plant/mixer.hpp"
#include "quadform/plant/quadrotor.hpp"
#include "quadform/plant/sensors.hpp"
#include "quadform/plant/truth.hpp"
#include "quadform/plant/wind.hpp"
#include "quadform/detail/random.hpp"

namespace quadform {
namespace bindings {

void bind_plant(py::module_& m) {
  using P = QuadrotorParams<double>;
  py::class_<P>(m, "QuadrotorParams", "Physical parameters (Table 1); the scenario section `plant`.")
      .def(py::init<>())
      .def_readwrite("mass", &P::mass, "[kg] (0, inf)")
      .def_readwrite("arm_length", &P::arm_length, "[m] (0, inf)")
      .def_readwrite("thrust_coefficient", &P::thrust_coefficient, "[N s^2] k_T (Table 1's k_r), (0, inf)")
      .def_readwrite("drag_torque_coefficient", &P::drag_torque_coefficient, "[N m s^2] k_d, (0, inf)")
      .def_readwrite("inertia_x", &P::inertia_x, "[kg m^2] (0, inf)")
      .def_readwrite("inertia_y", &P::inertia_y, "[kg m^2] (0, inf)")
      .def_readwrite("inertia_z", &P::inertia_z, "[kg m^2] (0, inf)")
      .def_readwrite("gravity", &P::gravity, "[m/s^2] (0, inf)")
      .def_readwrite("rotor_speed_min", &P::rotor_speed_min, "[rad/s] [0, rotor_speed_max)")
      .def_readwrite("rotor_speed_max", &P::rotor_speed_max, "[rad/s] (rotor_speed_min, inf)")
      .def("hover_rotor_speed", &P::hover_rotor_speed, "sqrt(m g / (4 k_T)) [rad/s].")
      .def("validate", [](const P& p) { return validation_to_python(p.validate()); });

  py::class_<GustParams<double>>(m, "GustParams", "Gusts (a_x, a_y, a_z) sign(sin(omega t)); section `disturbance`.")
      .def(py::init<>())
      .def_readwrite("gust_x", &GustParams<double>::gust_x, "[m/s^2] finite")
      .def_readwrite("gust_y", &GustParams<double>::gust_y, "[m/s^2] finite")
      .def_readwrite("gust_z", &GustParams<double>::gust_z, "[m/s^2] finite")
      .def_readwrite("gust_frequency", &GustParams<double>::gust_frequency, "[rad/s] [0, inf)")
      .def_readwrite("independent", &GustParams<double>::independent,
                     "true: each vehicle its own seeded phase of the square wave; false: every vehicle the same gust")
      .def("__call__", &GustParams<double>::operator(), py::arg("t"), "The acceleration disturbance at time t.")
      .def("validate", [](const GustParams<double>& p) { return validation_to_python(p.validate()); });

  using T = TruthParams<double>;
  py::class_<T>(m, "TruthParams", "Section `truth`: how each real vehicle differs from the nominal `plant`.")
      .def(py::init<>())
      .def_readwrite("mass_scale", &T::mass_scale, "true / nominal mass, (0, 100]")
      .def_readwrite("inertia_scale", &T::inertia_scale, "true / nominal J_x, J_y, J_z, each (0, 100]")
      .def_readwrite("thrust_coefficient_scale", &T::thrust_coefficient_scale, "true / nominal k_T, (0, 100]")
      .def_readwrite("drag_torque_coefficient_scale", &T::drag_torque_coefficient_scale, "true / nominal k_d, (0, 100]")
      .def_readwrite("arm_length_scale", &T::arm_length_scale, "true / nominal l, (0, 100]")
      .def_readwrite("spread", &T::spread, "each vehicle's factors uniform within +-spread (relative), [0, 1)")
      .def_readwrite("motor_time_constant", &T::motor_time_constant, "[s] first-order rotor lag, [0, 1]")
      .def_readwrite("drag", &T::drag, "[N s^2/m^2] body-frame quadratic drag c_x, c_y, c_z, each [0, 100]")
      .def_readwrite("dynamics", &T::dynamics, "\"paper\" (eq 5) | \"rigid_body\" (Newton-Euler, quaternion)")
      .def("validate", [](const T& p) { return validation_to_python(p.validate()); });

  using W = WindParams<double>;
  py::class_<W>(m, "WindParams", "Section `wind`: none, constant, or Dryden (MIL-F-8785C) turbulence on a mean.")
      .def(py::init<>())
      .def_readwrite("model", &W::model, "\"none\" | \"constant\" | \"dryden\"")
      .def_readwrite("mean", &W::mean, "[m/s] earth frame, each [-100, 100]")
      .def_readwrite("turbulence", &W::turbulence, "[m/s] sigma_w = 0.1 W_20 (light 0.77, moderate 1.54), [0, 10]")
      .def_readwrite("altitude", &W::altitude, "[m] of the Dryden scales, [3.048, 304.8]")
      .def("validate", [](const W& p) { return validation_to_python(p.validate()); });

  using Se = SensorParams<double>;
  py::class_<Se>(m, "SensorParams", "Section `sensors`: white onboard measurement noise, seeded by sim.seed.")
      .def(py::init<>())
      .def_readwrite("position_std", &Se::position_std, "[m] [0, 100]")
      .def_readwrite("velocity_std", &Se::velocity_std, "[m/s] [0, 100]")
      .def_readwrite("attitude_std_deg", &Se::attitude_std_deg, "[deg] [0, 100]")
      .def_readwrite("rate_std_deg", &Se::rate_std_deg, "[deg/s] [0, 100]")
      .def("validate", [](const Se& p) { return validation_to_python(p.validate()); });

  // The first n draws of a vehicle's stream, to cross-check the reference's (docs/algorithm.md section 6).
  auto stream_draws = [](long long seed, std::size_t vehicle, int purpose, std::size_t n, double (*draw)(detail::Stream&)) {
    if (purpose < 0 || purpose > 3) throw py::value_error("purpose = " + std::to_string(purpose) + " is out of range: allowed 0..3");
    detail::Stream s = detail::vehicle_stream(seed, vehicle, static_cast<detail::VehiclePurpose>(purpose));
    Eigen::VectorXd out(static_cast<Eigen::Index>(n));
    for (Eigen::Index j = 0; j < out.size(); ++j) out(j) = draw(s);
    return out;
  };
  m.def(
      "vehicle_stream_uniforms",
      [stream_draws](long long seed, std::size_t vehicle, int purpose, std::size_t n) {
        return stream_draws(seed, vehicle, purpose, n, [](detail::Stream& s) { return s.uniform(); });
      },
      py::arg("seed"), py::arg("vehicle"), py::arg("purpose"), py::arg("n"),
      "The first n uniforms of a vehicle's stream (purpose 0 truth, 1 gust phase, 2 wind, 3 sensors): the portable "
      "SplitMix64 of docs/algorithm.md section 6, to cross-check the reference.");
  m.def(
      "vehicle_stream_normals",
      [stream_draws](long long seed, std::size_t vehicle, int purpose, std::size_t n) {
        return stream_draws(seed, vehicle, purpose, n, [](detail::Stream& s) { return s.normal(); });
      },
      py::arg("seed"), py::arg("vehicle"), py::arg("purpose"), py::arg("n"),
      "The first n normals of a vehicle's stream (purpose 0 truth, 1 gust phase, 2 wind, 3 sensors): Phi^-1 by AS 241 "
      "of one output each (docs/algorithm.md section 6), to cross-check the reference bit for bit.");

  py::class_<Mixer<double>>(m, "Mixer", "Rotor mixing of eq 6 (erratum 1) and its clamped inverse.")
      .def(py::init([](const P& p) {
             raise_if_invalid(p.validate(), "plant.");
             return Mixer<double>(p);
           }),
           py::arg("params"))
      .def(
          "wrench", [](const Mixer<double>& mx, const RotorSpeeds<double>& w) { return mx.wrench(w); },
          py::arg("rotor_speed"), "(F, tau_phi, tau_theta, tau_psi) of eq 6.")
      .def(
          "rotor_speeds",
          [](const Mixer<double>& mx, const Wrench<double>& u) {
            bool sat = false;
            const RotorSpeeds<double> w = mx.rotor_speeds(u, &sat);
            return py::make_tuple(w, sat);
          },
          py::arg("wrench"), "Inverse of eq 6 with the rotor limits: (rotor speeds, saturated).")
      .def_property_readonly("matrix", &Mixer<double>::matrix);

  py::class_<Quadrotor<double>>(m, "Quadrotor", "The 12-state model of eq 5.")
      .def(py::init([](const P& p) {
             raise_if_invalid(p.validate(), "plant.");
             return Quadrotor<double>(p);
           }),
           py::arg("params"))
      .def(
          "derivative",
          [](const Quadrotor<double>& q, const State12<double>& s, const Wrench<double>& u,
             const Vector3<double>& d) { return q.derivative(s, u, d); },
          py::arg("state"), py::arg("wrench"), py::arg("disturbance") = Vector3<double>::Zero().eval(),
          "Eq 5: the state derivative for wrench (F, tau) and acceleration disturbance d.")
      .def(
          "integrate",
          [](const Quadrotor<double>& q, State12<double> s, const RotorSpeeds<double>& w, double t, double period,
             int substeps, const std::optional<GustParams<double>>& gust) {
            if (!(period > 0.0 && std::isfinite(period))) {
              throw py::value_error("period = " + detail::num(period) + " is out of range: allowed (0, inf)");
            }
            if (!std::isfinite(t)) throw py::value_error("t = " + detail::num(t) + " must be a finite number");
            if (substeps < 1) throw py::value_error("substeps = " + std::to_string(substeps) + " must be >= 1");
            q.integrate(s, w, t, period, substeps, gust.value_or(GustParams<double>{0.0, 0.0, 0.0, 0.0}));
            return s;
          },
          py::arg("state"), py::arg("rotor_speed"), py::arg("t"), py::arg("period"), py::arg("substeps") = 1,
          py::arg("gust") = py::none(),
          "RK4 over one period with the rotor speeds held; returns the new state. gust: None, no gust.");
}

}  // namespace bindings
}  // namespace quadform
