// The ground station (paper Section III; docs/algorithm.md section 5): one pair controller per follower
// (eq 8-12), eq 13 to follower references, the integration of those references with its leash, the leader's
// mission reference, and the choice of a new leader when the leader fails. It sees only what the vehicles
// report (their onboard measurements) plus its own measurement error Delta(t) (`[noise]`).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "quadform/comm/link.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/formation/pair_controller.hpp"
#include "quadform/formation/relative_motion.hpp"
#include "quadform/formation/schedule.hpp"
#include "quadform/formation/trajectory.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

/// The ground station's measurement error (the paper's Delta(t)): Gaussian, seeded by sim.seed.
template <typename Scalar>
struct NoiseParams {
  Scalar position_std{0};  ///< [m] [0, inf)
  Scalar yaw_std_deg{0};   ///< [deg] [0, inf)

  Validation validate() const {
    detail::Checker c;
    c.non_negative("position_std", position_std).non_negative("yaw_std_deg", yaw_std_deg);
    return c.result();
  }
};

/// What the followers' pair controllers take from the leader at a station step: its measurement and its
/// reference's velocity and yaw rate (GroundStation::leader_view after begin_step). A copy, so that the
/// followers of a step may be stepped after the leader has moved on (docs/algorithm.md section 6, "Swarms").
template <typename Scalar>
struct LeaderView {
  State12<Scalar> measured{State12<Scalar>::Zero()};
  YawFrame<Scalar> frame{};  ///< of measured(kPsi), shared by the followers' pairs
  Vector3<Scalar> velocity{Vector3<Scalar>::Zero()};  ///< [m/s] of its reference packet
  Scalar yaw_rate{0};                                 ///< [rad/s] of its reference packet
};

template <typename Scalar>
class GroundStation {
 public:
  /// Set-up (allocates): `delays[i]` is vehicle i's link delay (the pair's tau); `seed` seeds Delta(t); `h` is
  /// the vehicles' control period (the station steps at formation.period, `period()`). Keeps the previous
  /// configuration and returns the error if `formation` (at h), `leader`, `noise`, the schedule (for
  /// delays.size() - 1 followers) or a delay is invalid.
  Validation configure(const FormationParams<Scalar>& formation, const LeaderTrajectory<Scalar>& leader,
                       const std::vector<FormationInterval<Scalar>>& schedule, const NoiseParams<Scalar>& noise,
                       const std::vector<Scalar>& delays, Scalar h, std::uint64_t seed) {
    detail::Checker check;
    check.positive("h", h);
    if (check.ok()) check.nested("formation", formation.validate(h));
    check.nested("leader", leader.validate()).nested("noise", noise.validate());
    check.require(delays.size() >= 2, "vehicles", "needs at least 2 entries (a leader and at least one follower)");
    for (std::size_t i = 0; i < delays.size(); ++i) check.non_negative("delay", delays[i]);
    if (check.ok()) check.adopt(validate_schedule(schedule, delays.size() - 1));
    if (!check.ok()) return check.result();
    formation_ = formation;
    leader_trajectory_ = leader;
    leader_path_ = leader.path();
    leader_heading_ = leader.heading();
    leader_feedforward_ = formation.leader_feedforward == "reference" ? LeaderFeedforward::kReference
                          : formation.leader_feedforward == "measured" ? LeaderFeedforward::kMeasured
                                                                         : LeaderFeedforward::kNone;
    smith_ = formation.predictor == "smith";
    schedule_ = schedule;
    noise_ = noise;
    h_ = formation.station_period(h);
    seed_ = seed;
    nv_ = delays.size();
    pair_.assign(nv_, PairController<Scalar>{});
    for (std::size_t i = 0; i < nv_; ++i) pair_[i].configure(formation, h_, delays[i]);
    commanded_.assign(nv_, ReferencePacket<Scalar>{});
    measured_.assign(nv_, State12<Scalar>::Zero());
    failed_.assign(nv_, false);
    alive_.assign(nv_ - 1, false);
    return std::nullopt;
  }

