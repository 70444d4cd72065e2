// Simulation 2 of the paper: N vehicles, the ground station's pair controllers and the radio links, closed
// loop at a fixed step, recorded into preallocated arrays (docs/algorithm.md section 5).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadform/comm/link.hpp"
#include "quadform/control/tracking_controller.hpp"
#include "quadform/detail/math.hpp"
#include "quadform/detail/seed.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/formation/pair_controller.hpp"
#include "quadform/formation/relative_motion.hpp"
#include "quadform/formation/schedule.hpp"
#include "quadform/formation/trajectory.hpp"
#include "quadform/plant/gust.hpp"
#include "quadform/plant/quadrotor.hpp"
#include "quadform/sim/tracking_sim.hpp"

namespace quadform {

/// One vehicle of the formation: where it starts and the delay of its radio link.
template <typename Scalar>
struct VehicleConfig {
  Vector3<Scalar> position{Vector3<Scalar>::Zero()};  ///< [m] initial position (at rest, level)
  Scalar psi_deg{0};                                  ///< [deg] initial yaw
  Scalar delay{0};                                    ///< [s] tau of its link, [0, 2.55] at h = 0.01 s

  Validation validate(Scalar h, Scalar jitter_max) const {
    detail::Checker c;
    c.require(position.allFinite(), "position", "must be 3 finite numbers");
    c.finite("psi_deg", psi_deg);
    c.adopt(Link<Scalar>::validate_delay(delay, h, jitter_max));
    return c.result();
  }
};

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

template <typename Scalar>
struct EventParams {
  Scalar leader_failure_at{std::numeric_limits<Scalar>::infinity()};  ///< [s] [0, inf]; inf: never
  /// Link outages: rows [vehicle (numbered from 1), start [s], end [s]]; nothing reaches that vehicle meanwhile.
  std::vector<std::array<Scalar, 3>> link_outages{};

  Validation validate(std::size_t vehicles) const {
    detail::Checker c;
    c.require(leader_failure_at >= Scalar(0), "leader_failure_at",
              "= " + detail::num(double(leader_failure_at)) + " is out of range: allowed [0, inf]");
    for (std::size_t i = 0; i < link_outages.size() && c.ok(); ++i) {
      const auto& o = link_outages[i];
      const std::string row = "row " + std::to_string(i);
      c.require(o[0] >= Scalar(1) && o[0] <= Scalar(vehicles) && std::floor(o[0]) == o[0], "link_outages",
                row + ": vehicle = " + detail::num(double(o[0])) + " is out of range: allowed 1.." +
                    std::to_string(vehicles));
      c.require(std::isfinite(double(o[1])) && o[1] >= Scalar(0) && o[2] >= o[1], "link_outages",
                row + ": needs 0 <= start <= end");
    }
    return c.result();
  }

  bool in_outage(std::size_t vehicle, Scalar t) const noexcept {
    for (const auto& o : link_outages) {
      if (std::size_t(o[0]) == vehicle + 1 && t >= o[1] && t < o[2]) return true;
    }
    return false;
  }
};

/// Everything one Simulation-2 run needs; the sections mirror the scenario file. The defaults are the paper's
/// set-up (Table 2, Section V).
template <typename Scalar>
struct FormationScenario {
  SimParams<Scalar> sim{Scalar(50), Scalar(0.01), 1, 0};
  QuadrotorParams<Scalar> plant{};
  TrackingControllerParams<Scalar> control{};
  GustParams<Scalar> disturbance{};
  FormationParams<Scalar> formation{};
  LeaderTrajectory<Scalar> leader{};
  NoiseParams<Scalar> noise{};
  LinkParams<Scalar> link{};
  EventParams<Scalar> events{};
  std::vector<VehicleConfig<Scalar>> vehicles{
      {Vector3<Scalar>::Zero(), Scalar(10), Scalar(0)},
      {Vector3<Scalar>(Scalar(-3), Scalar(0), Scalar(0)), Scalar(0), Scalar(0.15)},
      {Vector3<Scalar>(Scalar(3), Scalar(0), Scalar(0)), Scalar(0), Scalar(0.10)}};
  std::vector<FormationInterval<Scalar>> schedule{
      {Scalar(0), {Scalar(-5), Scalar(5)}, {Scalar(-5), Scalar(-5)}, {Scalar(0), Scalar(0)}, {Scalar(0), Scalar(0)}},
      {Scalar(15), {Scalar(0), Scalar(0)}, {Scalar(-3), Scalar(-6)}, {Scalar(2), Scalar(4)}, {Scalar(0), Scalar(0)}},
      {Scalar(30), {Scalar(5), Scalar(-5)}, {Scalar(-5), Scalar(-5)}, {Scalar(0), Scalar(0)}, {Scalar(0), Scalar(0)}}};

