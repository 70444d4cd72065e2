// N vehicles' tracking controllers stepped together in SIMD lanes (issue 13, item 5; simd/lanes.hpp): the ADRC
// controller of tracking_controller.hpp (Section IV: TDs, DI outer loop with ESOs, eq 25, back-stepping inner
// loop with ESOs, saturated mixing, the measurement gate), one vehicle per lane, the same gains for all.
#pragma once

#include "quadform/control/desired_attitude.hpp"
#include "quadform/control/inner_loop.hpp"
#include "quadform/control/measurement_gate.hpp"
#include "quadform/control/outer_loop.hpp"
#include "quadform/control/reference_arranger.hpp"
#include "quadform/control/tracking_controller.hpp"
#include "quadform/control/tracking_params.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/mixer.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"
#include "quadform/simd/lanes.hpp"

namespace quadform {

/// TrackingOutput for N vehicles: each field lane by lane.
template <int N>
struct TrackingLanesOutput {
  using Value = Lanes<N>;
  RotorSpeeds<Value> rotor_speed{RotorSpeeds<Value>::Zero()};  ///< [rad/s] the command, within the limits
  Wrench<Value> wrench{Wrench<Value>::Zero()};                 ///< (F, tau) the rotor speeds apply (eq 6)
  Vector3<Value> attitude_ref{Vector3<Value>::Zero()};         ///< [rad] phi_d, theta_d of eq 25, psi_sp
  Vector3<Value> rate_ref{Vector3<Value>::Zero()};             ///< [rad/s] arranged attitude rates
  LaneMask<N> saturated{false};
  simd::Bits<Value> rejected{};
  LaneMask<N> reinitialised{false};
  LaneMask<N> valid{false};  ///< as TrackingOutput::valid, per lane
};

/// The ADRC tracking controller (`control.kind = "adrc"`) of N vehicles in lanes. Each lane is the
/// TrackingController<double> of its vehicle: the same steps 0-9 (docs/algorithm.md section 3) through the
/// same blocks, instantiated on Lanes<N>, and the same validity rules lane by lane (a lane whose measurement
/// or setpoint is not finite gets the safe command and keeps its state; a lane whose wrench overflows gets the
/// safe command and starts clean). A lane agrees with TrackingController<double> to about 1e-13 in state over
/// Simulation 1's 30 s (its sines and cosines are simd::sincos's, an ulp or two from libm's), its flags exactly;
/// it never depends on the other lanes (test_lanes.cpp).
template <int N>
class TrackingLanes {
 public:
  using Value = Lanes<N>;
  using Mask = LaneMask<N>;
  static constexpr int kLanes = N;

  TrackingLanes() {
    configure(QuadrotorParams<double>{}, TrackingControllerParams<double>{}, 0.01);
    reset(State12<Value>::Zero());
  }

  /// TrackingController's validation, and the kind: only "adrc" is flown in lanes.
  static Validation validate(const QuadrotorParams<double>& plant, const TrackingControllerParams<double>& p,
                             double h) {
    detail::Checker c;
    c.adopt(TrackingController<double>::validate(plant, p, h));
    if (c.ok()) {
      c.require(p.control_kind() == ControlKind::kAdrc, "control.kind",
                [&] { return "= '" + p.kind + "' cannot fly in lanes: allowed 'adrc'"; });
    }
    return c.result();
  }

  /// Keeps the previous configuration and returns the error if the parameters are invalid. Call reset() after.
  Validation configure(const QuadrotorParams<double>& plant, const TrackingControllerParams<double>& p, double h) {
    if (auto err = validate(plant, p, h)) return err;
    mass_ = plant.mass;
    gravity_ = plant.gravity;
    eso_ = p.eso;
    tan_tilt_max_ = std::tan(deg_to_rad(p.tilt_max_deg));
    mixer_.configure(plant);
    safe_speed_ = Mixer<double>::safe_rotor_speeds(plant);
    positions_.configure(p.td, h);
    attitudes_.configure(p.td, h);
    outer_.configure(p.outer, h);
    inner_.configure(p.inner, plant, h, deg_to_rad(p.yaw_rate_max_deg));
    gate_.configure(p.gate, plant, h);
    return std::nullopt;
  }