  /// The vehicles at their initial states: each reference starts where its vehicle is, vehicle 0 leads.
  void reset(const std::vector<State12<Scalar>>& initial) noexcept {
    for (std::size_t i = 0; i < nv_; ++i) {
      commanded_[i] = ReferencePacket<Scalar>{};
      commanded_[i].position = initial[i].template head<3>();
      commanded_[i].yaw = initial[i](kPsi);
      failed_[i] = false;
    }
    for (std::size_t i = 1; i < nv_; ++i) pair_[i].reset(relative_state(initial[0], initial[i]));
    leader_ = 0;
    remap_base_ = -1;
    trajectory_shift_.setZero();
    yaw_shift_ = Scalar(0);
    rng_.seed(seed_);
    normal_.reset();
  }

  /// The leader fails at t (interval iv): it is dropped, the new leader is the surviving follower with the
  /// smallest offset, the offsets are remapped around it and the new pairs start from the reported states.
  /// Returns the 0-based index of the new leader, or -1 if none survives.
  int fail_leader(std::size_t iv, Scalar t, const std::vector<State12<Scalar>>& reported) noexcept {
    failed_[leader_] = true;
    for (std::size_t i = 1; i < nv_; ++i) alive_[slot(i)] = !failed_[i];
    const int chosen = select_new_leader(schedule_[iv], alive_);
    if (chosen < 0) return -1;
    leader_ = static_cast<std::size_t>(chosen) + 1;
    remap_base_ = chosen;
    const ReferencePacket<Scalar> traj = leader_trajectory_.sample(t, leader_path_, leader_heading_);
    // p_ref of the new leader at this step (its command of the last step, integrated once more).
    trajectory_shift_ = commanded_[leader_].position + h_ * commanded_[leader_].velocity - traj.position;
    yaw_shift_ = commanded_[leader_].yaw + h_ * commanded_[leader_].yaw_rate - traj.yaw;
    const Scalar psi_l = reported[leader_](kPsi);
    for (std::size_t i = 0; i < nv_; ++i) {
      if (failed_[i] || i == leader_) continue;
      pair_[i].reset(relative_state(reported[leader_], reported[i]),
                     to_leader_frame(commanded_[i].velocity, commanded_[i].yaw_rate, psi_l));
    }
    return static_cast<int>(leader_);
  }

  /// Station step k (counted at the station's own period; k = 0 the first) at t in interval iv: measure (the
  /// reports plus Delta(t)), the leader's mission reference, each follower's pair controller, eq 13 and the
  /// integration. The packets are then `packet(i)`.
  void step(long k, std::size_t iv, Scalar t, const std::vector<State12<Scalar>>& reported) noexcept {
    begin_step(t, reported);
    step_followers(k, iv, t, 0, nv_, reported, leader_view());
  }

  /// The first part of `step`: the measurement and the leader's reference. With noise (`noisy()`) every
  /// report is measured here (one random stream, in vehicle order); without, only the leader's, and each
  /// follower's in its `step_followers`. `step_followers` over every vehicle, given `leader_view()`, then
  /// completes the step; its ranges are independent (each touches only its own vehicles), so they may run on
  /// different threads, and, without noise, later than the leader's next steps.
  void begin_step(Scalar t, const std::vector<State12<Scalar>>& reported) noexcept {
    measure(reported);
    if (failed_[leader_]) return;
    ReferencePacket<Scalar>& p = commanded_[leader_];
    const Scalar last_yaw = p.yaw;  // its yaw reference of the last station step (at a reset: where it starts)
    p = leader_trajectory_.sample(t, leader_path_, leader_heading_);
    p.position += trajectory_shift_;
    p.yaw += yaw_shift_;
    // formation.leader_yaw_rate_max_deg: the leader's yaw reference turns no faster than that.
    const Scalar turn = wrap_angle(p.yaw - last_yaw), rate_max = deg_to_rad(formation_.leader_yaw_rate_max_deg);
    if (std::abs(turn) > rate_max * h_) {
      p.yaw = last_yaw + std::copysign(rate_max * h_, turn);
      p.yaw_rate = std::copysign(rate_max, turn);
      p.yaw_acceleration = Scalar(0);
    }
    // The leash holds the leader too (a leader back from a link outage rejoins its trajectory at a bounded
    // pace instead of stepping onto where it has gone; docs/algorithm.md section 5).
    leash(p.position, measured_[leader_]);
  }

