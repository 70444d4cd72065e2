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
/// references (the TD's x1, x2 and fhan value).
template <typename Scalar>
class PositionArranger {
 public:
  /// Keeps the previous configuration and returns the error if `p` is invalid or h is not positive.
  Validation configure(const TdSetParams<Scalar>& p, Scalar h) {
    detail::Checker check;
    check.adopt(p.validate()).positive("h", h);
    if (!check.ok()) return check.result();
    td_[0] = TrackingDifferentiator<Scalar>(p.td(p.r_xy, h));
    td_[1] = TrackingDifferentiator<Scalar>(p.td(p.r_xy, h));
    td_[2] = TrackingDifferentiator<Scalar>(p.td(p.r_z, h));
    return std::nullopt;
  }
  void reset(const State12<Scalar>& s) noexcept {
    for (int i = 0; i < 3; ++i) td_[i].reset(s(kX + i));
  }
  void step(const Vector3<Scalar>& position_sp) noexcept {
    for (int i = 0; i < 3; ++i) td_[i].step(position_sp(i));
  }
  /// A reference fed forward bypasses the TDs; they take its value, so that arranging later starts from it.
  void set(const Vector3<Scalar>& p, const Vector3<Scalar>& v, const Vector3<Scalar>& a) noexcept {
    for (int i = 0; i < 3; ++i) td_[i].set(p(i), v(i), a(i));
  }
  HorizontalReference<Scalar> horizontal() const noexcept {
    HorizontalReference<Scalar> r;
    for (int i = 0; i < 2; ++i) {
      r.position(i) = td_[i].x1();
      r.velocity(i) = td_[i].x2();
      r.acceleration(i) = td_[i].acceleration();
    }
    return r;
  }
  ChannelReference<Scalar> vertical() const noexcept {
    return ChannelReference<Scalar>{td_[2].x1(), td_[2].x2(), td_[2].acceleration()};
  }

 private:
  TrackingDifferentiator<Scalar> td_[3]{};
};

/// For each of phi_d, theta_d (eq 25) and psi_sp: a TD with r_xi gives the arranged angle and its rate, and a
/// TD with r_omega on that rate gives the angular-acceleration reference (its x2).
template <typename Scalar>
class AttitudeArranger {
 public:
  /// Keeps the previous configuration and returns the error if `p` is invalid or h is not positive.
  Validation configure(const TdSetParams<Scalar>& p, Scalar h) {
    detail::Checker check;
    check.adopt(p.validate()).positive("h", h);
    if (!check.ok()) return check.result();
    for (int i = 0; i < 3; ++i) {
      angle_[i] = TrackingDifferentiator<Scalar>(p.td(p.r_xi, h), /*wrap_error=*/i == 2);
      rate_[i] = TrackingDifferentiator<Scalar>(p.td(p.r_omega, h));
    }
    return std::nullopt;
  }
  void reset(const State12<Scalar>& s) noexcept {
    for (int i = 0; i < 3; ++i) {
      angle_[i].reset(s(kPhi + i));
      rate_[i].reset(Scalar(0));
    }
  }
  void step(const Vector3<Scalar>& attitude_sp) noexcept {
    for (int i = 0; i < 3; ++i) {
      angle_[i].step(attitude_sp(i));
      rate_[i].step(angle_[i].x2());
    }
  }
  /// A yaw reference fed forward bypasses the yaw TDs (roll and pitch stay arranged).
  void set_yaw(Scalar yaw, Scalar rate, Scalar acceleration) noexcept {
    angle_[2].set(yaw, rate, Scalar(0));
    rate_[2].set(rate, acceleration, Scalar(0));
  }
  ChannelReference<Scalar> channel(int i) const noexcept {
    return ChannelReference<Scalar>{angle_[i].x1(), angle_[i].x2(), rate_[i].x2()};
  }

 private:
  TrackingDifferentiator<Scalar> angle_[3]{}, rate_[3]{};
};

}  // namespace quadform
