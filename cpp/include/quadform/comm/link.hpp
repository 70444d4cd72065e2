// The radio link from the ground station to one vehicle: a fixed-capacity buffer of time-stamped packets.
#pragma once

#include <cmath>
#include <cstdint>
#include <new>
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
/// among those delivered, so packets that arrive out of order never replace a newer one. The faults draw from
/// the link's own generator, seeded at configuration.
///
/// The buffer: `Capacity` slots in the object (nothing is allocated), a first-in first-out ring that drops its
/// oldest packet when all Capacity are in flight. configure() starts it on the ring_slots() =
/// ceil((tau + jitter_max)/h - 1e-9) + 2 (at most Capacity) that one send and one receipt per step can keep
/// in flight (after the receipt at step k the oldest packet left is due after k, so it was sent after
/// k - ceil((tau + jitter_max)/h), and the send at k + 1 makes at most that many plus one); a caller that keeps
/// more in flight grows it to all Capacity slots, so what is delivered never depends on where the ring
/// starts. The slots are left unwritten until a packet is put in them, so the memory of those past the ring
/// is never touched: at a 0.15 s delay and 10 ms, 17 slots of 256, and about 10 kB of the link's 31.5 kB
/// resident (its generator's 2.5 kB state, the 4 kB pages).
template <typename Scalar, int Capacity = 256>
class Link {
 public:
  static constexpr int capacity = Capacity;

