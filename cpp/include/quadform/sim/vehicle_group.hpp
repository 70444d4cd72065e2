// Vehicles stepped together (docs/algorithm.md section 6, "Vehicles in SIMD lanes"): the formation loop steps
// its vehicles in groups. VehicleGroup<Scalar, 1> is one Vehicle. VehicleGroup<double, N> (N = 2, 4, 8) flies
// N vehicles' tracking controllers (TrackingLanes<N>) and true plants (eq 5) in SIMD lanes; each vehicle's
// sensors and receiver stay its own. The lanes admit the worlds in which a Vehicle flies exactly that
// (lanes_cannot_fly: the ADRC controller, eq 5 of one plant for all, no motor lag and no drag, so no wind).
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>
#include <type_traits>

#include "quadform/comm/receiver.hpp"
#include "quadform/control/tracking_controller.hpp"
#include "quadform/control/tracking_lanes.hpp"
#include "quadform/detail/random.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/plant/quadrotor.hpp"
#include "quadform/plant/sensors.hpp"
#include "quadform/plant/truth.hpp"
#include "quadform/sim/vehicle.hpp"
#include "quadform/simd/lanes.hpp"

namespace quadform {

/// Why vehicles of this controller in this truth world cannot fly in lanes; empty when they can.
template <typename Scalar>
std::string lanes_cannot_fly(const TrackingControllerParams<Scalar>& control, const TruthParams<Scalar>& truth) {
  if (!std::is_same<Scalar, double>::value) return "the lanes are double precision";
  if (control.control_kind() != ControlKind::kAdrc)
    return "the lanes fly the ADRC controller only (control.kind = '" + control.kind + "')";
  if (truth.dynamics_kind() != Dynamics::kPaper)
    return "the lanes fly eq 5 only (truth.dynamics = '" + truth.dynamics + "')";
  if (truth.motor_time_constant > Scalar(0)) return "the lanes have no motor lag (truth.motor_time_constant > 0)";
  if ((truth.drag.array() != Scalar(0)).any()) return "the lanes have no drag (truth.drag is not zero)";
  if (truth.spread > Scalar(0)) return "the lanes share one plant (truth.spread > 0)";
  return {};
}

template <typename Scalar, int N>
class VehicleGroup;

/// One vehicle: the formation stepped vehicle by vehicle.
template <typename Scalar>
class VehicleGroup<Scalar, 1> {
 public:
  static constexpr int kLanes = 1;

  /// As Vehicle::configure of vehicle `first` (`count` is 1).
  Validation configure(const QuadrotorParams<Scalar>& plant, const TrackingControllerParams<Scalar>& control, Scalar h,
                       const VehicleWorld<Scalar>& world, long long seed, std::size_t first, int /*count*/,
                       Scalar failsafe_timeout) {
    return v_.configure(plant, control, h, world, seed, first, failsafe_timeout);
  }
  int count() const noexcept { return 1; }
  void reset(const State12<Scalar>* s0) noexcept { v_.reset(s0[0]); }
  /// The sensors read the true state (the group's measurements into `reported[0 .. count)`).
  void sense(State12<Scalar>* reported) noexcept { reported[0] = v_.sense(); }
  /// The controller steps on the last measurement and setpoint `sp[0]`; its output into `out[0]`.
  void control(const TrackingSetpoint<Scalar>* sp, TrackingOutput<Scalar>* out) noexcept { out[0] = v_.control(sp[0]); }
  /// The true plant flies `out[0]`'s command from t over `period`.
  void fly(const TrackingOutput<Scalar>* out, Scalar t, Scalar period, int substeps) noexcept {
    v_.fly(out[0].rotor_speed, t, period, substeps);
  }
  const State12<Scalar>& state(int) const noexcept { return v_.state(); }
  Receiver<Scalar>& receiver(int) noexcept { return v_.receiver(); }
  const Receiver<Scalar>& receiver(int) const noexcept { return v_.receiver(); }

 private:
  Vehicle<Scalar> v_{};
};

/// Up to N vehicles (`count`) in the lanes of one group: vehicles first .. first + count - 1 of a run. What
/// each computes agrees with its Vehicle to rounding (the lanes' sines: simd::sincos); its sensors, receiver,
/// random streams and gust phase are those of its Vehicle. Lanes beyond `count` fly lane 0's inputs and are
/// never read.
template <typename Scalar, int N>
class VehicleGroup {
  static_assert(std::is_same<Scalar, double>::value, "vehicles in lanes are double precision");
  static_assert(N >= 2 && N <= 16, "VehicleGroup<double, N>: 2 .. 16 lanes");

 public:
  static constexpr int kLanes = N;
  using Value = Lanes<N>;

