// The vehicle that is really flown (docs/algorithm.md section 6): its own parameters, motors, drag, gust and
// equations of motion ("paper": eq 5 as printed; "rigid_body": Newton-Euler with a quaternion). With the
// default truth it is exactly the nominal Quadrotor of eq 5.
#pragma once

#include <cmath>
#include <limits>

#include "quadform/detail/attitude_trig.hpp"
#include "quadform/detail/rk4.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/plant/drag.hpp"
#include "quadform/plant/gust.hpp"
#include "quadform/plant/quadrotor.hpp"
#include "quadform/plant/rigid_body.hpp"
#include "quadform/plant/truth.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

template <typename Scalar>
class TruePlant {
 public:
  /// Keeps the previous configuration and returns the error if `truth` (physical: it may be too heavy to fly)
  /// or `gust` is invalid. `gust_phase` [rad] shifts this vehicle's square wave (0: the common gust).
  Validation configure(const VehicleTruth<Scalar>& truth, const GustParams<Scalar>& gust, Scalar gust_phase) {
    detail::Checker check;
    check.adopt(truth.validate()).nested("gust", gust.validate());
    check.finite("gust_phase", gust_phase);
    if (!check.ok()) return check.result();
    truth_ = truth;
    quad_ = Quadrotor<Scalar>(truth.params);
    gust_ = gust;
    gust_phase_ = gust_phase;
    has_drag_ = (truth.drag.array() != Scalar(0)).any();
    has_lag_ = truth.motor_time_constant > Scalar(0);
    decay_period_ = std::numeric_limits<Scalar>::quiet_NaN();
    return std::nullopt;
  }

  void reset(const State12<Scalar>& s) noexcept {
    state_ = s;
    if (truth_.dynamics == Dynamics::kRigidBody) rigid_ = rigid_from_state12(s);
    motors_started_ = false;
  }

  /// The true state as eq 5's 12-vector (Euler-angle rates in the last three columns, for both dynamics).
  const State12<Scalar>& state() const noexcept { return state_; }
  /// [rad/s] the rotors' actual speeds at the end of the last period (the command itself without motor lag).
  const RotorSpeeds<Scalar>& rotor_speed() const noexcept { return motor_; }
  const VehicleTruth<Scalar>& truth() const noexcept { return truth_; }

  /// Integrates from t over `period` with the command `w_cmd` held (through the motors), in wind `w_air`.
  void advance(const RotorSpeeds<Scalar>& w_cmd, Scalar t, Scalar period, int substeps,
               const Vector3<Scalar>& w_air) noexcept {
    if (!motors_started_) {  // the motors spin at the first command
      motor_ = w_cmd;
      motors_started_ = true;
    }
    const RotorSpeeds<Scalar> w0 = motor_;
    const Scalar tm = truth_.motor_time_constant;
    const Mixer<Scalar>& mixer = quad_.mixer();
    const Wrench<Scalar> u_held = mixer.wrench(w_cmd);
    auto gust_at = [&](Scalar tj) { return gust_.at(tj, gust_phase_); };
    // What a stage takes from its time alone: the wrench of the rotor speeds at time tau into the period,
    // w_cmd + (w0 - w_cmd) exp(-tau / T_m) (exact; exp(-0) = 1 is not computed), and the gust.
    struct StageInput {
      Wrench<Scalar> u;
      Vector3<Scalar> gust;
    };
    auto input_at = [&](Scalar tj) {
      const Scalar tau = tj - t;
      if (!has_lag_) return StageInput{u_held, gust_at(tj)};
      const Scalar decay = tau == Scalar(0) ? Scalar(1) : Scalar(std::exp(-tau / tm));
      return StageInput{mixer.wrench(w_cmd + (w0 - w_cmd) * decay), gust_at(tj)};
    };
    if (truth_.dynamics == Dynamics::kPaper) {
      if (!has_lag_ && !has_drag_) {  // eq 5 exactly as in the ideal world
        quad_.integrate(state_, w_cmd, t, period, substeps, gust_at);
      } else {
        detail::rk4_with_input(
            state_, t, period, substeps, input_at,
            [&](const State12<Scalar>& x, const StageInput& in) {
              const detail::AttitudeTrig<Scalar> a(x);  // once, for the drag and eq 5
              Vector3<Scalar> d = in.gust;
              if (has_drag_) {
                d += drag_acceleration(rotation_from_euler(a), Vector3<Scalar>(x.template segment<3>(kU)), w_air,
                                       truth_.drag, truth_.params.mass);
              }
              return quad_.derivative(x, a, in.u, d);
            },
            [](State12<Scalar>&) {});
      }
    } else {
      detail::rk4_with_input(
          rigid_, t, period, substeps, input_at,
          [&](const RigidState<Scalar>& x, const StageInput& in) {
            const Matrix3<Scalar> r = rotation_from_quaternion(x);  // once, for the drag and the dynamics
            Vector3<Scalar> d = in.gust;
            if (has_drag_) {
              d += drag_acceleration(r, Vector3<Scalar>(x.template segment<3>(kRbVel)), w_air, truth_.drag,
                                     truth_.params.mass);
            }
            return rigid_body_derivative(x, r, in.u, d, truth_.params);
          },
          [](RigidState<Scalar>& x) { x.template segment<4>(kRbQuat).normalize(); });
      state_ = state12_from_rigid(rigid_, state_(kPsi));
    }
    if (has_lag_) motor_ = w_cmd + (w0 - w_cmd) * period_decay(period);
    else motor_ = w_cmd;
  }

 private:
  /// exp(-period / T_m), the motors' decay over a whole period: the same for every period of a run, so
  /// computed again only when `period` changes.
  Scalar period_decay(Scalar period) noexcept {
    if (!(period == decay_period_)) {
      decay_period_ = period;
      decay_ = std::exp(-period / truth_.motor_time_constant);
    }
    return decay_;
  }

  VehicleTruth<Scalar> truth_{};
  Quadrotor<Scalar> quad_{};
  GustParams<Scalar> gust_{};
  Scalar gust_phase_{0};
  bool has_drag_{false}, has_lag_{false}, motors_started_{false};
  State12<Scalar> state_{State12<Scalar>::Zero()};
  RigidState<Scalar> rigid_{RigidState<Scalar>::Zero()};
  RotorSpeeds<Scalar> motor_{RotorSpeeds<Scalar>::Zero()};
  Scalar decay_period_{std::numeric_limits<Scalar>::quiet_NaN()}, decay_{1};
};

}  // namespace quadform
