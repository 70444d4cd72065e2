// The vehicle's side of the radio link (docs/algorithm.md section 5, "What crosses the radio"): the newest
// packet, the last reference flown on between packets, and the failsafe that holds position after silence.
#pragma once

#include "quadform/comm/link.hpp"
#include "quadform/control/tracking_controller.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

template <typename Scalar>
class Receiver {
 public:
  /// Keeps the previous configuration and returns the error if `failsafe_timeout` [s] is not in (0, inf].
  Validation configure(Scalar failsafe_timeout) {
    detail::Checker check;
    check.positive_or_off("failsafe_timeout", failsafe_timeout);
    if (!check.ok()) return check.result();
    failsafe_timeout_ = failsafe_timeout;
    return std::nullopt;
  }

  /// Before the first packet the vehicle holds where it starts (zero velocity and acceleration).
  void reset(const Vector3<Scalar>& position, Scalar yaw) noexcept {
    packet_ = ReferencePacket<Scalar>{};
    packet_.position = position;
    packet_.yaw = yaw;
    holding_ = false;
    frozen_ = false;
    last_heard_ = Scalar(0);
  }

  /// Step k at time t: the newest packet the link delivered, or after `failsafe_timeout` of silence the
  /// failsafe: hold the position and yaw measured now (zero velocity) until a packet arrives again.
  void hear(Link<Scalar>& link, long k, Scalar t, const State12<Scalar>& measured) noexcept {
    if (frozen_) return;
    if (link.receive(k, packet_)) {
      last_heard_ = t;
      holding_ = false;
    } else if (!holding_ && t - last_heard_ > failsafe_timeout_ - kEventTimeTolerance<Scalar>) {
      holding_ = true;
      hold_here(t, measured);
    }
  }

  /// Stops listening for good and holds the measured position and yaw (a failed leader).
  void freeze(Scalar t, const State12<Scalar>& measured) noexcept {
    frozen_ = true;
    hold_here(t, measured);
  }

  /// What the controller tracks at t: between packets (loss, jitter) the last reference flown on at its
  /// velocity from when it arrived (with a packet every step, the packet itself).
  TrackingSetpoint<Scalar> setpoint(Scalar t) const noexcept {
    const ReferencePacket<Scalar>& r = packet_;
    const Scalar since = holding_ || frozen_ ? Scalar(0) : t - last_heard_;
    TrackingSetpoint<Scalar> sp;
    sp.feedforward = true;
    sp.position = r.position + since * r.velocity;
    sp.velocity = r.velocity;
    sp.acceleration = r.acceleration;
    sp.yaw = r.yaw + since * r.yaw_rate;
    sp.yaw_rate = r.yaw_rate;
    sp.yaw_acceleration = r.yaw_acceleration;
    return sp;
  }

  const ReferencePacket<Scalar>& packet() const noexcept { return packet_; }
  bool holding() const noexcept { return holding_; }

 private:
  void hold_here(Scalar t, const State12<Scalar>& measured) noexcept {
    packet_ = ReferencePacket<Scalar>{};
    packet_.stamp = t;
    packet_.position = measured.template head<3>();
    packet_.yaw = measured(kPsi);
  }

  ReferencePacket<Scalar> packet_{};
  Scalar failsafe_timeout_{Scalar(0.5)};
  Scalar last_heard_{0};
  bool holding_{false};
  bool frozen_{false};
};

}  // namespace quadform
