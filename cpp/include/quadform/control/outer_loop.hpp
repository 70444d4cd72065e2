// Outer position loop: dynamic inversion (eq 21-24) with one ESO per horizontal channel (eq 23).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "quadform/adrc/eso2.hpp"
#include "quadform/control/tracking_params.hpp"
#include "quadform/detail/attitude_trig.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

/// Arranged horizontal references: position, velocity and acceleration for x and y.
template <typename Value>
struct HorizontalReference {
  Eigen::Matrix<Value, 2, 1> position, velocity, acceleration;
};

/// `Value` is the state's type: Scalar, or Lanes<N> for N vehicles with the same gains (simd/lanes.hpp).
template <typename Scalar, typename Value = Scalar>
class OuterLoop {
 public:
  using Vector2 = Eigen::Matrix<Value, 2, 1>;

  /// Keeps the previous configuration and returns the error if `p` is invalid at control period h.
  Validation configure(const OuterLoopParams<Scalar>& p, Scalar h) {
    if (auto err = p.validate(h)) return err;
    p_ = p;
    eso_x_ = Eso2<Scalar, Value>(p.eso(h));
    eso_y_ = Eso2<Scalar, Value>(p.eso(h));
    return std::nullopt;
  }

  void reset(const State12<Value>& s) noexcept {
    eso_x_.reset(s(kU));
    eso_y_.reset(s(kV));
  }

  /// G1(psi) of eq 22: (u', v') = G1 (U1, U2) + Delta f.
  static Eigen::Matrix<Value, 2, 2> g1(const Value& spsi, const Value& cpsi) noexcept {
    Eigen::Matrix<Value, 2, 2> g;
    g << spsi, cpsi, -cpsi, spsi;
    return g;
  }

  /// Eq 24: U = G1^-1 (nu - z2), nu = x_d'' - k1 (x' - x_d') - k2 (x - x_d). G1^-1 = G1^T since |G1| = 1.
  Vector2 virtual_control(const State12<Value>& s, const detail::AttitudeTrig<Value>& trig,
                          const HorizontalReference<Value>& ref, bool use_eso) const noexcept {
    Vector2 nu;
    nu(0) = ref.acceleration(0) - p_.k_x1 * (s(kU) - ref.velocity(0)) - p_.k_x2 * (s(kX) - ref.position(0));
    nu(1) = ref.acceleration(1) - p_.k_y1 * (s(kV) - ref.velocity(1)) - p_.k_y2 * (s(kY) - ref.position(1));
    if (use_eso) nu -= disturbance();
    return g1(trig.spsi, trig.cpsi).transpose() * nu;
  }

  /// The known input of the x and y observers: eq 21 evaluated on the applied thrust and the measured attitude,
  /// rotated by G1 (docs/algorithm.md section 3, step 9; also the linear ADRC's, section 7).
  static Vector2 known_input(const detail::AttitudeTrig<Value>& trig, const Value& applied_thrust,
                             Scalar mass) noexcept {
    const Vector2 u_applied(applied_thrust * trig.sphi / mass, applied_thrust * trig.sth * trig.cphi / mass);
    return g1(trig.spsi, trig.cpsi) * u_applied;
  }

  /// Eq 23 for x and y, fed the measured velocity and the known input.
  void update_observers(const State12<Value>& s, const detail::AttitudeTrig<Value>& trig,
                        const Value& applied_thrust, Scalar mass) noexcept {
    const Vector2 b = known_input(trig, applied_thrust, mass);
    eso_x_.step(s(kU), b(0));
    eso_y_.step(s(kV), b(1));
  }

  Vector2 disturbance() const noexcept { return Vector2(eso_x_.z2(), eso_y_.z2()); }
  const Eso2<Scalar, Value>& eso_x() const noexcept { return eso_x_; }
  const Eso2<Scalar, Value>& eso_y() const noexcept { return eso_y_; }
  /// Where `m`, the observers of `other` (a loop with the same gains).
  void keep_where(const simd::Mask<Value>& m, const OuterLoop& other) noexcept {
    eso_x_.keep_where(m, other.eso_x_);
    eso_y_.keep_where(m, other.eso_y_);
  }

 private:
  OuterLoopParams<Scalar> p_{};
  Eso2<Scalar, Value> eso_x_{}, eso_y_{};
};

}  // namespace quadform
