// The radio link from the ground station to one vehicle: a fixed-capacity buffer of time-stamped packets.
#pragma once

#include <cmath>
#include <string>

#include "quadform/detail/validate.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

/// What the ground station sends a vehicle every control period: the reference it is to track.
template <typename Scalar>
struct ReferencePacket {
  Scalar stamp{0};                                        ///< [s] when it was sent
  Vector3<Scalar> position{Vector3<Scalar>::Zero()};      ///< [m]
  Vector3<Scalar> velocity{Vector3<Scalar>::Zero()};      ///< [m/s]
  Vector3<Scalar> acceleration{Vector3<Scalar>::Zero()};  ///< [m/s^2]
  Scalar yaw{0};                                          ///< [rad]
  Scalar yaw_rate{0};                                     ///< [rad/s]
  Scalar yaw_acceleration{0};                             ///< [rad/s^2]
};

/// A one-way link with delay `tau`: a packet sent at step k is delivered at step `k + ceil(tau/h - 1e-9)`
/// (the first sample at or after `t_k + tau`). The receiver takes the newest packet by stamp among those
/// delivered. Each packet carries its own delivery step, so per-packet delays (jitter) and drops (loss) fit
/// without changing the receiving side. A full buffer drops its oldest packet.
template <typename Scalar, int Capacity = 256>
class Link {
 public:
  static constexpr int capacity = Capacity;

  /// Validation of a delay for this link's capacity at control period h.
  static Validation validate_delay(Scalar tau, Scalar h) {
    detail::Checker c;
    c.in_range("delay", tau, 0.0, double(Capacity - 1) * double(h), false, false);
    return c.result();
  }

  /// Requires validate_delay(tau, h) to pass.
  void configure(Scalar tau, Scalar h) noexcept {
    delay_steps_ = static_cast<long>(std::ceil(double(tau) / double(h) - 1e-9));
    if (delay_steps_ < 0) delay_steps_ = 0;
    reset();
  }
  void reset() noexcept {
    head_ = 0;
    count_ = 0;
    have_newest_ = false;
  }

  long delay_steps() const noexcept { return delay_steps_; }

  /// Sends at step k; delivered at step k + delay_steps().
  void send(const ReferencePacket<Scalar>& p, long k) noexcept { push(p, k + delay_steps_); }

  /// The newest packet (by stamp) delivered by step k, into `out`. False if nothing newer than what was
  /// already received arrived (`out` is then untouched: the receiver keeps its last packet).
  bool receive(long k, ReferencePacket<Scalar>& out) noexcept {
    bool got = false;
    for (int i = 0; i < count_; ++i) {
      Slot& s = slots_[(head_ + i) % Capacity];
      if (s.delivered || s.arrival > k) continue;
      s.delivered = true;
      if (!have_newest_ || s.packet.stamp > newest_stamp_) {  // an older packet never replaces a newer one
        out = s.packet;
        newest_stamp_ = s.packet.stamp;
        have_newest_ = true;
        got = true;
      }
    }
    while (count_ > 0 && slots_[head_].delivered) {  // drop what is delivered from the front
      head_ = (head_ + 1) % Capacity;
      --count_;
    }
    return got;
  }

 private:
  struct Slot {
    ReferencePacket<Scalar> packet;
    long arrival{0};
    bool delivered{false};
  };
  void push(const ReferencePacket<Scalar>& p, long arrival) noexcept {
    if (count_ == Capacity) {  // full: the oldest goes
      head_ = (head_ + 1) % Capacity;
      --count_;
    }
    Slot& s = slots_[(head_ + count_) % Capacity];
    s.packet = p;
    s.arrival = arrival;
    s.delivered = false;
    ++count_;
  }

  Slot slots_[Capacity]{};
  int head_{0}, count_{0};
  long delay_steps_{0};
  Scalar newest_stamp_{0};
  bool have_newest_{false};
};

}  // namespace quadform
