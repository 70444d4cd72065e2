// Bindings of the control/ layer: the gains of Table 1 and the tracking controller of one vehicle.
#include <pybind11/eigen.h>

#include "common.hpp"
#include "quadform/control/tracking_controller.hpp"

namespace quadform {
namespace bindings {

void bind_control(py::module_& m) {
  using Td = TdSetParams<double>;
  py::class_<Td>(m, "TdSetParams", "The TDs of Table 1 (section `control.td`).")
      .def(py::init<>())
      .def_readwrite("r_xy", &Td::r_xy, "[m/s^2] x, y position references, (0, inf)")
      .def_readwrite("r_z", &Td::r_z, "[m/s^2] z position reference, (0, inf)")
      .def_readwrite("r_xi", &Td::r_xi, "[rad/s^2] attitude-angle references, (0, inf)")
      .def_readwrite("r_omega", &Td::r_omega, "attitude-rate references, (0, inf)")
      .def_readwrite("h0", &Td::h0, "[s] filter factor, [control period, inf)");

  using O = OuterLoopParams<double>;
  py::class_<O>(m, "OuterLoopParams", "DI outer loop and its ESOs (section `control.outer`, eq 23-24).")
      .def(py::init<>())
      .def_readwrite("k_x1", &O::k_x1)
      .def_readwrite("k_x2", &O::k_x2)
      .def_readwrite("k_y1", &O::k_y1)
      .def_readwrite("k_y2", &O::k_y2)
      .def_readwrite("alpha", &O::alpha)
      .def_readwrite("delta", &O::delta)
      .def_readwrite("beta_01", &O::beta_01)
      .def_readwrite("beta_02", &O::beta_02);

  using I = InnerLoopParams<double>;
  py::class_<I>(m, "InnerLoopParams", "Back-stepping inner loop and its ESOs (section `control.inner`, eq 27-31).")
      .def(py::init<>())
      .def_readwrite("k_z1", &I::k_z1)
      .def_readwrite("k_z2", &I::k_z2)
      .def_readwrite("k_phi1", &I::k_phi1)
      .def_readwrite("k_phi2", &I::k_phi2)
      .def_readwrite("k_theta1", &I::k_theta1)
      .def_readwrite("k_theta2", &I::k_theta2)
      .def_readwrite("k_psi1", &I::k_psi1)
      .def_readwrite("k_psi2", &I::k_psi2)
      .def_readwrite("alpha_1", &I::alpha_1)
      .def_readwrite("alpha_2", &I::alpha_2)
      .def_readwrite("delta", &I::delta)
      .def_readwrite("beta_1", &I::beta_1)
      .def_readwrite("beta_2", &I::beta_2)
      .def_readwrite("beta_3", &I::beta_3);

  using C = TrackingControllerParams<double>;
  py::class_<C>(m, "TrackingControllerParams", "Section `control` of a scenario.")
      .def(py::init<>())
      .def_readwrite("eso", &C::eso, "Use the ESO estimates (the paper's with/without ESO).")
      .def_readwrite("tilt_max_deg", &C::tilt_max_deg, "[deg] commanded tilt limit, (0, 90)")
      .def_readwrite("yaw_rate_max_deg", &C::yaw_rate_max_deg, "[deg/s] yaw-rate reference limit, (0, inf]")
      .def_readwrite("td", &C::td)
      .def_readwrite("outer", &C::outer)
      .def_readwrite("inner", &C::inner);

  py::class_<TrackingSetpoint<double>>(m, "TrackingSetpoint")
      .def(py::init<>())
      .def(py::init([](const Vector3<double>& pos, double yaw) { return TrackingSetpoint<double>{pos, yaw}; }),
           py::arg("position"), py::arg("yaw") = 0.0)
      .def_readwrite("position", &TrackingSetpoint<double>::position, "[m]")
      .def_readwrite("yaw", &TrackingSetpoint<double>::yaw, "[rad]");

  using Out = TrackingOutput<double>;
  py::class_<Out>(m, "TrackingOutput")
      .def_readonly("rotor_speed", &Out::rotor_speed, "[rad/s] within the rotor limits")
      .def_readonly("wrench", &Out::wrench, "(F, tau_phi, tau_theta, tau_psi) applied")
      .def_readonly("attitude_ref", &Out::attitude_ref, "[rad] phi_d, theta_d (eq 25), psi_sp")
      .def_readonly("rate_ref", &Out::rate_ref, "[rad/s] arranged attitude rates")
      .def_readonly("saturated", &Out::saturated)
      .def_readonly("valid", &Out::valid);

  py::class_<TrackingController<double>>(m, "TrackingController", R"doc(Tracking controller of one vehicle.

Parameters
----------
plant : QuadrotorParams
control : TrackingControllerParams
control_period : float
    [s] h. A bad field raises ValueError naming its dotted path.
)doc")
      .def(py::init([](const QuadrotorParams<double>& plant, const C& p, double h) {
             TrackingController<double> c;
             raise_if_invalid(c.configure(plant, p, h));
             return c;
           }),
           py::arg("plant"), py::arg("control"), py::arg("control_period") = 0.01)
      .def("reset", &TrackingController<double>::reset, py::arg("state"))
      .def("step", &TrackingController<double>::step, py::arg("state"), py::arg("setpoint"),
           "One control period; never raises. A non-finite input gives valid=False and the hover command.")
      .def_property_readonly("outer_disturbance",
                             [](const TrackingController<double>& c) { return c.outer().disturbance(); })
      .def_property_readonly("inner_disturbance", [](const TrackingController<double>& c) {
        Wrench<double> d;
        for (int i = 0; i < 4; ++i) d(i) = c.inner().eso(static_cast<InnerLoop<double>::Channel>(i)).z3();
        return d;
      });
}

}  // namespace bindings
}  // namespace quadform