  /// TrackingController::reset, lane by lane: a lane whose state is not finite resets nothing and steps the
  /// safe command until a finite reset. Returns the lanes that were reset.
  Mask reset(const State12<Value>& s) noexcept {
    const Mask ok = simd::all_finite(s);
    if (simd::all(ok)) {
      reset_all(s);
    } else {
      const TrackingLanes before = *this;
      reset_all(s);
      keep_where(!ok, before);
    }
    initialised_ = ok;
    return ok;
  }

  /// One control period of every lane (TrackingController::step, ADRC). Never throws.
  TrackingLanesOutput<N> step(const State12<Value>& measured, const TrackingSetpoint<Value>& sp) noexcept {
    TrackingLanesOutput<N> out;
    const Mask ok = initialised_ & simd::all_finite(measured) & sp.all_finite();
    if (simd::none(ok)) return safe_where(Mask(true), out);
    if (simd::all(ok)) {
      advance(measured, sp, out);
    } else {
      // A lane that may not step steps on finite stand-ins (its last used state as the measurement and as the
      // setpoint), and is put back as it was afterwards: nothing it holds changes and nothing crosses lanes.
      const TrackingLanes before = *this;
      const Mask stand_in = !ok;
      const State12<Value>& last = gate_.last_used();
      State12<Value> m = measured;
      TrackingSetpoint<Value> spx = sp;
      simd::assign_where(stand_in, m, last);
      simd::assign_where(stand_in, spx.position, last.template segment<3>(kX));
      simd::assign_where(stand_in, spx.yaw, last(kPsi));
      const Vector3<Value> zero = Vector3<Value>::Zero();
      simd::assign_where(stand_in, spx.velocity, zero);
      simd::assign_where(stand_in, spx.acceleration, zero);
      simd::assign_where(stand_in, spx.yaw_rate, Value(0.0));
      simd::assign_where(stand_in, spx.yaw_acceleration, Value(0.0));
      advance(m, spx, out);
      keep_where(stand_in, before);
      for (int l = 0; l < N; ++l) {
        if (stand_in[l]) out.rejected[std::size_t(l)] = 0;
      }
      out.reinitialised &= ok;
      out.valid &= ok;
    }
    return simd::all(out.valid) ? out : safe_where(!out.valid, out);
  }

  /// Where `m`, every state of `other` (lanes of the same configuration): TDs, observers, gate, validity.
  void keep_where(const Mask& m, const TrackingLanes& other) noexcept {
    gate_.keep_where(m, other.gate_);
    positions_.keep_where(m, other.positions_);
    attitudes_.keep_where(m, other.attitudes_);
    outer_.keep_where(m, other.outer_);
    inner_.keep_where(m, other.inner_);
    initialised_ = (m & other.initialised_) | ((!m) & initialised_);
  }

  const OuterLoop<double, Value>& outer() const noexcept { return outer_; }
  const InnerLoop<double, Value>& inner() const noexcept { return inner_; }
  const MeasurementGate<double, Value>& gate() const noexcept { return gate_; }
  Mask initialised() const noexcept { return initialised_; }

