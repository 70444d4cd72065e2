// The radio link from the ground station to one vehicle: a fixed-capacity buffer of time-stamped packets.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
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

/// Faults of a link (section `link` of a scenario): loss, in bursts or not, and jitter; and how long a vehicle
/// waits without hearing anything before its failsafe holds position. All off by default (the paper's link).
template <typename Scalar>
struct LinkParams {
  Scalar loss_probability{0};   ///< fraction of packets lost in the long run, [0, 1)
  Scalar loss_burst_length{1};  ///< mean number of packets in a run of losses, [1, inf); 1: independent losses
  Scalar jitter_max{0};         ///< [s] each packet's delay is tau + U[0, jitter_max], [0, inf)
  Scalar failsafe_timeout{Scalar(0.5)};  ///< [s] silence after which a vehicle holds its position, (0, inf]

  Validation validate() const {
    detail::Checker c;
    c.in_range("loss_probability", loss_probability, 0.0, 1.0, false, true);
    c.in_range("loss_burst_length", loss_burst_length, 1.0, INFINITY, false, true);
    c.non_negative("jitter_max", jitter_max);
    c.positive_or_off("failsafe_timeout", failsafe_timeout);
    if (c.ok() && loss_burst_length > Scalar(1)) {
      // Gilbert-Elliott: leave the lossy state with q = 1/B, enter it with p = L q / (1 - L) <= 1.
      const double q = 1.0 / double(loss_burst_length);
      const double p = double(loss_probability) * q / (1.0 - double(loss_probability));
      c.require(p <= 1.0, "loss_burst_length", [&] {
        return "= " + detail::num(double(loss_burst_length)) + " is too short for loss_probability = " +
               detail::num(double(loss_probability)) + ": allowed [L / (1 - L), inf)";
      });
    }
    return c.result();
  }
};

/// How many control periods h a delay takes: ceil(delay / h - kDelayStepTolerance), at least 0 (a delay within
/// 1e-9 of a whole number of steps, as a rounded k h is, takes that number). The link and the Smith predictor's
/// store both count with it.
inline constexpr double kDelayStepTolerance = 1e-9;
template <typename Scalar>
long delay_steps(Scalar delay, Scalar h) noexcept {
  const long n = static_cast<long>(std::ceil(double(delay) / double(h) - kDelayStepTolerance));
  return n < 0 ? 0 : n;
}

/// A one-way link with delay `tau`: a packet sent at step k is delivered at step `k + ceil(tau/h - 1e-9)`
/// (the first sample at or after `t_k + tau`), or with jitter `j ~ U[0, jitter_max]` at
/// `k + ceil((tau + j)/h - 1e-9)`; the loss model may drop it. The receiver takes the newest packet by stamp
/// among those delivered, so packets that arrive out of order never replace a newer one. A full buffer drops
/// its oldest packet. The faults draw from the link's own generator, seeded at configuration.
template <typename Scalar, int Capacity = 256>
class Link {
 public:
  static constexpr int capacity = Capacity;

  /// Validation of a delay (plus the largest jitter) for this link's capacity at control period h.
  static Validation validate_delay(Scalar tau, Scalar h, Scalar jitter_max = Scalar(0)) {
    detail::Checker c;
    const double cap = double(Capacity - 1) * double(h);
    c.in_range("delay", tau, 0.0, cap - double(jitter_max), false, false);
    return c.result();
  }