  /// The leader as the followers' pairs see it at this station step (after begin_step).
  LeaderView<Scalar> leader_view() const noexcept {
    return {measured_[leader_], YawFrame<Scalar>(measured_[leader_](kPsi)), commanded_[leader_].velocity,
            commanded_[leader_].yaw_rate};
  }

  /// The followers among vehicles [begin, end) at station step k, on their `reported` states (without noise;
  /// with it, on begin_step's measurement) and the leader's `view` of that step: pair controller (eq 8-12),
  /// eq 13 and the integration over the station's period.
  void step_followers(long k, std::size_t iv, Scalar t, std::size_t begin, std::size_t end,
                      const std::vector<State12<Scalar>>& reported, const LeaderView<Scalar>& view) noexcept {
    const Scalar psi_now = view.measured(kPsi);
    // formation.leader_feedforward: the leader's velocity and yaw rate (measured, or of its reference).
    const bool feedforward = leader_feedforward_ != LeaderFeedforward::kNone;
    State12<Scalar> leader = view.measured;
    const bool reference = leader_feedforward_ == LeaderFeedforward::kReference;
    const bool look_ahead = reference && smith_;
    if (reference) {
      leader.template segment<3>(kU) = view.velocity;
      leader(kR) = view.yaw_rate;
    }
    const bool noiseless = !noisy();
    for (std::size_t i = begin; i < end; ++i) {
      if (failed_[i] || i == leader_) continue;
      if (noiseless) measured_[i] = reported[i];
      ReferencePacket<Scalar>& p = commanded_[i];
      const Vector4<Scalar> lam = relative_state(view.measured, measured_[i], view.frame);
      const Vector4<Scalar> ref = offset(iv, i);
      // formation.leader_feedforward: eq 7's f from the leader's velocity and yaw rate, its rotation terms at
      // the commanded offset (at the measured one a follower far out in a turning frame would be asked for
      // r1 |lambda|, beyond what it can fly; the ESO takes the difference).
      const Vector4<Scalar> known = feedforward ? formation_f(ref, leader, view.frame) : Vector4<Scalar>::Zero();
      Vector4<Scalar> known_then = known;
      // "smith" on the leader's reference: its velocity and yaw rate when this command acts, tau_i - tau_L on
      // its reference, in its frame then (its yaw turned on by its yaw rate over tau_i). Eq 13 then converts
      // in that frame too (the paper converts at psi_L of now).
      const Scalar lead = pair_[i].tau() - pair_[leader_].tau();
      const bool ahead = look_ahead && lead > Scalar(0);
      const Scalar psi_l = ahead ? psi_now + pair_[i].tau() * leader(kR) : psi_now;
      const YawFrame<Scalar> frame_l = ahead ? YawFrame<Scalar>(psi_l) : view.frame;
      if (ahead) {
        const ReferencePacket<Scalar> then = leader_trajectory_.sample(t + lead, leader_path_, leader_heading_);
        State12<Scalar> later = leader;
        later.template segment<3>(kU) = then.velocity;
        later(kR) = then.yaw_rate;
        later(kPsi) = psi_l;
        known_then = formation_f(ref, later, frame_l);
      }
      const PairCommand<Scalar> cmd = pair_[i].step(lam, ref, known, known_then);
      p.stamp = t;
      if (k > 0) {  // p_ref(k) = p_ref(k-1) + h v_ref(k-1)
        p.position += h_ * p.velocity;
        p.yaw += h_ * p.yaw_rate;
      }
      // Not in the paper (formation.reference_leash, off by default): the integrated reference may not run
      // further than the leash ahead of where the follower is measured (anti-windup of the integration).
      leash(p.position, measured_[i]);
      p.velocity = to_earth_frame(cmd.u, frame_l);  // eq 13
      p.acceleration = to_earth_frame(cmd.u_rate, frame_l);
      if (feedforward) {  // d/dt of eq 13 with the frame's rotation: + r_L (-v_y, v_x, 0)
        p.acceleration += leader(kR) * Vector3<Scalar>(-p.velocity(1), p.velocity(0), Scalar(0));
      }
      p.yaw_rate = cmd.u(3);
      p.yaw_acceleration = cmd.u_rate(3);
    }
  }

