// Physical parameters of one quadrotor (paper Table 1).
#pragma once

#include <cmath>
#include <string>

#include "quadform/detail/validate.hpp"

namespace quadform {

/// Defaults are Table 1 of the paper. Rotor limits are not in the paper (docs/algorithm.md section 2).
template <typename Scalar>
struct QuadrotorParams {
  Scalar mass{Scalar(1.0)};                        ///< [kg] m, (0, inf)
  Scalar arm_length{Scalar(0.24)};                 ///< [m] l, (0, inf)
  Scalar thrust_coefficient{Scalar(5.5e-5)};       ///< [N s^2] k_T (Table 1's k_r, erratum 1), (0, inf)
  Scalar drag_torque_coefficient{Scalar(1.1e-6)};  ///< [N m s^2] k_d (Table 1 prints m s^-2), (0, inf)
  Scalar inertia_x{Scalar(8e-3)};                  ///< [kg m^2] J_x, (0, inf)
  Scalar inertia_y{Scalar(8e-3)};                  ///< [kg m^2] J_y, (0, inf)
  Scalar inertia_z{Scalar(1.4e-2)};                ///< [kg m^2] J_z, (0, inf)
  Scalar gravity{Scalar(9.81)};                    ///< [m/s^2] g, (0, inf)
  Scalar rotor_speed_min{Scalar(0)};               ///< [rad/s] [0, rotor_speed_max)
  Scalar rotor_speed_max{Scalar(350)};             ///< [rad/s] (rotor_speed_min, inf); 2.75 g with Table 1

  /// A vehicle that can be simulated: every quantity in its range. A real vehicle may be too heavy to fly (the
  /// truth world draws such ones); the mixer and the plant take it.
  Validation validate_physical() const {
    detail::Checker c;
    c.positive("mass", mass).positive("arm_length", arm_length).positive("thrust_coefficient", thrust_coefficient);
    c.positive("drag_torque_coefficient", drag_torque_coefficient);
    c.positive("inertia_x", inertia_x).positive("inertia_y", inertia_y).positive("inertia_z", inertia_z);
    c.positive("gravity", gravity).non_negative("rotor_speed_min", rotor_speed_min);
    c.in_range("rotor_speed_max", rotor_speed_max, double(rotor_speed_min), INFINITY, true, true);
    return c.result();
  }

  /// A vehicle a controller can be designed for: physical, and its rotors can carry its weight and let it descend.
  Validation validate() const {
    detail::Checker c;
    c.adopt(validate_physical());
    if (c.ok()) {  // feasibility: the rotors must be able to carry the weight, and to let the vehicle descend
      const double hover = double(hover_rotor_speed());
      const auto at = [&] {
        return " sqrt(m g / (4 k_T)) = " + detail::num(hover) + " rad/s (with mass = " + detail::num(double(mass)) +
               ", gravity = " + detail::num(double(gravity)) +
               ", thrust_coefficient = " + detail::num(double(thrust_coefficient)) + ")";
      };
      c.require(hover < double(rotor_speed_max), "rotor_speed_max", [&] {
        return "= " + detail::num(double(rotor_speed_max)) + " is below the hover speed" + at() +
               ": the vehicle cannot carry its weight";
      });
      c.require(hover > double(rotor_speed_min), "rotor_speed_min", [&] {
        return "= " + detail::num(double(rotor_speed_min)) + " is above the hover speed" + at() +
               ": the vehicle cannot descend";
      });
    }
    return c.result();
  }

  /// Rotor speed at which four rotors carry the weight: sqrt(m g / (4 k_T)), 211.2 rad/s with Table 1.
  Scalar hover_rotor_speed() const { return std::sqrt(mass * gravity / (Scalar(4) * thrust_coefficient)); }
};

using QuadrotorParamsd = QuadrotorParams<double>;
using QuadrotorParamsf = QuadrotorParams<float>;

}  // namespace quadform
