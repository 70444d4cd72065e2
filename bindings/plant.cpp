// Bindings of the plant/ layer: parameters, eq 6 mixing, eq 5 dynamics and its integrator, gusts.
#include <pybind11/eigen.h>

#include "common.hpp"
#include "quadform/plant/gust.hpp"
#include "quadform/plant/mixer.hpp"
#include "quadform/plant/quadrotor.hpp"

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
      .def("__call__", &GustParams<double>::operator(), py::arg("t"), "The acceleration disturbance at time t.")
      .def("validate", [](const GustParams<double>& p) { return validation_to_python(p.validate()); });

  py::class_<Mixer<double>>(m, "Mixer", "Rotor mixing of eq 6 (erratum 1) and its clamped inverse.")
      .def(py::init([](const P& p) {
             raise_if_invalid(p.validate(), "plant.");
             return Mixer<double>(p);
           }),
           py::arg("params"))
      .def("wrench", &Mixer<double>::wrench, py::arg("rotor_speed"), "(F, tau_phi, tau_theta, tau_psi) of eq 6.")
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
             int substeps, const GustParams<double>& gust) {
            if (!(period > 0.0)) throw py::value_error("period = " + std::to_string(period) + " must be > 0");
            if (substeps < 1) throw py::value_error("substeps = " + std::to_string(substeps) + " must be >= 1");
            q.integrate(s, w, t, period, substeps, gust);
            return s;
          },
          py::arg("state"), py::arg("rotor_speed"), py::arg("t"), py::arg("period"), py::arg("substeps") = 1,
          py::arg("gust") = GustParams<double>{0.0, 0.0, 0.0, 0.0},
          "RK4 over one period with the rotor speeds held; returns the new state.");
}

}  // namespace bindings
}  // namespace quadform