 private:
  /// Steps 0-9 of every lane on finite inputs; `out.valid` is false where the wrench overflowed (that lane then
  /// starts clean at its state, as TrackingController's reset(s)).
  void advance(const State12<Value>& m, const TrackingSetpoint<Value>& spx, TrackingLanesOutput<N>& out) noexcept {
    // 0. The measurement gate.
    const GatedMeasurement<Value> g = gate_.gate(m);
    const State12<Value>& s = g.used;
    out.rejected = g.rejected;
    if (simd::any(g.reinitialise)) reset_observers_where(g.reinitialise, s);
    out.reinitialised = g.reinitialise;
    const detail::AttitudeTrig<Value> trig(s);
    // 1-3. Position references, the DI outer loop (eq 24), altitude back-stepping (eq 29-31).
    if (spx.feedforward) {
      positions_.set(spx.position, spx.velocity, spx.acceleration);
    } else {
      positions_.step(spx.position);
    }
    const Eigen::Matrix<Value, 2, 1> u = outer_.virtual_control(s, trig, positions_.horizontal(), eso_);
    const Value a_z = inner_.vertical_acceleration(s, positions_.vertical(), eso_);
    // 4. Tilt limit and eq 25.
    const auto att = desired_attitude(u, a_z, mass_, gravity_, tan_tilt_max_);
    out.attitude_ref = Vector3<Value>(att.phi, att.theta, spx.yaw);
    // 5-6. Attitude references and torques (eq 31).
    attitudes_.step(out.attitude_ref);
    if (spx.feedforward) attitudes_.set_yaw(spx.yaw, spx.yaw_rate, spx.yaw_acceleration);
    const auto phi = attitudes_.channel(0), theta = attitudes_.channel(1), psi = attitudes_.channel(2);
    const Vector3<Value> tau = inner_.torques(s, phi, theta, psi, eso_);
    for (int i = 0; i < 3; ++i) out.rate_ref(i) = attitudes_.channel(i).rate;
    // 7. Thrust, eq 31 first row (erratum 3).
    const Value tilt_cos = simd::max(trig.tilt_cos(), Value(kThrustTiltCosFloor));
    Wrench<Value> cmd;
    cmd << mass_ * a_z / tilt_cos, tau;
    // 8. Mixing with saturation. A lane whose wrench is not finite is mixed too (its command is discarded).
    Mask rotor_sat(false), defined(false);
    out.rotor_speed = mixer_.rotor_speeds(cmd, &rotor_sat, &defined);
    defined &= simd::all_finite(cmd);
    out.wrench = mixer_.wrench(out.rotor_speed);
    out.saturated = rotor_sat | att.tilt_limited;
    // 9. Observers, fed the measurement and the input actually applied.
    if (eso_) {
      outer_.update_observers(s, trig, out.wrench(0), mass_);
      inner_.update_observers(s, trig, out.wrench);
    }
    gate_.commit(s, trig, out.wrench);
    // An overflow: a clean start at this state (TrackingController: reset(s)).
    const Mask overflow = !defined;
    if (simd::any(overflow)) {
      TrackingLanes clean = *this;
      clean.reset(s);
      keep_where(overflow, clean);
      out.reinitialised |= overflow;
    }
    out.valid = defined;
  }
  void reset_all(const State12<Value>& s) noexcept {
    gate_.reset(s);
    reset_observers(s);
    positions_.reset(s);
    attitudes_.reset(s);
  }
  void reset_observers(const State12<Value>& s) noexcept {
    outer_.reset(s);
    inner_.reset(s);
  }
  void reset_observers_where(const Mask& m, const State12<Value>& s) noexcept {
    const OuterLoop<double, Value> outer = outer_;
    const InnerLoop<double, Value> inner = inner_;
    reset_observers(s);
    outer_.keep_where(!m, outer);
    inner_.keep_where(!m, inner);
  }
  /// TrackingController's safe command where `m` (hover speed within the limits, no references, not valid).
  TrackingLanesOutput<N>& safe_where(const Mask& m, TrackingLanesOutput<N>& out) const noexcept {
    const Wrench<double> safe_wrench = mixer_.wrench(safe_speed_);
    const Value zero(0.0);
    for (int i = 0; i < 4; ++i) {
      simd::assign_where(m, out.rotor_speed(i), Value(safe_speed_(i)));
      simd::assign_where(m, out.wrench(i), Value(safe_wrench(i)));
    }
    for (int i = 0; i < 3; ++i) {
      simd::assign_where(m, out.attitude_ref(i), zero);
      simd::assign_where(m, out.rate_ref(i), zero);
    }
    out.saturated &= !m;
    out.valid &= !m;
    return out;
  }

  double mass_{1.0}, gravity_{9.81}, tan_tilt_max_{0.0};
  bool eso_{true};
  Mixer<double> mixer_{};
  RotorSpeeds<double> safe_speed_{RotorSpeeds<double>::Zero()};
  PositionArranger<double, Value> positions_{};
  AttitudeArranger<double, Value> attitudes_{};
  OuterLoop<double, Value> outer_{};
  InnerLoop<double, Value> inner_{};
  MeasurementGate<double, Value> gate_{};
  Mask initialised_{true};
};

}  // namespace quadform
