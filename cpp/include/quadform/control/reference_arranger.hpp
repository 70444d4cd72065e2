// Where the tracking differentiators of Table 1 sit: they arrange the position and attitude references.
#pragma once

#include "quadform/adrc/tracking_differentiator.hpp"
#include "quadform/control/inner_loop.hpp"
#include "quadform/control/outer_loop.hpp"
#include "quadform/control/tracking_params.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

/// TDs with r_xy (x, y) and r_z (z) turn a position setpoint into position, velocity and acceleration
/// references (the TD's x1, x2 and fhan value). `Value`: Scalar, or Lanes<N> for N vehicles (simd/lanes.hpp).
template <typename Scalar, typename Value = Scalar>
class PositionArranger {
 public:
  /// Keeps the previous configuration and returns the error if `p` is invalid or h is not positive.
  Validation configure(const TdSetParams<Scalar>& p, Scalar h) {
    detail::Checker check;
    check.adopt(p.validate()).positive("h", h);
    if (!check.ok()) return check.result();
    td_[0] = TrackingDifferentiator<Scalar, Value>(p.td(p.r_xy, h));
    td_[1] = TrackingDifferentiator<Scalar, Value>(p.td(p.r_xy, h));
    td_[2] = TrackingDifferentiator<Scalar, Value>(p.td(p.r_z, h));
    return std::nullopt;
  }
  void reset(const State12<Value>& s) noexcept {
    for (int i = 0; i < 3; ++i) td_[i].reset(s(kX + i));
  }
  void step(const Vector3<Value>& position_sp) noexcept {
    for (int i = 0; i < 3; ++i) td_[i].step(position_sp(i));
  }
  /// A reference fed forward bypasses the TDs; they take its value, so that arranging later starts from it.
  void set(const Vector3<Value>& p, const Vector3<Value>& v, const Vector3<Value>& a) noexcept {
    for (int i = 0; i < 3; ++i) td_[i].set(p(i), v(i), a(i));
  }
  /// Where `m`, the TDs of `other` (an arranger with the same parameters).
  void keep_where(const simd::Mask<Value>& m, const PositionArranger& other) noexcept {
    for (int i = 0; i < 3; ++i) td_[i].keep_where(m, other.td_[i]);
  }
  HorizontalReference<Value> horizontal() const noexcept {
    HorizontalReference<Value> r;
    for (int i = 0; i < 2; ++i) {
      r.position(i) = td_[i].x1();
      r.velocity(i) = td_[i].x2();
      r.acceleration(i) = td_[i].acceleration();
    }
    return r;
  }
  ChannelReference<Value> vertical() const noexcept {
    return ChannelReference<Value>{td_[2].x1(), td_[2].x2(), td_[2].acceleration()};
  }

 private:
  TrackingDifferentiator<Scalar, Value> td_[3]{};
};

/// For each of phi_d, theta_d (eq 25) and psi_sp: a TD with r_xi gives the arranged angle and its rate, and a
/// TD with r_omega on that rate gives the angular-acceleration reference (its x2). `Value` as above.
template <typename Scalar, typename Value = Scalar>
class AttitudeArranger {
 public:
  /// Keeps the previous configuration and returns the error if `p` is invalid or h is not positive.
  Validation configure(const TdSetParams<Scalar>& p, Scalar h) {
    detail::Checker check;
    check.adopt(p.validate()).positive("h", h);
    if (!check.ok()) return check.result();
    for (int i = 0; i < 3; ++i) {
      angle_[i] = TrackingDifferentiator<Scalar, Value>(p.td(p.r_xi, h), /*wrap_error=*/i == 2);
      rate_[i] = TrackingDifferentiator<Scalar, Value>(p.td(p.r_omega, h));
    }
    return std::nullopt;
  }
  void reset(const State12<Value>& s) noexcept {
    for (int i = 0; i < 3; ++i) {
      angle_[i].reset(s(kPhi + i));
      rate_[i].reset(Value(Scalar(0)));
    }
  }
  void step(const Vector3<Value>& attitude_sp) noexcept {
    for (int i = 0; i < 3; ++i) {
      angle_[i].step(attitude_sp(i));
      rate_[i].step(angle_[i].x2());
    }
  }
  /// A yaw reference fed forward bypasses the yaw TDs (roll and pitch stay arranged).
  void set_yaw(const Value& yaw, const Value& rate, const Value& acceleration) noexcept {
    angle_[2].set(yaw, rate, Value(Scalar(0)));
    rate_[2].set(rate, acceleration, Value(Scalar(0)));
  }
  /// Where `m`, the TDs of `other` (an arranger with the same parameters).
  void keep_where(const simd::Mask<Value>& m, const AttitudeArranger& other) noexcept {
    for (int i = 0; i < 3; ++i) {
      angle_[i].keep_where(m, other.angle_[i]);
      rate_[i].keep_where(m, other.rate_[i]);
    }
  }
  ChannelReference<Value> channel(int i) const noexcept {
    return ChannelReference<Value>{angle_[i].x1(), angle_[i].x2(), rate_[i].x2()};
  }

 private:
  TrackingDifferentiator<Scalar, Value> angle_[3]{}, rate_[3]{};
};

}  // namespace quadform
