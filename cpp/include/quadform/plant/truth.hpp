// How each real vehicle differs from the nominal one the controller is designed for (section `truth` of a
// scenario; docs/algorithm.md section 6).
#pragma once

#include <string>

#include "quadform/detail/random.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

/// Which equations of motion the true vehicle follows.
enum class Dynamics { kPaper, kRigidBody };

namespace detail {
/// The ranges of the motor lag and the drag, the same for the truth world's section and for one drawn vehicle.
template <typename Scalar>
void check_motor_and_drag(Checker& c, Scalar motor_time_constant, const Vector3<Scalar>& drag) {
  c.in_range("motor_time_constant", motor_time_constant, 0.0, 1.0, false, false);
  static const char* drags[3] = {"drag[0]", "drag[1]", "drag[2]"};
  for (int a = 0; a < 3; ++a) c.in_range(drags[a], drag(a), 0.0, 100.0, false, false);
}
}  // namespace detail

/// The truth: factors on the nominal `[plant]`, their spread between vehicles, motors, drag, dynamics. The
/// defaults are the paper's ideal world (the truth is the model).
template <typename Scalar>
struct TruthParams {
  Scalar mass_scale{1};                                   ///< true / nominal mass, (0, 100]
  Vector3<Scalar> inertia_scale{Vector3<Scalar>::Ones()};  ///< true / nominal J_x, J_y, J_z, each (0, 100]
  Scalar thrust_coefficient_scale{1};                     ///< true / nominal k_T, (0, 100]
  Scalar drag_torque_coefficient_scale{1};                ///< true / nominal k_d, (0, 100]
  Scalar arm_length_scale{1};                             ///< true / nominal l, (0, 100]
  Scalar spread{0};  ///< each vehicle's factors drawn uniformly within +-spread (relative) of the scales, [0, 1)
  /// [s] first-order lag of each rotor speed, [0, 1]; 0: none. Resolved by the plant's RK4 stages, so a lag
  /// much shorter than a sub-step is only as accurate as the integrator (docs/algorithm.md section 6).
  Scalar motor_time_constant{0};
  Vector3<Scalar> drag{Vector3<Scalar>::Zero()};  ///< [N s^2/m^2] body-frame quadratic drag c_x, c_y, c_z, [0, 100]
  std::string dynamics{"paper"};                   ///< "paper" (eq 5 as printed) | "rigid_body" (Newton-Euler)

  Validation validate() const {
    detail::Checker c;
    c.in_range("mass_scale", mass_scale, 0.0, 100.0, true, false);
    static const char* axes[3] = {"inertia_scale[0]", "inertia_scale[1]", "inertia_scale[2]"};
    for (int a = 0; a < 3; ++a) c.in_range(axes[a], inertia_scale(a), 0.0, 100.0, true, false);
    c.in_range("thrust_coefficient_scale", thrust_coefficient_scale, 0.0, 100.0, true, false);
    c.in_range("drag_torque_coefficient_scale", drag_torque_coefficient_scale, 0.0, 100.0, true, false);
    c.in_range("arm_length_scale", arm_length_scale, 0.0, 100.0, true, false);
    c.in_range("spread", spread, 0.0, 1.0, false, true);
    detail::check_motor_and_drag(c, motor_time_constant, drag);
    c.require(dynamics == "paper" || dynamics == "rigid_body", "dynamics", [&] {
      return "= \"" + dynamics + "\" is not one of: \"paper\", \"rigid_body\"";
    });
    return c.result();
  }

  Dynamics dynamics_kind() const noexcept { return dynamics == "rigid_body" ? Dynamics::kRigidBody : Dynamics::kPaper; }
};

/// One real vehicle: its physical parameters and the rest of its truth.
template <typename Scalar>
struct VehicleTruth {
  QuadrotorParams<Scalar> params{};
  Scalar motor_time_constant{0};
  Vector3<Scalar> drag{Vector3<Scalar>::Zero()};
  Dynamics dynamics{Dynamics::kPaper};

  /// Physical (`params.validate_physical`: it may be too heavy to fly), a motor lag and drag in range.
  Validation validate() const {
    detail::Checker c;
    c.nested("params", params.validate_physical());
    detail::check_motor_and_drag(c, motor_time_constant, drag);
    return c.result();
  }
};

/// Vehicle i's truth, drawn from its truth stream (seven uniforms: mass, J_x, J_y, J_z, k_T, k_d, l), each
/// factor `scale (1 + spread (2 u - 1))`; gravity and the rotor limits stay nominal.
template <typename Scalar>
VehicleTruth<Scalar> draw_vehicle_truth(const QuadrotorParams<Scalar>& nominal, const TruthParams<Scalar>& t,
                                        long long seed, std::size_t vehicle) noexcept {
  detail::Stream s = detail::vehicle_stream(seed, vehicle, detail::VehiclePurpose::kTruth);
  const Scalar spread = t.spread;
  auto factor = [&](Scalar scale) { return scale * (Scalar(1) + spread * (Scalar(2) * Scalar(s.uniform()) - Scalar(1))); };
  VehicleTruth<Scalar> v;
  v.params = nominal;
  v.params.mass = nominal.mass * factor(t.mass_scale);
  v.params.inertia_x = nominal.inertia_x * factor(t.inertia_scale(0));
  v.params.inertia_y = nominal.inertia_y * factor(t.inertia_scale(1));
  v.params.inertia_z = nominal.inertia_z * factor(t.inertia_scale(2));
  v.params.thrust_coefficient = nominal.thrust_coefficient * factor(t.thrust_coefficient_scale);
  v.params.drag_torque_coefficient = nominal.drag_torque_coefficient * factor(t.drag_torque_coefficient_scale);
  v.params.arm_length = nominal.arm_length * factor(t.arm_length_scale);
  v.motor_time_constant = t.motor_time_constant;
  v.drag = t.drag;
  v.dynamics = t.dynamics_kind();
  return v;
}

}  // namespace quadform