  /// lambda_ref of vehicle i in interval iv (after a failure: relative to the new leader's slot).
  Vector4<Scalar> offset(std::size_t iv, std::size_t i) const noexcept {
    Vector4<Scalar> off = schedule_[iv].offset(slot(i));
    if (remap_base_ >= 0) off -= schedule_[iv].offset(static_cast<std::size_t>(remap_base_));
    return off;
  }

  const ReferencePacket<Scalar>& packet(std::size_t i) const noexcept { return commanded_[i]; }
  bool failed(std::size_t i) const noexcept { return failed_[i]; }
  /// The station measures with an error (`[noise]`): begin_step draws it for every vehicle, in order.
  bool noisy() const noexcept { return noise_.position_std > Scalar(0) || noise_.yaw_std_deg > Scalar(0); }
  std::size_t leader() const noexcept { return leader_; }
  /// [s] the station's period (formation.period, or the vehicles' control period).
  Scalar period() const noexcept { return h_; }

 private:
  /// Follower slot of vehicle i in the schedule lists (vehicle 0, the first leader, has none).
  static std::size_t slot(std::size_t i) noexcept { return i - 1; }

  /// formation.reference_leash: `position` pulled back to within the leash of the measured vehicle.
  void leash(Vector3<Scalar>& position, const State12<Scalar>& measured) const noexcept {
    const Vector3<Scalar> lead = position - measured.template head<3>();
    const Scalar leash = formation_.reference_leash;
    if (lead.squaredNorm() > leash * leash) position = measured.template head<3>() + lead * (leash / lead.norm());
  }

  /// Without noise only the leader (the followers are measured in step_followers); with it every vehicle.
  void measure(const std::vector<State12<Scalar>>& reported) noexcept {
    if (!noisy()) {
      measured_[leader_] = reported[leader_];
      return;
    }
    const Scalar yaw_std = deg_to_rad(noise_.yaw_std_deg);
    for (std::size_t i = 0; i < nv_; ++i) {
      measured_[i] = reported[i];
      for (int a = 0; a < 3; ++a) measured_[i](kX + a) += noise_.position_std * Scalar(normal_(rng_));
      measured_[i](kPsi) += yaw_std * Scalar(normal_(rng_));
    }
  }

  FormationParams<Scalar> formation_{};
  LeaderTrajectory<Scalar> leader_trajectory_{};
  LeaderPath leader_path_{LeaderPath::kRamp};  // leader_trajectory_'s kinds, parsed at configure
  LeaderHeading leader_heading_{LeaderHeading::kConstant};
  enum class LeaderFeedforward : std::uint8_t { kNone, kMeasured, kReference };
  LeaderFeedforward leader_feedforward_{LeaderFeedforward::kNone};  // formation.leader_feedforward, parsed
  bool smith_{false};                                               // formation.predictor == "smith"
  std::vector<FormationInterval<Scalar>> schedule_{};
  NoiseParams<Scalar> noise_{};
  Scalar h_{Scalar(0.01)};  // the station's period
  std::uint64_t seed_{0};
  std::size_t nv_{0};
  std::vector<PairController<Scalar>> pair_;
  std::vector<ReferencePacket<Scalar>> commanded_;  // what was last sent to each vehicle
  std::vector<State12<Scalar>> measured_;           // the reports plus Delta(t)
  std::vector<bool> failed_;
  std::vector<bool> alive_;  // per follower slot, for leader selection
  std::size_t leader_{0};
  int remap_base_{-1};  // after a failure: offsets are taken relative to this follower slot
  Vector3<Scalar> trajectory_shift_{Vector3<Scalar>::Zero()};
  Scalar yaw_shift_{0};
  std::mt19937_64 rng_{0};
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace quadform