  Link() noexcept {}  // user-provided: the slots stay unwritten (a value-initialised Link is not zeroed)
  Link(const Link& o) noexcept : st_(o.st_) { copy_ring(o); }
  Link& operator=(const Link& o) noexcept {
    if (this != &o) {
      st_ = o.st_;
      copy_ring(o);
    }
    return *this;
  }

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
    st_.h = h;
    st_.tau = tau;
    st_.delay_steps = steps_for(tau);
    const long most = steps_for(tau + faults.jitter_max) + 2;
    st_.ring = int(most < long(Capacity) ? most : long(Capacity));
    st_.faults = faults;
    const double q = 1.0 / double(faults.loss_burst_length);
    st_.leave_bad = q;
    st_.enter_bad = double(faults.loss_probability) * q / (1.0 - double(faults.loss_probability));
    st_.seed = seed;
    reset();
    return std::nullopt;
  }
  void reset() noexcept {
    st_.head = 0;
    st_.count = 0;
    st_.have_newest = false;
    st_.bad = false;
    st_.rng.seed(st_.seed);
    st_.uniform.reset();
  }

  long delay_steps() const noexcept { return st_.delay_steps; }
  /// The slots of the ring (see the class comment): ring_slots() from configure(), Capacity once grown.
  int ring_slots() const noexcept { return st_.ring; }

  /// Sends at step k: delivered at step k + delay_steps() (plus its jitter), unless the loss model drops it.
  void send(const ReferencePacket<Scalar>& p, long k) noexcept {
    if (st_.faults.loss_probability > Scalar(0) && lost()) return;
    long steps = st_.delay_steps;
    if (st_.faults.jitter_max > Scalar(0)) {
      steps = steps_for(st_.tau + st_.faults.jitter_max * Scalar(st_.uniform(st_.rng)));
    }
    push(p, k + steps);
  }

  /// The newest packet (by stamp) delivered by step k, into `out`. False if nothing newer than what was
  /// already received arrived (`out` is then untouched: the receiver keeps its last packet).
  bool receive(long k, ReferencePacket<Scalar>& out) noexcept {
    bool got = false;
    // Without jitter the packets arrive in the order they were sent: the first one not yet due ends the
    // search (the buffer is kept as arrays, so the search reads the arrival steps only).
    const bool in_order = !(st_.faults.jitter_max > Scalar(0));
    for (int i = 0; i < st_.count; ++i) {
      const int s = slot(i);
      if (delivered_[s]) continue;
      if (arrival_[s] > k) {
        if (in_order) break;
        continue;
      }
      delivered_[s] = true;
      if (!st_.have_newest || slots_[s].packet.stamp > st_.newest_stamp) {  // an older one never replaces a newer one
        out = slots_[s].packet;
        st_.newest_stamp = slots_[s].packet.stamp;
        st_.have_newest = true;
        got = true;
      }
    }
    while (st_.count > 0 && delivered_[st_.head]) {  // drop what is delivered from the front
      st_.head = slot(1);
      --st_.count;
    }
    return got;
  }

 private:
  /// The i-th slot from the front of the ring.
  int slot(int i) const noexcept { return (st_.head + i) % st_.ring; }
  long steps_for(Scalar delay) const noexcept { return quadform::delay_steps(delay, st_.h); }
  /// The loss model: independent (burst length 1) or Gilbert-Elliott with mean burst length B.
  bool lost() noexcept {
    if (st_.faults.loss_burst_length <= Scalar(1)) return st_.uniform(st_.rng) < double(st_.faults.loss_probability);
    st_.bad = st_.bad ? st_.uniform(st_.rng) >= st_.leave_bad : st_.uniform(st_.rng) < st_.enter_bad;
    return st_.bad;
  }

  void push(const ReferencePacket<Scalar>& p, long arrival) noexcept {
    if (st_.count == st_.ring && st_.ring < Capacity) grow();
    if (st_.count == Capacity) {  // full: the oldest goes
      st_.head = slot(1);
      --st_.count;
    }
    const int s = slot(st_.count);
    ::new (static_cast<void*>(&slots_[s].packet)) ReferencePacket<Scalar>(p);
    arrival_[s] = arrival;
    delivered_[s] = false;
    ++st_.count;
  }

  /// A full ring below Capacity takes every slot: its packets from the front to its end move to the end of
  /// the buffer (the last first, as the two ranges may overlap); those that wrapped to slot 0 stay.
  void grow() noexcept {
    const int moved = st_.ring - st_.head, to = Capacity - moved;
    for (int j = moved - 1; j >= 0; --j) move_slot(st_.head + j, to + j);
    st_.head = to;
    st_.ring = Capacity;
  }
  void move_slot(int from, int to) noexcept {
    ::new (static_cast<void*>(&slots_[to].packet)) ReferencePacket<Scalar>(slots_[from].packet);
    arrival_[to] = arrival_[from];
    delivered_[to] = delivered_[from];
  }

  /// The packets in flight of `o` into the same slots of this link (only slots that hold one are read).
  void copy_ring(const Link& o) noexcept {
    for (int i = 0; i < st_.count; ++i) {
      const int s = slot(i);
      ::new (static_cast<void*>(&slots_[s].packet)) ReferencePacket<Scalar>(o.slots_[s].packet);
      arrival_[s] = o.arrival_[s];
      delivered_[s] = o.delivered_[s];
    }
  }

  /// Everything but the slots: written at construction and copied whole.
  struct State {
    int head{0}, count{0};
    int ring{Capacity};
    long delay_steps{0};
    Scalar h{Scalar(0.01)};
    Scalar tau{0};
    LinkParams<Scalar> faults{};
    double enter_bad{0}, leave_bad{1};
    bool bad{false};
    bool have_newest{false};
    Scalar newest_stamp{0};
    std::uint64_t seed{0};
    std::uniform_real_distribution<double> uniform{0.0, 1.0};
    std::mt19937_64 rng{0};
  };
  State st_{};
  // The slots, slot s of each array together; unwritten until push() puts a packet in slot s. A packet's
  // storage is a union (a ReferencePacket would construct its members), the packet made in it by placement new.
  long arrival_[Capacity];
  bool delivered_[Capacity];
  union Slot {
    Slot() noexcept {}
    ~Slot() {}
    ReferencePacket<Scalar> packet;
  };
  Slot slots_[Capacity];
};

}  // namespace quadform
