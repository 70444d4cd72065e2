// The trajectory tracking controller of one vehicle (paper Section IV): TD-arranged references, DI outer
// loop with ESOs, desired attitude (eq 25), back-stepping inner loop with ESOs, saturated rotor mixing.
// `control.kind` swaps the feedback for a baseline (docs/algorithm.md section 7: linear ADRC, PX4-style PID);
// references, eq 25, thrust and mixing are this file's for every kind.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "quadform/control/desired_attitude.hpp"
#include "quadform/control/inner_loop.hpp"
#include "quadform/control/ladrc.hpp"
#include "quadform/control/measurement_gate.hpp"
#include "quadform/control/outer_loop.hpp"
#include "quadform/control/pid.hpp"
#include "quadform/control/reference_arranger.hpp"
#include "quadform/control/tracking_params.hpp"
#include "quadform/detail/finite.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/mixer.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"
#include "quadform/simd/lanes.hpp"

namespace quadform {

/// The thrust's input gain cos(theta) cos(phi) is taken no smaller than cos(80 deg): beyond that tilt the
/// collective thrust asked for would grow without bound (the run is judged diverged there anyway).
inline constexpr double kThrustTiltCosFloor = 0.17364817766693033;

/// What the controller tracks. Arranged (the default): position and yaw are setpoints that the TDs of Table 1
/// arrange. Fed forward (`feedforward = true`, e.g. a formation reference): position, velocity, acceleration,
/// yaw, yaw rate and yaw acceleration are a trajectory used as is (the position and yaw TDs are bypassed).
template <typename Scalar>
struct TrackingSetpoint {
  Vector3<Scalar> position{Vector3<Scalar>::Zero()};      ///< [m]
  Scalar yaw{0};                                          ///< [rad]
  bool feedforward{false};
  Vector3<Scalar> velocity{Vector3<Scalar>::Zero()};      ///< [m/s] feed-forward only
  Vector3<Scalar> acceleration{Vector3<Scalar>::Zero()};  ///< [m/s^2] feed-forward only
  Scalar yaw_rate{0};                                     ///< [rad/s] feed-forward only
  Scalar yaw_acceleration{0};                             ///< [rad/s^2] feed-forward only

  /// Every field in use finite (`Scalar` may be Lanes<N>: lane by lane).
  simd::Mask<Scalar> all_finite() const noexcept {
    simd::Mask<Scalar> ok = simd::all_finite(position) & simd::isfinite(yaw);
    if (feedforward) {
      ok &= simd::all_finite(velocity) & simd::all_finite(acceleration) & simd::isfinite(yaw_rate) &
            simd::isfinite(yaw_acceleration);
    }
    return ok;
  }
};

template <typename Scalar>
struct TrackingOutput {
  RotorSpeeds<Scalar> rotor_speed{RotorSpeeds<Scalar>::Zero()};  ///< [rad/s] the command, within the limits
  Wrench<Scalar> wrench{Wrench<Scalar>::Zero()};  ///< (F, tau) the rotor speeds apply (eq 6)
  Vector3<Scalar> attitude_ref{Vector3<Scalar>::Zero()};  ///< [rad] phi_d, theta_d of eq 25, psi_sp
  Vector3<Scalar> rate_ref{Vector3<Scalar>::Zero()};      ///< [rad/s] arranged attitude rates
  bool saturated{false};    ///< a rotor speed or the tilt hit its limit
  std::uint16_t rejected{0};  ///< the measurement gate's rejections (bit i: state i replaced by its prediction)
  bool reinitialised{false};  ///< the observers were re-initialised at this step (gate, or an overflow)
  /// The command can be trusted. False: a non-finite measurement or setpoint, no finite reset yet, or an
  /// internal overflow; the output is then the safe command (every rotor at the hover speed, clamped into the
  /// rotor limits; docs/algorithm.md section 3, "Validity").
  bool valid{false};
};

/// One vehicle's tracking controller. Configure, reset on the initial state, then step once per control period.
template <typename Scalar>
class TrackingController {
 public:
  TrackingController() {
    configure(QuadrotorParams<Scalar>{}, TrackingControllerParams<Scalar>{}, Scalar(0.01));
    reset(State12<Scalar>::Zero());
  }

  static Validation validate(const QuadrotorParams<Scalar>& plant, const TrackingControllerParams<Scalar>& p,
                             Scalar h) {
    detail::Checker c;
    c.positive("control_period", h);
    c.nested("plant", plant.validate());
    if (c.ok()) c.nested("control", p.validate(h));
    return c.result();
  }