  Validation validate() const {
    detail::Checker c;
    c.nested("sim", sim.validate());
    if (!c.ok()) return c.result();
    const Scalar h = sim.control_period;
    c.adopt(TrackingController<Scalar>::validate(plant, control, h));
    c.nested("disturbance", disturbance.validate()).nested("formation", formation.validate(h));
    c.nested("leader", leader.validate()).nested("noise", noise.validate()).nested("link", link.validate());
    c.nested("events", events.validate(vehicles.size()));
    Scalar largest_delay = Scalar(0);
    for (const auto& v : vehicles) largest_delay = std::max(largest_delay, v.delay);
    const Scalar room = Scalar(Link<Scalar>::capacity - 1) * h - largest_delay;
    c.require(!(link.jitter_max > room), "link.jitter_max",
              "= " + detail::num(double(link.jitter_max)) + " is out of range: allowed [0, " +
                  detail::num(double(room)) + "] (the link buffer holds " +
                  std::to_string(Link<Scalar>::capacity) + " samples, less the largest delay)");
    c.require(vehicles.size() >= 2, "vehicles",
              "has " + std::to_string(vehicles.size()) + " entries: needs a leader and at least one follower");
    for (std::size_t i = 0; i < vehicles.size() && c.ok(); ++i) {
      c.nested(("vehicles[" + std::to_string(i) + "]").c_str(), vehicles[i].validate(h, link.jitter_max));
    }
    if (c.ok()) c.adopt(validate_schedule(schedule, vehicles.size() - 1));
    return c.result();
  }
};

/// Time series of a formation run: rows k at t_k = k h; per vehicle i, columns [12 i, 12 i + 12) of the
/// 12-wide arrays and [4 i, 4 i + 4) of the 4-wide ones (Python reshapes to (n, N, 12) and (n, N, 4)).
template <typename Scalar>
struct FormationRecord {
  using Rows = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  long vehicles{0};
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> t;
  Rows state, reference, control, rotor_speed;
  Rows lambda, lambda_ref;  ///< each vehicle relative to the current leader; NaN for the leader and a failed one
  Eigen::Matrix<int, Eigen::Dynamic, 1> leader;  ///< 0-based index of the leader at each row
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> separation;  ///< [m] the smallest distance between two vehicles
  Eigen::Matrix<std::int8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> failsafe;  ///< 1: holding (n x N)
  long rows{0};
  bool diverged{false};
  Scalar diverged_at{std::numeric_limits<Scalar>::quiet_NaN()};
  int failed_leader{-1};  ///< 0-based index of the vehicle that failed, or -1
  int new_leader{-1};     ///< 0-based index of the leader chosen after the failure, or -1
  Scalar failed_at{std::numeric_limits<Scalar>::quiet_NaN()};

  void resize(long n, long nv) {
    vehicles = nv;
    t.resize(n);
    state.resize(n, 12 * nv);
    reference.resize(n, 12 * nv);
    control.resize(n, 4 * nv);
    rotor_speed.resize(n, 4 * nv);
    lambda.resize(n, 4 * nv);
    lambda_ref.resize(n, 4 * nv);
    leader.resize(n);
    separation.resize(n);
    failsafe.resize(n, nv);
  }
  void shrink(long n) {
    t.conservativeResize(n);
    state.conservativeResize(n, Eigen::NoChange);
    reference.conservativeResize(n, Eigen::NoChange);
    control.conservativeResize(n, Eigen::NoChange);
    rotor_speed.conservativeResize(n, Eigen::NoChange);
    lambda.conservativeResize(n, Eigen::NoChange);
    lambda_ref.conservativeResize(n, Eigen::NoChange);
    leader.conservativeResize(n);
    separation.conservativeResize(n);
    failsafe.conservativeResize(n, Eigen::NoChange);
  }
};

/// The closed loop of Simulation 2 (docs/algorithm.md section 5), set up once: vehicles, links, the ground
/// station. Requires `sc.validate()` to pass. The constructor allocates; `run()` does not (the record must have
/// been allocated for at least `rows_needed()` rows of `vehicles()` vehicles: `fit()`).
template <typename Scalar>
class FormationSimulation {
 public:
  explicit FormationSimulation(const FormationScenario<Scalar>& sc)
      : sc_(sc),
        plant_(sc.plant),
        nv_(sc.vehicles.size()),
        ctrl_(nv_),
        link_(nv_),
        state_(nv_),
        onboard_(nv_),
        commanded_(nv_),
        measured_(nv_),
        pair_(nv_),
        failed_(nv_),
        holding_(nv_),
        last_heard_(nv_),
        alive_(nv_ - 1) {
    const auto seed = static_cast<std::uint64_t>(sc.sim.seed);
    for (std::size_t i = 0; i < nv_; ++i) {
      ctrl_[i].configure(sc.plant, sc.control, sc.sim.control_period);
      link_[i].configure(sc.vehicles[i].delay, sc.sim.control_period, sc.link, detail::derive_seed(seed, i + 1));
      pair_[i].configure(sc.formation, sc.sim.control_period, sc.vehicles[i].delay);
    }
  }

