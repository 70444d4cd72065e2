// Inner loop: back-stepping on altitude and attitude (eq 26-31) with one 3rd-order ESO per channel (eq 27).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "quadform/adrc/eso3.hpp"
#include "quadform/control/tracking_params.hpp"
#include "quadform/detail/attitude_trig.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

/// An arranged reference of one inner channel: value, derivative, second derivative.
template <typename Value>
struct ChannelReference {
  Value value{0.0}, rate{0.0}, acceleration{0.0};
};

/// `Value` is the state's type: Scalar, or Lanes<N> for N vehicles with the same gains (simd/lanes.hpp).
template <typename Scalar, typename Value = Scalar>
class InnerLoop {
 public:
  enum Channel : int { kChZ = 0, kChPhi, kChTheta, kChPsi };

  /// Keeps the previous configuration and returns the error if `p` (at control period h), `plant` or
  /// `yaw_rate_max` is invalid.
  /// `yaw_rate_max` [rad/s] limits the yaw-rate reference r_d of the back-stepping law (documented saturation).
  Validation configure(const InnerLoopParams<Scalar>& p, const QuadrotorParams<Scalar>& plant, Scalar h,
                 Scalar yaw_rate_max = std::numeric_limits<Scalar>::infinity()) {
    detail::Checker check;
    check.adopt(p.validate(h)).nested("plant", plant.validate()).positive_or_off("yaw_rate_max", yaw_rate_max);
    if (!check.ok()) return check.result();
    p_ = p;
    plant_ = plant;
    yaw_rate_max_ = yaw_rate_max;
    for (auto& e : eso_) e = Eso3<Scalar, Value>(p.eso(h));
    return std::nullopt;
  }

  void reset(const State12<Value>& s) noexcept {
    eso_[kChZ].reset(s(kZ), s(kW));
    eso_[kChPhi].reset(s(kPhi), s(kP));
    eso_[kChTheta].reset(s(kTheta), s(kQ));
    eso_[kChPsi].reset(s(kPsi), s(kR));
  }

  /// The bracket of eq 31's first row: the vertical specific force [m/s^2] that back-stepping asks for.
  ///
  /// @note Erratum 6: eq 31 writes both `(z' - z_d')` and `(w - w_d)`; `z' = w` is the measured rate and
  ///       `w_d = -k_z1 e1 + z_d'` is the virtual control of eq 29, which is the law that makes eq 32 hold.
  Value vertical_acceleration(const State12<Value>& s, const ChannelReference<Value>& z,
                              bool use_eso) const noexcept {
    return channel_law(Value(s(kZ) - z.value), s(kW), z, p_.k_z1, p_.k_z2) + plant_.gravity -
           (use_eso ? eso_[kChZ].z3() : Value(Scalar(0)));
  }

  /// Eq 31, rows 2-4: torques for the arranged attitude references. The yaw error is wrapped to (-pi, pi].
  Vector3<Value> torques(const State12<Value>& s, const ChannelReference<Value>& phi,
                         const ChannelReference<Value>& theta, const ChannelReference<Value>& psi,
                         bool use_eso) const noexcept {
    const Scalar ix = plant_.inertia_x, iy = plant_.inertia_y, iz = plant_.inertia_z;
    const Value p = s(kP), q = s(kQ), r = s(kR);
    const auto sigma = [&](int ch) { return use_eso ? eso_[ch].z3() : Value(Scalar(0)); };
    Vector3<Value> tau;
    tau(0) = ix * ((iz - iy) / ix * q * r - sigma(kChPhi) +
                   channel_law(Value(s(kPhi) - phi.value), p, phi, p_.k_phi1, p_.k_phi2));
    tau(1) = iy * ((ix - iz) / iy * p * r - sigma(kChTheta) +
                   channel_law(Value(s(kTheta) - theta.value), q, theta, p_.k_theta1, p_.k_theta2));
    tau(2) = iz * ((iy - ix) / iz * p * q - sigma(kChPsi) +
                   channel_law(simd::wrap_angle(Value(s(kPsi) - psi.value)), r, psi, p_.k_psi1, p_.k_psi2,
                               yaw_rate_max_));
    return tau;
  }

  /// Eq 27 for each channel, fed the measured state and the wrench actually applied (erratum 3: the z input
  /// gain is cos(theta) cos(phi) / m; the paper prints it inverted).
  void update_observers(const State12<Value>& s, const detail::AttitudeTrig<Value>& trig,
                        const Wrench<Value>& applied) noexcept {
    const Wrench<Value> b = known_inputs(s, trig, applied, plant_);
    eso_[kChZ].step(s(kZ), b(0));
    eso_[kChPhi].step(s(kPhi), b(1));
    eso_[kChTheta].step(s(kTheta), b(2));
    eso_[kChPsi].step(s(kPsi), b(3));
  }

  /// The known input terms of the z, phi, theta, psi observers (eq 26-27, erratum 3): the modelled part of each
  /// output's second derivative on the applied wrench and the measured state (also the linear ADRC's, section 7).
  static Wrench<Value> known_inputs(const State12<Value>& s, const detail::AttitudeTrig<Value>& trig,
                                    const Wrench<Value>& applied, const QuadrotorParams<Scalar>& plant) noexcept {
    const Scalar ix = plant.inertia_x, iy = plant.inertia_y, iz = plant.inertia_z;
    const Value p = s(kP), q = s(kQ), r = s(kR);
    Wrench<Value> b;
    b << -plant.gravity + trig.tilt_cos() * applied(0) / plant.mass, (iy - iz) / ix * q * r + applied(1) / ix,
        (iz - ix) / iy * p * r + applied(2) / iy, (ix - iy) / iz * p * q + applied(3) / iz;
    return b;
  }

  const Eso3<Scalar, Value>& eso(Channel ch) const noexcept { return eso_[ch]; }
  /// Where `m`, the observers of `other` (a loop with the same gains).
  void keep_where(const simd::Mask<Value>& m, const InnerLoop& other) noexcept {
    for (int i = 0; i < 4; ++i) eso_[i].keep_where(m, other.eso_[i]);
  }

 private:
  /// The common part of eq 31: x_d'' - e1 - k1 (rate - x_d') - k2 (rate - rate_d), rate_d = -k1 e1 + x_d'
  /// (clamped to +-rate_limit).
  static Value channel_law(const Value& e1, const Value& rate, const ChannelReference<Value>& ref, Scalar k1,
                           Scalar k2, Scalar rate_limit = std::numeric_limits<Scalar>::infinity()) noexcept {
    const Value rate_d = simd::min(Value(rate_limit), simd::max(Value(-rate_limit), Value(-k1 * e1 + ref.rate)));
    return ref.acceleration - e1 - k1 * (rate - ref.rate) - k2 * (rate - rate_d);
  }

  InnerLoopParams<Scalar> p_{};
  QuadrotorParams<Scalar> plant_{};
  Scalar yaw_rate_max_{std::numeric_limits<Scalar>::infinity()};
  Eso3<Scalar, Value> eso_[4]{};
};

}  // namespace quadform