  /// Keeps the previous configuration and returns the error if the parameters are invalid. Call reset() after.
  Validation configure(const QuadrotorParams<Scalar>& plant, const TrackingControllerParams<Scalar>& p, Scalar h) {
    if (auto err = validate(plant, p, h)) return err;
    plant_ = plant;
    p_ = p;
    h_ = h;
    tan_tilt_max_ = std::tan(deg_to_rad(p.tilt_max_deg));
    mixer_.configure(plant);
    positions_.configure(p.td, h);
    attitudes_.configure(p.td, h);
    outer_.configure(p.outer, h);
    inner_.configure(p.inner, plant, h, deg_to_rad(p.yaw_rate_max_deg));
    kind_ = p.control_kind();
    ladrc_.configure(p.ladrc, plant, h);
    pid_.configure(p.pid, plant, h, deg_to_rad(p.yaw_rate_max_deg));
    gate_.configure(p.gate, plant, h);
    return std::nullopt;
  }

  /// TDs start at the initial state with zero rates, ESOs at the measurements with zero disturbance, the
  /// measurement gate at the state. A non-finite state resets nothing and every step is the safe command,
  /// `valid = false`, until a finite reset (returns false).
  bool reset(const State12<Scalar>& s) noexcept {
    initialised_ = detail::all_finite(s);
    if (!initialised_) return false;
    gate_.reset(s);
    reset_observers(s);
    positions_.reset(s);
    attitudes_.reset(s);
    pid_.reset(s);
    return true;
  }

  /// One control period (docs/algorithm.md section 3, steps 0-9). Never throws; a non-finite measurement or
  /// setpoint, or no finite reset, gives the safe command with `valid = false` and the internal state left
  /// unchanged; an internal overflow gives the safe command, `valid = false` and re-initialises at the state.
  TrackingOutput<Scalar> step(const State12<Scalar>& measured,
                              const TrackingSetpoint<Scalar>& sp) noexcept {
    TrackingOutput<Scalar> out;
    if (!initialised_ || !detail::all_finite(measured) || !sp.all_finite()) return safe(out);
    // 0. The measurement gate: a component beyond its gate is replaced by its prediction.
    const GatedMeasurement<Scalar> g = gate_.gate(measured);
    const State12<Scalar>& s = g.used;
    out.rejected = g.rejected;
    if (g.reinitialise) reset_observers(s);
    out.reinitialised = g.reinitialise;
    const bool eso = p_.eso;
    const detail::AttitudeTrig<Scalar> trig(s);
    // 1-2. Position references (arranged by the TDs, or fed forward) and the horizontal virtual control: the
    //      DI outer loop (eq 24), the linear ADRC's or the PID's acceleration command (section 7).
    if (sp.feedforward) {
      positions_.set(sp.position, sp.velocity, sp.acceleration);
    } else {
      positions_.step(sp.position);
    }
    Eigen::Matrix<Scalar, 2, 1> u;
    Scalar a_z;
    switch (kind_) {
      case ControlKind::kAdrc:
        u = outer_.virtual_control(s, trig, positions_.horizontal(), eso);
        // 3. Altitude back-stepping (eq 29-31).
        a_z = inner_.vertical_acceleration(s, positions_.vertical(), eso);
        break;
      case ControlKind::kLadrc:
        u = ladrc_.virtual_control(s, trig, positions_.horizontal(), eso);
        a_z = ladrc_.vertical_acceleration(s, positions_.vertical(), eso);
        break;
      case ControlKind::kPid:
      default: {
        const Vector3<Scalar> acc = pid_.acceleration(s, positions_.horizontal(), positions_.vertical());
        u = OuterLoop<Scalar>::g1(trig.spsi, trig.cpsi).transpose() * acc.template head<2>();
        a_z = plant_.gravity + acc(2);
        break;
      }
    }
    // 4. Tilt limit and eq 25.
    const auto att = desired_attitude(u, a_z, plant_.mass, plant_.gravity, tan_tilt_max_);
    out.attitude_ref = Vector3<Scalar>(att.phi, att.theta, sp.yaw);
    // 5-6. Attitude references and torques: back-stepping (eq 31) or the linear ADRC's law on the arranged
    //      references; the PID's attitude P and rate PID on the references as they are.
    Vector3<Scalar> tau;
    if (kind_ == ControlKind::kPid) {
      tau = pid_.torques(s, out.attitude_ref, sp.feedforward ? sp.yaw_rate : Scalar(0), &out.rate_ref);
    } else {
      attitudes_.step(out.attitude_ref);
      if (sp.feedforward) attitudes_.set_yaw(sp.yaw, sp.yaw_rate, sp.yaw_acceleration);
      const auto phi = attitudes_.channel(0), theta = attitudes_.channel(1), psi = attitudes_.channel(2);
      tau = kind_ == ControlKind::kAdrc ? inner_.torques(s, phi, theta, psi, eso)
                                        : ladrc_.torques(s, phi, theta, psi, eso);
      for (int i = 0; i < 3; ++i) out.rate_ref(i) = attitudes_.channel(i).rate;
    }
    // 7. Thrust, eq 31 first row, with the input gain cos(theta) cos(phi) / m (erratum 3).
    const Scalar tilt_cos = std::max(trig.tilt_cos(), Scalar(kThrustTiltCosFloor));
    Wrench<Scalar> cmd;
    cmd << plant_.mass * a_z / tilt_cos, tau;
    // 8. Mixing with saturation; the applied wrench is what the clamped rotor speeds give. A wrench that is
    //    not finite (an internal overflow) is never mixed: safe command, and a clean start at this state.
    bool rotor_sat = false, defined = false;
    if (detail::all_finite(cmd)) out.rotor_speed = mixer_.rotor_speeds(cmd, &rotor_sat, &defined);
    if (!defined) {
      reset(s);
      out.reinitialised = true;
      return safe(out);
    }
    out.wrench = mixer_.wrench(out.rotor_speed);
    out.saturated = rotor_sat || att.tilt_limited;
    // 9. Observers, fed the measurement and the input actually applied; the PID's integrators.
    if (kind_ == ControlKind::kPid) {
      pid_.update_integrators(rotor_sat, att.tilt_limited);
    } else if (eso && kind_ == ControlKind::kAdrc) {
      outer_.update_observers(s, trig, out.wrench(0), plant_.mass);
      inner_.update_observers(s, trig, out.wrench);
    } else if (eso) {
      ladrc_.update_observers(s, trig, out.wrench);
    }
    gate_.commit(s, trig, out.wrench);
    out.valid = true;
    return out;
  }

