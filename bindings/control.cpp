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

  using L = LadrcParams<double>;
  py::class_<L>(m, "LadrcParams",
                "Linear ADRC (Gao 2003) bandwidths [rad/s], all (0, inf) (section `control.ladrc`; docs/algorithm.md "
                "section 7). Observers: beta = (3 w_o, 3 w_o^2, w_o^3), stable for h w_o < 2; laws: kp = w_c^2, "
                "kd = 2 w_c.")
      .def(py::init<>())
      .def_readwrite("omega_c_xy", &L::omega_c_xy, "[rad/s] x, y controller bandwidth")
      .def_readwrite("omega_o_xy", &L::omega_o_xy, "[rad/s] x, y observer bandwidth")
      .def_readwrite("omega_c_z", &L::omega_c_z, "[rad/s] altitude controller bandwidth")
      .def_readwrite("omega_o_z", &L::omega_o_z, "[rad/s] altitude observer bandwidth")
      .def_readwrite("omega_c_att", &L::omega_c_att, "[rad/s] phi, theta controller bandwidth")
      .def_readwrite("omega_o_att", &L::omega_o_att, "[rad/s] phi, theta observer bandwidth")
      .def_readwrite("omega_c_psi", &L::omega_c_psi, "[rad/s] psi controller bandwidth")
      .def_readwrite("omega_o_psi", &L::omega_o_psi, "[rad/s] psi observer bandwidth");

  using P = PidParams<double>;
  py::class_<P>(m, "PidParams",
                "PX4-style cascade: position P, velocity PID, attitude P, rate PID (section `control.pid`; "
                "docs/algorithm.md section 7).")
      .def(py::init<>())
      .def_readwrite("kp_pos_xy", &P::kp_pos_xy, "[1/s] position P, x and y, (0, inf)")
      .def_readwrite("kp_pos_z", &P::kp_pos_z, "[1/s] position P, z, (0, inf)")
      .def_readwrite("kp_vel_xy", &P::kp_vel_xy, "[1/s] velocity P, x and y, (0, inf)")
      .def_readwrite("kp_vel_z", &P::kp_vel_z, "[1/s] velocity P, z, (0, inf)")
      .def_readwrite("ki_vel_xy", &P::ki_vel_xy, "[1/s^2] velocity I, x and y, [0, inf)")
      .def_readwrite("ki_vel_z", &P::ki_vel_z, "[1/s^2] velocity I, z, [0, inf)")
      .def_readwrite("kd_vel_xy", &P::kd_vel_xy, "[1] velocity D on the measurement, x and y, [0, inf)")
      .def_readwrite("kd_vel_z", &P::kd_vel_z, "[1] velocity D on the measurement, z, [0, inf)")
      .def_readwrite("vel_int_max", &P::vel_int_max, "[m/s^2] velocity integrator limit, [0, inf)")
      .def_readwrite("kp_att", &P::kp_att, "[1/s] attitude P, phi and theta, (0, inf)")
      .def_readwrite("kp_yaw", &P::kp_yaw, "[1/s] attitude P, psi, (0, inf)")
      .def_readwrite("rate_max_deg", &P::rate_max_deg, "[deg/s] phi, theta rate setpoint limit, (0, inf]")
      .def_readwrite("kp_rate_rp", &P::kp_rate_rp, "[1/s] rate P, p and q, (0, inf)")
      .def_readwrite("kp_rate_yaw", &P::kp_rate_yaw, "[1/s] rate P, r, (0, inf)")
      .def_readwrite("ki_rate_rp", &P::ki_rate_rp, "[1/s^2] rate I, p and q, [0, inf)")
      .def_readwrite("ki_rate_yaw", &P::ki_rate_yaw, "[1/s^2] rate I, r, [0, inf)")
      .def_readwrite("kd_rate_rp", &P::kd_rate_rp, "[1] rate D on the measurement, p and q, [0, inf)")
      .def_readwrite("kd_rate_yaw", &P::kd_rate_yaw, "[1] rate D on the measurement, r, [0, inf)")
      .def_readwrite("rate_int_max", &P::rate_int_max, "[rad/s^2] rate integrator limit, [0, inf)")
      .def_readwrite("d_cutoff_hz", &P::d_cutoff_hz, "[Hz] low-pass cut-off of every D term, (0, inf)");

  using G = GateParams<double>;
  py::class_<G>(m, "GateParams",
                "The measurement gate (section `control.gate`; docs/algorithm.md section 3, step 0; not in the paper): "
                "a measured component whose innovation against a one-step prediction exceeds its gate is replaced "
                "by the prediction. Every gate (0, inf], inf: off.")
      .def(py::init<>())
      .def_readwrite("position", &G::position, "[m] gate of x, y, z")
      .def_readwrite("angle_deg", &G::angle_deg, "[deg] gate of phi, theta, psi")
      .def_readwrite("acceleration", &G::acceleration, "[m/s^2] gate of u, v, w is h times this")
      .def_readwrite("angular_acceleration_deg", &G::angular_acceleration_deg,
                     "[deg/s^2] gate of p, q, r is h times this")
      .def_readwrite("reinit_after", &G::reinit_after,
                     "[steps] rejections in a row after which the measurement is accepted and the observers "
                     "re-initialised, [1, 1000000]");

  using C = TrackingControllerParams<double>;
  py::class_<C>(m, "TrackingControllerParams", "Section `control` of a scenario.")
      .def(py::init<>())
      .def_readwrite("kind", &C::kind, "\"adrc\" (the paper's) | \"ladrc\" | \"pid\" (docs/algorithm.md section 7)")
      .def_readwrite("eso", &C::eso, "Use the ESO estimates (the paper's with/without ESO); no effect on pid.")
      .def_readwrite("tilt_max_deg", &C::tilt_max_deg, "[deg] commanded tilt limit, (0, 90)")
      .def_readwrite("yaw_rate_max_deg", &C::yaw_rate_max_deg, "[deg/s] yaw-rate reference limit, (0, inf]")
      .def_readwrite("td", &C::td)
      .def_readwrite("outer", &C::outer)
      .def_readwrite("inner", &C::inner)
      .def_readwrite("ladrc", &C::ladrc)
      .def_readwrite("pid", &C::pid)
      .def_readwrite("gate", &C::gate);

  py::class_<TrackingSetpoint<double>>(m, "TrackingSetpoint")
      .def(py::init<>())
      .def(py::init([](const Vector3<double>& pos, double yaw) { return TrackingSetpoint<double>{pos, yaw}; }),
           py::arg("position"), py::arg("yaw") = 0.0)
      .def_readwrite("position", &TrackingSetpoint<double>::position, "[m]")
      .def_readwrite("yaw", &TrackingSetpoint<double>::yaw, "[rad]")
      .def_readwrite("feedforward", &TrackingSetpoint<double>::feedforward,
                     "False (the default): position and yaw are setpoints the TDs arrange. True: position, velocity, "
                     "acceleration, yaw, yaw_rate and yaw_acceleration are a trajectory used as is (e.g. a formation "
                     "reference); the position and yaw TDs are bypassed.")
      .def_readwrite("velocity", &TrackingSetpoint<double>::velocity, "[m/s] fed forward only")
      .def_readwrite("acceleration", &TrackingSetpoint<double>::acceleration, "[m/s^2] fed forward only")
      .def_readwrite("yaw_rate", &TrackingSetpoint<double>::yaw_rate, "[rad/s] fed forward only")
      .def_readwrite("yaw_acceleration", &TrackingSetpoint<double>::yaw_acceleration, "[rad/s^2] fed forward only");

  using Out = TrackingOutput<double>;
  py::class_<Out>(m, "TrackingOutput")
      .def_readonly("rotor_speed", &Out::rotor_speed, "[rad/s] within the rotor limits")
      .def_readonly("wrench", &Out::wrench, "(F, tau_phi, tau_theta, tau_psi) applied")
      .def_readonly("attitude_ref", &Out::attitude_ref, "[rad] phi_d, theta_d (eq 25), psi_sp")
      .def_readonly("rate_ref", &Out::rate_ref, "[rad/s] arranged attitude rates")
      .def_readonly("saturated", &Out::saturated)
      .def_readonly("rejected", &Out::rejected,
                    "the measurement gate's rejections at this step: bit i set when state i was replaced by its "
                    "prediction")
      .def_readonly("reinitialised", &Out::reinitialised, "the observers were re-initialised at this step")
      .def_readonly("valid", &Out::valid,
                    "the command can be trusted; False: a non-finite input, no finite reset, or an internal "
                    "overflow, and the command is the safe one (hover speed within the rotor limits)");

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
      .def("reset", &TrackingController<double>::reset, py::arg("state"),
           "Reset at the state; False (nothing reset, every step then invalid until a finite reset) if it is not "
           "finite.")
      .def_property_readonly("initialised", &TrackingController<double>::initialised)
      .def("step", &TrackingController<double>::step, py::arg("state"), py::arg("setpoint"),
           "One control period; never raises. A non-finite input gives valid=False and the hover command.")
      .def_property_readonly("kind", [](const TrackingController<double>& c) { return c.params().kind; })
      .def_property_readonly("outer_disturbance", &TrackingController<double>::outer_disturbance,
                             "[m/s^2] estimated disturbance on (u', v'); zero for pid")
      .def_property_readonly("inner_disturbance", &TrackingController<double>::inner_disturbance,
                             "estimated disturbance on (z'', phi'', theta'', psi''); zero for pid");
}

}  // namespace bindings
}  // namespace quadform