  using Record = FormationRecord<Scalar>;

  long rows_needed() const { return sc_.sim.steps() + 1; }
  long vehicles() const { return static_cast<long>(nv_); }

  /// Allocates `rec` for this run unless it already holds at least `rows_needed()` rows of `vehicles()`
  /// vehicles (a reused buffer).
  void fit(Record& rec) const {
    if (rec.t.size() < rows_needed() || rec.vehicles != vehicles()) rec.resize(rows_needed(), vehicles());
  }

  void run(FormationRecord<Scalar>& rec) noexcept {
    reset();
    const Scalar h = sc_.sim.control_period;
    const long n_steps = sc_.sim.steps();
    rec.diverged = false;
    rec.failed_leader = rec.new_leader = -1;
    long k = 0;
    for (; k <= n_steps; ++k) {
      const Scalar t = Scalar(k) * h;
      const std::size_t iv = interval_at(sc_.schedule, t);
      if (rec.failed_leader < 0 && t + kEventTimeTolerance<Scalar> >= sc_.events.leader_failure_at) {
        fail_leader(rec, iv, t);
      }
      measure();
      ground_station(k, iv, t);
      const bool diverged = fly_and_record(rec, k, iv, t);
      if (diverged) {
        rec.diverged = true;
        rec.diverged_at = t;
        ++k;
        break;
      }
      if (k < n_steps) {
        for (std::size_t i = 0; i < nv_; ++i) {
          const RotorSpeeds<Scalar> w = rec.rotor_speed.row(k).segment(static_cast<long>(4 * i), 4).transpose();
          plant_.integrate(state_[i], w, t, h, sc_.sim.plant_substeps, sc_.disturbance);
        }
      }
    }
    rec.rows = k;
  }

 private:
  void reset() noexcept {
    for (std::size_t i = 0; i < nv_; ++i) {
      const auto& v = sc_.vehicles[i];
      state_[i].setZero();
      state_[i].template segment<3>(kX) = v.position;
      state_[i](kPsi) = deg_to_rad(v.psi_deg);
      ctrl_[i].reset(state_[i]);
      link_[i].reset();
      onboard_[i] = ReferencePacket<Scalar>{};
      onboard_[i].position = v.position;  // held until the first packet arrives
      onboard_[i].yaw = state_[i](kPsi);
      commanded_[i] = onboard_[i];
      failed_[i] = false;
      holding_[i] = false;
      last_heard_[i] = Scalar(0);
    }
    for (std::size_t i = 1; i < nv_; ++i) pair_[i].reset(relative_state(state_[0], state_[i]));
    leader_ = 0;
    remap_base_ = -1;
    trajectory_shift_.setZero();
    yaw_shift_ = Scalar(0);
    rng_.seed(detail::derive_seed(static_cast<std::uint64_t>(sc_.sim.seed), 0));
    normal_.reset();
  }

  /// Follower slot of vehicle i in the schedule lists (vehicle 0, the first leader, has none).
  static std::size_t slot(std::size_t i) noexcept { return i - 1; }

  Vector4<Scalar> offset_of(std::size_t iv, std::size_t i) const noexcept {
    Vector4<Scalar> off = sc_.schedule[iv].offset(slot(i));
    if (remap_base_ >= 0) off -= sc_.schedule[iv].offset(static_cast<std::size_t>(remap_base_));
    return off;
  }