  const OuterLoop<Scalar>& outer() const noexcept { return outer_; }
  const InnerLoop<Scalar>& inner() const noexcept { return inner_; }
  /// The observers' estimates of the disturbance on (u', v') [m/s^2] (ADRC: eq 23's z2; linear ADRC: z3 of the
  /// x and y ESOs) and on (z'', phi'', theta'', psi'') (z3 of the inner ESOs); zero for the PID.
  Eigen::Matrix<Scalar, 2, 1> outer_disturbance() const noexcept {
    using Ch = typename LinearAdrc<Scalar>::Channel;
    if (kind_ == ControlKind::kAdrc) return outer_.disturbance();
    if (kind_ == ControlKind::kLadrc) return {ladrc_.eso(Ch::kChX).z3(), ladrc_.eso(Ch::kChY).z3()};
    return Eigen::Matrix<Scalar, 2, 1>::Zero();
  }
  Wrench<Scalar> inner_disturbance() const noexcept {
    Wrench<Scalar> d = Wrench<Scalar>::Zero();
    for (int i = 0; i < 4; ++i) {
      if (kind_ == ControlKind::kAdrc) d(i) = inner_.eso(static_cast<typename InnerLoop<Scalar>::Channel>(i)).z3();
      if (kind_ == ControlKind::kLadrc) {
        d(i) = ladrc_.eso(static_cast<typename LinearAdrc<Scalar>::Channel>(LinearAdrc<Scalar>::kChZ + i)).z3();
      }
    }
    return d;
  }
  const LinearAdrc<Scalar>& ladrc() const noexcept { return ladrc_; }
  const PidCascade<Scalar>& pid() const noexcept { return pid_; }
  ControlKind kind() const noexcept { return kind_; }
  const QuadrotorParams<Scalar>& plant() const noexcept { return plant_; }
  const TrackingControllerParams<Scalar>& params() const noexcept { return p_; }
  Scalar control_period() const noexcept { return h_; }
  bool initialised() const noexcept { return initialised_; }
  const MeasurementGate<Scalar>& gate() const noexcept { return gate_; }

 private:
  /// Every observer at the state, as at reset (ADRC outer and inner ESOs, linear ADRC ESOs).
  void reset_observers(const State12<Scalar>& s) noexcept {
    outer_.reset(s);
    inner_.reset(s);
    ladrc_.reset(s);
  }
  /// The safe command (docs/algorithm.md section 3, "Validity"): hover speed within the limits, no references.
  TrackingOutput<Scalar>& safe(TrackingOutput<Scalar>& out) const noexcept {
    out.attitude_ref.setZero();
    out.rate_ref.setZero();
    out.saturated = false;
    out.rotor_speed = Mixer<Scalar>::safe_rotor_speeds(plant_);
    out.wrench = mixer_.wrench(out.rotor_speed);
    out.valid = false;
    return out;
  }

  QuadrotorParams<Scalar> plant_{};
  TrackingControllerParams<Scalar> p_{};
  Scalar h_{Scalar(0.01)};
  Scalar tan_tilt_max_{0};
  Mixer<Scalar> mixer_{};
  PositionArranger<Scalar> positions_{};
  AttitudeArranger<Scalar> attitudes_{};
  OuterLoop<Scalar> outer_{};
  InnerLoop<Scalar> inner_{};
  ControlKind kind_{ControlKind::kAdrc};
  LinearAdrc<Scalar> ladrc_{};
  PidCascade<Scalar> pid_{};
  MeasurementGate<Scalar> gate_{};
  bool initialised_{true};  // a default-constructed controller is reset at the zero state
};

using TrackingControllerd = TrackingController<double>;
using TrackingControllerf = TrackingController<float>;

}  // namespace quadform