  /// Keeps the previous configuration and returns the error if h, `faults` or the delay (validate_delay) is
  /// invalid. `seed` seeds the faults.
  Validation configure(Scalar tau, Scalar h, const LinkParams<Scalar>& faults = LinkParams<Scalar>{},
                       std::uint64_t seed = 0) {
    detail::Checker check;
    check.positive("h", h).adopt(faults.validate());
    if (check.ok()) check.adopt(validate_delay(tau, h, faults.jitter_max));
    if (!check.ok()) return check.result();
    h_ = h;
    tau_ = tau;
    delay_steps_ = steps_for(tau);
    faults_ = faults;
    const double q = 1.0 / double(faults.loss_burst_length);
    leave_bad_ = q;
    enter_bad_ = double(faults.loss_probability) * q / (1.0 - double(faults.loss_probability));
    seed_ = seed;
    reset();
    return std::nullopt;
  }
  void reset() noexcept {
    head_ = 0;
    count_ = 0;
    have_newest_ = false;
    bad_ = false;
    rng_.seed(seed_);
    uniform_.reset();
  }

  long delay_steps() const noexcept { return delay_steps_; }

  /// Sends at step k: delivered at step k + delay_steps() (plus its jitter), unless the loss model drops it.
  void send(const ReferencePacket<Scalar>& p, long k) noexcept {
    if (faults_.loss_probability > Scalar(0) && lost()) return;
    long steps = delay_steps_;
    if (faults_.jitter_max > Scalar(0)) {
      steps = steps_for(tau_ + faults_.jitter_max * Scalar(uniform_(rng_)));
    }
    push(p, k + steps);
  }

  /// The newest packet (by stamp) delivered by step k, into `out`. False if nothing newer than what was
  /// already received arrived (`out` is then untouched: the receiver keeps its last packet).
  bool receive(long k, ReferencePacket<Scalar>& out) noexcept {
    bool got = false;
    // Without jitter the packets arrive in the order they were sent: the first one not yet due ends the
    // search (the buffer is kept as arrays, so the search reads the arrival steps only).
    const bool in_order = !(faults_.jitter_max > Scalar(0));
    for (int i = 0; i < count_; ++i) {
      const int s = (head_ + i) % Capacity;
      if (delivered_[s]) continue;
      if (arrival_[s] > k) {
        if (in_order) break;
        continue;
      }
      delivered_[s] = true;
      if (!have_newest_ || packet_[s].stamp > newest_stamp_) {  // an older packet never replaces a newer one
        out = packet_[s];
        newest_stamp_ = packet_[s].stamp;
        have_newest_ = true;
        got = true;
      }
    }
    while (count_ > 0 && delivered_[head_]) {  // drop what is delivered from the front
      head_ = (head_ + 1) % Capacity;
      --count_;
    }
    return got;
  }

 private:
  long steps_for(Scalar delay) const noexcept { return quadform::delay_steps(delay, h_); }
  /// The loss model: independent (burst length 1) or Gilbert-Elliott with mean burst length B.
  bool lost() noexcept {
    if (faults_.loss_burst_length <= Scalar(1)) return uniform_(rng_) < double(faults_.loss_probability);
    bad_ = bad_ ? uniform_(rng_) >= leave_bad_ : uniform_(rng_) < enter_bad_;
    return bad_;
  }

  void push(const ReferencePacket<Scalar>& p, long arrival) noexcept {
    if (count_ == Capacity) {  // full: the oldest goes
      head_ = (head_ + 1) % Capacity;
      --count_;
    }
    const int s = (head_ + count_) % Capacity;
    packet_[s] = p;
    arrival_[s] = arrival;
    delivered_[s] = false;
    ++count_;
  }

  // The small state first (one cache line or two), then the buffer, slot s of each array together.
  int head_{0}, count_{0};
  long delay_steps_{0};
  Scalar h_{Scalar(0.01)};
  Scalar tau_{0};
  LinkParams<Scalar> faults_{};
  double enter_bad_{0}, leave_bad_{1};
  bool bad_{false};
  bool have_newest_{false};
  Scalar newest_stamp_{0};
  std::uint64_t seed_{0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  long arrival_[Capacity]{};
  bool delivered_[Capacity]{};
  ReferencePacket<Scalar> packet_[Capacity]{};
  std::mt19937_64 rng_{0};
};

}  // namespace quadform