  /// The leader holds where it is; the ground station picks the new leader and remaps (section 5).
  void fail_leader(FormationRecord<Scalar>& rec, std::size_t iv, Scalar t) noexcept {
    const Scalar h = sc_.sim.control_period;
    failed_[leader_] = true;
    ReferencePacket<Scalar> hold;
    hold.stamp = t;
    hold.position = state_[leader_].template segment<3>(kX);
    hold.yaw = state_[leader_](kPsi);
    onboard_[leader_] = hold;
    rec.failed_leader = static_cast<int>(leader_);
    rec.failed_at = t;
    for (std::size_t i = 1; i < nv_; ++i) alive_[slot(i)] = !failed_[i];
    const int chosen = select_new_leader(sc_.schedule[iv], alive_);
    if (chosen < 0) return;
    rec.new_leader = chosen + 1;
    leader_ = static_cast<std::size_t>(chosen) + 1;
    remap_base_ = chosen;
    const ReferencePacket<Scalar> traj = sc_.leader.sample(t);
    // p_ref of the new leader at this step (its command of the last step, integrated once more).
    trajectory_shift_ = commanded_[leader_].position + h * commanded_[leader_].velocity - traj.position;
    yaw_shift_ = commanded_[leader_].yaw + h * commanded_[leader_].yaw_rate - traj.yaw;
    for (std::size_t i = 0; i < nv_; ++i) {
      if (failed_[i] || i == leader_) continue;
      const Scalar psi_l = state_[leader_](kPsi);
      pair_[i].reset(relative_state(state_[leader_], state_[i]),
                     to_leader_frame(commanded_[i].velocity, commanded_[i].yaw_rate, psi_l));
    }
  }

  /// 1. What the ground station measures (with the configured noise).
  void measure() noexcept {
    const bool noisy = sc_.noise.position_std > Scalar(0) || sc_.noise.yaw_std_deg > Scalar(0);
    const Scalar yaw_std = deg_to_rad(sc_.noise.yaw_std_deg);
    for (std::size_t i = 0; i < nv_; ++i) {
      measured_[i] = state_[i];
      if (noisy) {
        for (int a = 0; a < 3; ++a) measured_[i](kX + a) += sc_.noise.position_std * Scalar(normal_(rng_));
        measured_[i](kPsi) += yaw_std * Scalar(normal_(rng_));
      }
    }
  }

  /// 2. The leader's reference, each follower's pair controller, eq 13 and the integration; every packet sent.
  void ground_station(long k, std::size_t iv, Scalar t) noexcept {
    const Scalar h = sc_.sim.control_period;
    for (std::size_t i = 0; i < nv_; ++i) {
      if (failed_[i]) continue;
      ReferencePacket<Scalar>& p = commanded_[i];
      if (i == leader_) {
        p = sc_.leader.sample(t);
        p.position += trajectory_shift_;
        p.yaw += yaw_shift_;
      } else {
        const Vector4<Scalar> lam = relative_state(measured_[leader_], measured_[i]);
        const PairCommand<Scalar> cmd = pair_[i].step(lam, offset_of(iv, i));
        const Scalar psi_l = measured_[leader_](kPsi);
        p.stamp = t;
        if (k > 0) {  // p_ref(k) = p_ref(k-1) + h v_ref(k-1)
          p.position += h * p.velocity;
          p.yaw += h * p.yaw_rate;
        }
        // Not in the paper (formation.reference_leash, off by default): the integrated reference may not run
        // further than the leash ahead of where the follower is measured (anti-windup of the integration).
        const Vector3<Scalar> lead = p.position - measured_[i].template head<3>();
        const Scalar leash = sc_.formation.reference_leash;
        if (lead.squaredNorm() > leash * leash) p.position = measured_[i].template head<3>() + lead * (leash / lead.norm());
        p.velocity = to_earth_frame(cmd.u, psi_l);
        p.acceleration = to_earth_frame(cmd.u_rate, psi_l);
        p.yaw_rate = cmd.u(3);
        p.yaw_acceleration = cmd.u_rate(3);
      }
      if (!sc_.events.in_outage(i, t)) link_[i].send(p, k);
    }
  }

