// Rotor mixing of paper eq 6 and its saturated inverse.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/LU>

#include "quadform/detail/validate.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"
#include "quadform/simd/lanes.hpp"

namespace quadform {

/// Maps squared rotor speeds to the wrench (F, tau_phi, tau_theta, tau_psi) and back.
///
/// @note Paper eq 6, erratum 1: the first row prints `l k_T`, which has the unit of a torque; thrust is
///       `F = k_T sum(w_i^2)`. Rows 2-4 are as printed: `tau_phi = l k_T (w4^2 - w2^2)`,
///       `tau_theta = l k_T (w1^2 - w3^2)`, `tau_psi = k_d (w1^2 - w2^2 + w3^2 - w4^2)`.
template <typename Scalar>
class Mixer {
 public:
  using Matrix4 = Eigen::Matrix<Scalar, 4, 4>;

  Mixer() { configure(QuadrotorParams<Scalar>{}); }
  explicit Mixer(const QuadrotorParams<Scalar>& p) { configure(p); }

  /// Keeps the previous configuration and returns the error if `p` is not physical (validate_physical: a vehicle
  /// too heavy for its rotors is mixed all the same).
  Validation configure(const QuadrotorParams<Scalar>& p) {
    if (auto err = p.validate_physical()) return err;
    const Scalar kt = p.thrust_coefficient;
    const Scalar lkt = p.arm_length * kt;
    const Scalar kd = p.drag_torque_coefficient;
    const Scalar z = Scalar(0);
    m_ << kt, kt, kt, kt,  //
        z, -lkt, z, lkt,    //
        lkt, z, -lkt, z,    //
        kd, -kd, kd, -kd;
    m_inv_ = m_.inverse();
    w2_min_ = p.rotor_speed_min * p.rotor_speed_min;
    w2_max_ = p.rotor_speed_max * p.rotor_speed_max;
    return std::nullopt;
  }

  /// Eq 6: wrench from rotor speeds (of one vehicle, or of N in Lanes<N>).
  template <typename Derived>
  Wrench<typename Derived::Scalar> wrench(const Eigen::MatrixBase<Derived>& w) const noexcept {
    const RotorSpeeds<typename Derived::Scalar> speeds = w;
    return m_ * speeds.cwiseAbs2();
  }

  /// Inverse of eq 6 with each squared speed clamped to [w_min^2, w_max^2] (documented saturation).
  /// `saturated`, when given, tells whether any rotor hit a limit; `defined`, whether every squared speed was
  /// a number before the clamp (a NaN, from a non-finite wrench or an overflow, gives w_min there and false:
  /// such a command is not to be trusted, TrackingController then uses its safe command). For N vehicles in
  /// Lanes<N>, the flags are lane by lane.
  template <typename Value>
  RotorSpeeds<Value> rotor_speeds(const Wrench<Value>& u, simd::Mask<Value>* saturated = nullptr,
                                  simd::Mask<Value>* defined = nullptr) const noexcept {
    const Wrench<Value> w2 = m_inv_ * u;
    RotorSpeeds<Value> w;
    simd::Mask<Value> sat(false), number(true);
    for (int i = 0; i < 4; ++i) {
      const Value v = w2(i);
      const simd::Mask<Value> low = !(v >= Value(w2_min_));  // also catches NaN
      const simd::Mask<Value> high = v > Value(w2_max_);
      number &= !(v != v);
      sat |= low | high;
      w(i) = simd::sqrt(simd::select(low, Value(w2_min_), simd::select(high, Value(w2_max_), v)));
    }
    if (saturated) *saturated = sat;
    if (defined) *defined = number;
    return w;
  }

  /// The safe command: every rotor at the hover speed, clamped into [w_min, w_max] (finite for valid
  /// parameters, whatever the hover speed).
  static RotorSpeeds<Scalar> safe_rotor_speeds(const QuadrotorParams<Scalar>& p) noexcept {
    const Scalar hover = p.hover_rotor_speed();
    const Scalar w = std::isnan(hover) ? p.rotor_speed_min
                                       : std::min(p.rotor_speed_max, std::max(p.rotor_speed_min, hover));
    return RotorSpeeds<Scalar>::Constant(w);
  }

  const Matrix4& matrix() const noexcept { return m_; }

 private:
  Matrix4 m_{Matrix4::Zero()};  // zero until configured with valid parameters
  Matrix4 m_inv_{Matrix4::Zero()};
  Scalar w2_min_{0}, w2_max_{0};
};

using Mixerd = Mixer<double>;
using Mixerf = Mixer<float>;

}  // namespace quadform
