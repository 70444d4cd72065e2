// A PX4-style cascaded PID (docs/algorithm.md section 7), the controller people fly today: position P ->
// velocity PID with anti-windup -> thrust and attitude from the acceleration command (eq 25) -> attitude P ->
// rate PID, after PX4's mc_pos_control and mc_rate_control. Not in the paper.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "quadform/control/inner_loop.hpp"
#include "quadform/control/outer_loop.hpp"
#include "quadform/control/tracking_params.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

/// The cascade's loops and their state (integrators, derivative filters).
template <typename Scalar>
class PidCascade {
 public:
  using Vector2 = Eigen::Matrix<Scalar, 2, 1>;

  /// Keeps the previous configuration and returns the error if `p`, `plant`, h or `yaw_rate_max` is invalid;
  /// `yaw_rate_max` [rad/s] limits r_sp.
  Validation configure(const PidParams<Scalar>& p, const QuadrotorParams<Scalar>& plant, Scalar h,
                       Scalar yaw_rate_max) {
    detail::Checker check;
    check.adopt(p.validate()).nested("plant", plant.validate()).positive("h", h);
    check.positive_or_off("yaw_rate_max", yaw_rate_max);
    if (!check.ok()) return check.result();
    h_ = h;
    kp_pos_ << p.kp_pos_xy, p.kp_pos_xy, p.kp_pos_z;
    kp_vel_ << p.kp_vel_xy, p.kp_vel_xy, p.kp_vel_z;
    ki_vel_ << p.ki_vel_xy, p.ki_vel_xy, p.ki_vel_z;
    kd_vel_ << p.kd_vel_xy, p.kd_vel_xy, p.kd_vel_z;
    kp_rate_ << p.kp_rate_rp, p.kp_rate_rp, p.kp_rate_yaw;
    ki_rate_ << p.ki_rate_rp, p.ki_rate_rp, p.ki_rate_yaw;
    kd_rate_ << p.kd_rate_rp, p.kd_rate_rp, p.kd_rate_yaw;
    inertia_ << plant.inertia_x, plant.inertia_y, plant.inertia_z;
    vel_int_max_ = p.vel_int_max;
    rate_int_max_ = p.rate_int_max;
    kp_att_ = p.kp_att;
    kp_yaw_ = p.kp_yaw;
    rate_max_ = deg_to_rad(p.rate_max_deg);
    yaw_rate_max_ = yaw_rate_max;
    const Scalar pi = Scalar(3.14159265358979323846);
    filter_ = h / (h + Scalar(1) / (Scalar(2) * pi * p.d_cutoff_hz));
    return std::nullopt;
  }

  /// Integrators and filtered derivatives zero; the previous rates are those of `s`.
  void reset(const State12<Scalar>& s) noexcept {
    iv_.setZero();
    iw_.setZero();
    dv_.setZero();
    dw_.setZero();
    v_prev_ = s.template segment<3>(kU);
    w_prev_ = s.template segment<3>(kP);
  }

  /// Section 7, steps 1-2: the derivative filters move on the measurement; returns the world-frame acceleration
  /// command (x, y, z) from the position references.
  Vector3<Scalar> acceleration(const State12<Scalar>& s, const HorizontalReference<Scalar>& xy,
                               const ChannelReference<Scalar>& z) noexcept {
    const Vector3<Scalar> v = s.template segment<3>(kU), w = s.template segment<3>(kP);
    dv_ += filter_ * ((v - v_prev_) / h_ - dv_);
    dw_ += filter_ * ((w - w_prev_) / h_ - dw_);
    v_prev_ = v;
    w_prev_ = w;
    const Vector3<Scalar> p_d(xy.position(0), xy.position(1), z.value);
    const Vector3<Scalar> v_d(xy.velocity(0), xy.velocity(1), z.rate);
    const Vector3<Scalar> a_d(xy.acceleration(0), xy.acceleration(1), z.acceleration);
    const Vector3<Scalar> v_sp = v_d + kp_pos_.cwiseProduct(p_d - s.template segment<3>(kX));
    ev_ = v_sp - v;
    return a_d + kp_vel_.cwiseProduct(ev_) + iv_ - kd_vel_.cwiseProduct(dv_);
  }

  /// Section 7, steps 5-6: rate setpoints from the attitude reference (and the yaw rate fed forward), torques.
  Vector3<Scalar> torques(const State12<Scalar>& s, const Vector3<Scalar>& attitude_ref, Scalar yaw_rate_ff,
                          Vector3<Scalar>* rate_sp) noexcept {
    const auto clamp = [](Scalar x, Scalar limit) { return std::min(limit, std::max(-limit, x)); };
    Vector3<Scalar>& sp = *rate_sp;
    sp(0) = clamp(kp_att_ * (attitude_ref(0) - s(kPhi)), rate_max_);
    sp(1) = clamp(kp_att_ * (attitude_ref(1) - s(kTheta)), rate_max_);
    sp(2) = clamp(kp_yaw_ * wrap_angle(attitude_ref(2) - s(kPsi)) + yaw_rate_ff, yaw_rate_max_);
    ew_ = sp - s.template segment<3>(kP);
    return inertia_.cwiseProduct(kp_rate_.cwiseProduct(ew_) + iw_ - kd_rate_.cwiseProduct(dw_));
  }

  /// Section 7, step 9: conditional integration. The velocity integrators move only if nothing saturated, the
  /// rate integrators only if no rotor is at a limit.
  void update_integrators(bool rotor_saturated, bool tilt_limited) noexcept {
    const auto clamp = [](const Vector3<Scalar>& x, Scalar limit) {
      return x.cwiseMin(Vector3<Scalar>::Constant(limit)).cwiseMax(Vector3<Scalar>::Constant(-limit)).eval();
    };
    if (!rotor_saturated && !tilt_limited) iv_ = clamp(iv_ + h_ * ki_vel_.cwiseProduct(ev_), vel_int_max_);
    if (!rotor_saturated) iw_ = clamp(iw_ + h_ * ki_rate_.cwiseProduct(ew_), rate_int_max_);
  }

  const Vector3<Scalar>& velocity_integrator() const noexcept { return iv_; }  ///< [m/s^2]
  const Vector3<Scalar>& rate_integrator() const noexcept { return iw_; }      ///< [rad/s^2]

 private:
  Scalar h_{Scalar(0.01)};
  Vector3<Scalar> kp_pos_{Vector3<Scalar>::Zero()}, kp_vel_{Vector3<Scalar>::Zero()},
      ki_vel_{Vector3<Scalar>::Zero()}, kd_vel_{Vector3<Scalar>::Zero()};
  Vector3<Scalar> kp_rate_{Vector3<Scalar>::Zero()}, ki_rate_{Vector3<Scalar>::Zero()},
      kd_rate_{Vector3<Scalar>::Zero()}, inertia_{Vector3<Scalar>::Ones()};
  Scalar vel_int_max_{0}, rate_int_max_{0}, kp_att_{0}, kp_yaw_{0}, rate_max_{0}, yaw_rate_max_{0}, filter_{1};
  Vector3<Scalar> iv_{Vector3<Scalar>::Zero()}, iw_{Vector3<Scalar>::Zero()};
  Vector3<Scalar> dv_{Vector3<Scalar>::Zero()}, dw_{Vector3<Scalar>::Zero()};
  Vector3<Scalar> v_prev_{Vector3<Scalar>::Zero()}, w_prev_{Vector3<Scalar>::Zero()};
  Vector3<Scalar> ev_{Vector3<Scalar>::Zero()}, ew_{Vector3<Scalar>::Zero()};
};

}  // namespace quadform