  /// Keeps the previous configuration and returns the error if a Vehicle could not be configured so, or if
  /// what it would fly cannot fly in lanes (lanes_cannot_fly).
  Validation configure(const QuadrotorParams<double>& plant, const TrackingControllerParams<double>& control, double h,
                       const VehicleWorld<double>& world, long long seed, std::size_t first, int count,
                       double failsafe_timeout) {
    detail::Checker check;
    check.adopt(TrackingLanes<N>::validate(plant, control, h));
    if (check.ok()) check.adopt(world.validate(h));
    check.positive_or_off("failsafe_timeout", failsafe_timeout);
    const std::string why = lanes_cannot_fly(control, world.truth);
    check.require(why.empty(), "lanes", [&] { return "cannot fly these vehicles: " + why; });
    check.require(count >= 1 && count <= N, "count", [&] {
      return "= " + std::to_string(count) + " is out of range: allowed 1.." + std::to_string(N);
    });
    if (!check.ok()) return check.result();
    // One plant for all (no spread): vehicle `first`'s truth is every lane's.
    const VehicleTruth<double> truth = draw_vehicle_truth(plant, world.truth, seed, first);
    check.nested("truth", truth.validate()).nested("gust", world.gust.validate());
    if (!check.ok()) return check.result();
    ctrl_.configure(plant, control, h);
    quad_ = Quadrotor<double>(truth.params);
    gust_ = world.gust;
    count_ = count;
    common_gust_ = true;
    for (int l = 0; l < count; ++l) {
      const std::size_t i = first + std::size_t(l);
      phase_[l] = world.gust_phase(seed, i);
      common_gust_ = common_gust_ && phase_[l] == phase_[0];
      check.nested("sensors",
                   sensors_[l].configure(world.sensors,
                                         detail::vehicle_stream(seed, i, detail::VehiclePurpose::kSensors)));
      check.adopt(receiver_[l].configure(failsafe_timeout));
    }
    for (int l = count; l < N; ++l) phase_[l] = phase_[0];
    return check.result();
  }

  int count() const noexcept { return count_; }

  /// Vehicle l put down at `s0[l]` (l < count), as Vehicle::reset.
  void reset(const State12<double>* s0) noexcept {
    for (int l = 0; l < N; ++l) {
      const State12<double>& s = s0[l < count_ ? l : 0];
      for (int i = 0; i < kStateSize; ++i) state_(i)[l] = s(i);
      if (l >= count_) continue;
      truth_[l] = s;
      measured_[l] = s;
      sensors_[l].reset();
      receiver_[l].reset(s.template head<3>(), s(kPsi));
    }
    ctrl_.reset(state_);
  }

  void sense(State12<double>* reported) noexcept {
    for (int l = 0; l < count_; ++l) reported[l] = measured_[l] = sensors_[l].measure(truth_[l]);
  }

  /// The controllers step on their last measurements and the setpoints `sp[0 .. count)` (fed forward, as a
  /// Receiver's always are: lane 0's flag is every lane's); their outputs into `out[0 .. count)`.
  void control(const TrackingSetpoint<double>* sp, TrackingOutput<double>* out) noexcept {
    State12<Value> m;
    TrackingSetpoint<Value> x;
    x.feedforward = sp[0].feedforward;
    for (int l = 0; l < N; ++l) {
      const int src = l < count_ ? l : 0;
      const State12<double>& ml = measured_[src];
      const TrackingSetpoint<double>& s = sp[src];
      for (int i = 0; i < kStateSize; ++i) m(i)[l] = ml(i);
      for (int i = 0; i < 3; ++i) {
        x.position(i)[l] = s.position(i);
        x.velocity(i)[l] = s.velocity(i);
        x.acceleration(i)[l] = s.acceleration(i);
      }
      x.yaw[l] = s.yaw;
      x.yaw_rate[l] = s.yaw_rate;
      x.yaw_acceleration[l] = s.yaw_acceleration;
    }
    const TrackingLanesOutput<N> o = ctrl_.step(m, x);
    for (int l = 0; l < count_; ++l) {
      TrackingOutput<double>& r = out[l];
      for (int i = 0; i < 4; ++i) {
        r.rotor_speed(i) = o.rotor_speed(i)[l];
        r.wrench(i) = o.wrench(i)[l];
      }
      for (int i = 0; i < 3; ++i) {
        r.attitude_ref(i) = o.attitude_ref(i)[l];
        r.rate_ref(i) = o.rate_ref(i)[l];
      }
      r.saturated = o.saturated[l];
      r.rejected = o.rejected[std::size_t(l)];
      r.reinitialised = o.reinitialised[l];
      r.valid = o.valid[l];
    }
  }

  /// The true plants fly `out[0 .. count)`'s commands from t over `period` (TruePlant::advance without motor
  /// lag and drag: eq 5 and the gust).
  void fly(const TrackingOutput<double>* out, double t, double period, int substeps) noexcept {
    RotorSpeeds<Value> w;
    for (int l = 0; l < N; ++l)
      for (int i = 0; i < 4; ++i) w(i)[l] = out[l < count_ ? l : 0].rotor_speed(i);
    auto gust_at = [&](double tj) {
      Vector3<Value> d;
      if (common_gust_) {
        const Vector3<double> g = gust_.at(tj, phase_[0]);
        for (int a = 0; a < 3; ++a) d(a) = Value(g(a));
      } else {
        for (int l = 0; l < N; ++l) {
          const Vector3<double> g = gust_.at(tj, phase_[l]);  // the square wave's edges as Vehicle's
          for (int a = 0; a < 3; ++a) d(a)[l] = g(a);
        }
      }
      return d;
    };
    quad_.integrate(state_, w, t, period, substeps, gust_at);
    for (int l = 0; l < count_; ++l)
      for (int i = 0; i < kStateSize; ++i) truth_[l](i) = state_(i)[l];
  }

  const State12<double>& state(int l) const noexcept { return truth_[l]; }
  Receiver<double>& receiver(int l) noexcept { return receiver_[l]; }
  const Receiver<double>& receiver(int l) const noexcept { return receiver_[l]; }

 private:
  TrackingLanes<N> ctrl_{};
  Quadrotor<double> quad_{};
  GustParams<double> gust_{};
  State12<Value> state_{State12<Value>::Zero()};  // the true states, in lanes
  State12<double> truth_[N]{};                    // the same, vehicle by vehicle (sensors, records)
  State12<double> measured_[N]{};
  Sensors<double> sensors_[N]{};
  Receiver<double> receiver_[N]{};
  double phase_[N]{};
  int count_{1};
  bool common_gust_{true};
};

}  // namespace quadform