  /// 3-5. Links deliver, each vehicle tracks its newest reference, the row is recorded. True if any diverged.
  bool fly_and_record(FormationRecord<Scalar>& rec, long k, std::size_t iv, Scalar t) noexcept {
    const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    bool diverged = false;
    for (std::size_t i = 0; i < nv_; ++i) {
      if (!failed_[i]) hear(i, k, t);
      const ReferencePacket<Scalar>& r = onboard_[i];
      TrackingSetpoint<Scalar> sp;
      sp.feedforward = true;
      // Between packets (loss, jitter) the last reference is flown on at its velocity from when it arrived.
      const Scalar since = holding_[i] || failed_[i] ? Scalar(0) : t - last_heard_[i];
      sp.position = r.position + since * r.velocity;
      sp.velocity = r.velocity;
      sp.acceleration = r.acceleration;
      sp.yaw = r.yaw + since * r.yaw_rate;
      sp.yaw_rate = r.yaw_rate;
      sp.yaw_acceleration = r.yaw_acceleration;
      const TrackingOutput<Scalar> out = ctrl_[i].step(state_[i], sp);
      const long c12 = static_cast<long>(12 * i), c4 = static_cast<long>(4 * i);
      rec.state.row(k).segment(c12, 12) = state_[i].transpose();
      auto ref = rec.reference.row(k).segment(c12, 12);
      ref.setZero();
      ref.segment(kX, 3) = sp.position.transpose();
      ref.segment(kU, 3) = r.velocity.transpose();
      ref(kPhi) = out.attitude_ref(0);
      ref(kTheta) = out.attitude_ref(1);
      ref(kPsi) = sp.yaw;
      ref(kR) = r.yaw_rate;
      rec.control.row(k).segment(c4, 4) = out.wrench.transpose();
      rec.rotor_speed.row(k).segment(c4, 4) = out.rotor_speed.transpose();
      if (failed_[i] || i == leader_) {
        rec.lambda.row(k).segment(c4, 4).setConstant(nan);
        rec.lambda_ref.row(k).segment(c4, 4).setConstant(nan);
      } else {
        rec.lambda.row(k).segment(c4, 4) = relative_state(state_[leader_], state_[i]).transpose();
        rec.lambda_ref.row(k).segment(c4, 4) = offset_of(iv, i).transpose();
      }
      rec.failsafe(k, static_cast<long>(i)) = holding_[i] ? 1 : 0;
      diverged = diverged || is_diverged(state_[i]);
    }
    Scalar closest = std::numeric_limits<Scalar>::infinity();
    for (std::size_t i = 0; i < nv_; ++i) {
      for (std::size_t j = i + 1; j < nv_; ++j) {
        closest = std::min(closest, (state_[i].template head<3>() - state_[j].template head<3>()).squaredNorm());
      }
    }
    rec.separation(k) = std::sqrt(closest);
    rec.t(k) = t;
    rec.leader(k) = static_cast<int>(leader_);
    return diverged;
  }

  /// The vehicle's side of the link: the newest packet, or after `link.failsafe_timeout` of silence the
  /// failsafe: hold the position and yaw it has (zero velocity) until a packet arrives again.
  void hear(std::size_t i, long k, Scalar t) noexcept {
    if (link_[i].receive(k, onboard_[i])) {
      last_heard_[i] = t;
      holding_[i] = false;
    } else if (!holding_[i] && t - last_heard_[i] > sc_.link.failsafe_timeout - kEventTimeTolerance<Scalar>) {
      holding_[i] = true;
      ReferencePacket<Scalar> hold;
      hold.stamp = t;
      hold.position = state_[i].template head<3>();
      hold.yaw = state_[i](kPsi);
      onboard_[i] = hold;
    }
  }

  FormationScenario<Scalar> sc_;
  Quadrotor<Scalar> plant_;
  std::size_t nv_;
  std::vector<TrackingController<Scalar>> ctrl_;
  std::vector<Link<Scalar>> link_;
  std::vector<State12<Scalar>> state_;
  std::vector<ReferencePacket<Scalar>> onboard_;    // the reference each vehicle flies
  std::vector<ReferencePacket<Scalar>> commanded_;  // what the ground station last sent each vehicle
  std::vector<State12<Scalar>> measured_;
  std::vector<PairController<Scalar>> pair_;
  std::vector<bool> failed_;
  std::vector<bool> holding_;      // failsafe engaged
  std::vector<Scalar> last_heard_;  // [s] when each vehicle last received a packet
  std::vector<bool> alive_;  // per follower slot, for leader selection
  std::size_t leader_{0};
  int remap_base_{-1};  // after a failure: offsets are taken relative to this follower slot
  Vector3<Scalar> trajectory_shift_{Vector3<Scalar>::Zero()};
  Scalar yaw_shift_{0};
  std::mt19937_64 rng_{0};
  std::normal_distribution<double> normal_{0.0, 1.0};
};

/// Runs Simulation 2 (requires `sc.validate()` to pass) and returns its whole record.
template <typename Scalar>
FormationRecord<Scalar> simulate_formation(const FormationScenario<Scalar>& sc) {
  return detail::run_whole<FormationSimulation<Scalar>>(sc);
}

}  // namespace quadform
