// Simulation 2 of the paper: N vehicles, the ground station's pair controllers and the radio links, closed
// loop at a fixed step, recorded into preallocated arrays (docs/algorithm.md section 5).
#pragma once

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "quadform/comm/link.hpp"
#include "quadform/control/tracking_controller.hpp"
#include "quadform/detail/math.hpp"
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

  Validation validate(Scalar h) const {
    detail::Checker c;
    c.require(position.allFinite(), "position", "must be 3 finite numbers");
    c.finite("psi_deg", psi_deg);
    c.adopt(Link<Scalar>::validate_delay(delay, h));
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

  Validation validate() const {
    detail::Checker c;
    c.require(leader_failure_at >= Scalar(0), "leader_failure_at",
              "= " + std::to_string(double(leader_failure_at)) + " is out of range: allowed [0, inf]");
    return c.result();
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
    c.nested("leader", leader.validate()).nested("noise", noise.validate()).nested("events", events.validate());
    c.require(vehicles.size() >= 2, "vehicles",
              "has " + std::to_string(vehicles.size()) + " entries: needs a leader and at least one follower");
    for (std::size_t i = 0; i < vehicles.size() && c.ok(); ++i) {
      c.nested(("vehicles[" + std::to_string(i) + "]").c_str(), vehicles[i].validate(h));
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
  }
};

/// Simulation 2 (docs/algorithm.md section 5). Requires `sc.validate()` to pass. Set-up allocates; the loop
/// does not.
template <typename Scalar>
FormationRecord<Scalar> simulate_formation(const FormationScenario<Scalar>& sc) {
  const Scalar h = sc.sim.control_period;
  const long n_steps = sc.sim.steps();
  const std::size_t nv = sc.vehicles.size();
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  FormationRecord<Scalar> rec;
  rec.resize(n_steps + 1, static_cast<long>(nv));

  // Vehicles: plant, on-board controller, link, the reference in use.
  const Quadrotor<Scalar> plant(sc.plant);
  std::vector<TrackingController<Scalar>> ctrl(nv);
  std::vector<Link<Scalar>> link(nv);
  std::vector<State12<Scalar>> state(nv, State12<Scalar>::Zero());
  std::vector<ReferencePacket<Scalar>> onboard(nv);
  std::vector<bool> failed(nv, false);
  // Ground station: one pair controller and one integrated reference per vehicle (used while it follows).
  std::vector<PairController<Scalar>> pair(nv);
  std::vector<ReferencePacket<Scalar>> commanded(nv);
  std::vector<State12<Scalar>> measured(nv);
  std::vector<std::size_t> slot(nv, 0);  // follower slot of each vehicle in the schedule lists
  for (std::size_t i = 0; i < nv; ++i) {
    const auto& v = sc.vehicles[i];
    state[i].template segment<3>(kX) = v.position;
    state[i](kPsi) = deg_to_rad(v.psi_deg);
    ctrl[i].configure(sc.plant, sc.control, h);
    ctrl[i].reset(state[i]);
    link[i].configure(v.delay, h);
    onboard[i].position = v.position;  // held until the first packet arrives
    onboard[i].yaw = state[i](kPsi);
    commanded[i] = onboard[i];
    pair[i].configure(sc.formation, h, v.delay);
    slot[i] = i == 0 ? 0 : i - 1;
  }
  std::size_t leader = 0;
  int remap_base = -1;  // after a failure: offsets are taken relative to this follower slot
  Vector3<Scalar> trajectory_shift = Vector3<Scalar>::Zero();
  Scalar yaw_shift = Scalar(0);
  for (std::size_t i = 1; i < nv; ++i) pair[i].reset(relative_state(state[0], state[i]));

  std::mt19937_64 rng(static_cast<std::uint64_t>(sc.sim.seed));
  std::normal_distribution<double> normal(0.0, 1.0);
  const bool noisy = sc.noise.position_std > Scalar(0) || sc.noise.yaw_std_deg > Scalar(0);
  const Scalar yaw_std = deg_to_rad(sc.noise.yaw_std_deg);

  const auto offset_of = [&](std::size_t iv, std::size_t i) {
    Vector4<Scalar> off = sc.schedule[iv].offset(slot[i]);
    if (remap_base >= 0) off -= sc.schedule[iv].offset(static_cast<std::size_t>(remap_base));
    return off;
  };

  long k = 0;
  for (; k <= n_steps; ++k) {
    const Scalar t = Scalar(k) * h;
    const std::size_t iv = interval_at(sc.schedule, t);

    // Leader failure: the leader holds where it is; the ground station picks and remaps (section 5).
    if (rec.failed_leader < 0 && t + kEventTimeTolerance<Scalar> >= sc.events.leader_failure_at) {
      failed[leader] = true;
      ReferencePacket<Scalar> hold;
      hold.stamp = t;
      hold.position = state[leader].template segment<3>(kX);
      hold.yaw = state[leader](kPsi);
      onboard[leader] = hold;
      std::vector<bool> alive(nv - 1, false);
      for (std::size_t i = 0; i < nv; ++i) {
        if (!failed[i] && i != leader) alive[slot[i]] = true;
      }
      const int chosen_slot = select_new_leader(sc.schedule[iv], alive);
      rec.failed_leader = static_cast<int>(leader);
      rec.failed_at = t;
      if (chosen_slot >= 0) {
        for (std::size_t i = 0; i < nv; ++i) {
          if (i != leader && slot[i] == static_cast<std::size_t>(chosen_slot)) rec.new_leader = static_cast<int>(i);
        }
        leader = static_cast<std::size_t>(rec.new_leader);
        remap_base = chosen_slot;
        const ReferencePacket<Scalar> traj = sc.leader.sample(t);
        // p_ref of the new leader at this step (its command of the last step, integrated once more).
        trajectory_shift = commanded[leader].position + h * commanded[leader].velocity - traj.position;
        yaw_shift = commanded[leader].yaw + h * commanded[leader].yaw_rate - traj.yaw;
        for (std::size_t i = 0; i < nv; ++i) {
          if (failed[i] || i == leader) continue;
          const Scalar psi_l = state[leader](kPsi);
          pair[i].reset(relative_state(state[leader], state[i]),
                        to_leader_frame(commanded[i].velocity, commanded[i].yaw_rate, psi_l));
        }
      }
    }

    // 1. Measurements at the ground station.
    for (std::size_t i = 0; i < nv; ++i) {
      measured[i] = state[i];
      if (noisy) {
        for (int a = 0; a < 3; ++a) measured[i](kX + a) += sc.noise.position_std * Scalar(normal(rng));
        measured[i](kPsi) += yaw_std * Scalar(normal(rng));
      }
    }
    // 2. The leader's reference and each follower's pair controller, eq 13, integration; send.
    for (std::size_t i = 0; i < nv; ++i) {
      if (failed[i]) continue;
      if (i == leader) {
        ReferencePacket<Scalar> p = sc.leader.sample(t);
        p.position += trajectory_shift;
        p.yaw += yaw_shift;
        commanded[i] = p;
      } else {
        const Vector4<Scalar> lam = relative_state(measured[leader], measured[i]);
        const PairCommand<Scalar> cmd = pair[i].step(lam, offset_of(iv, i));
        const Scalar psi_l = measured[leader](kPsi);
        ReferencePacket<Scalar>& p = commanded[i];
        p.stamp = t;
        if (k > 0) {  // integrate the previous step's command: p_ref(k) = p_ref(k-1) + h v_ref(k-1)
          p.position += h * p.velocity;
          p.yaw += h * p.yaw_rate;
        }
        p.velocity = to_earth_frame(cmd.u, psi_l);
        p.acceleration = to_earth_frame(cmd.u_rate, psi_l);
        p.yaw_rate = cmd.u(3);
        p.yaw_acceleration = cmd.u_rate(3);
      }
      link[i].send(commanded[i], k);
    }
    // 3-4. Links deliver; each vehicle tracks its newest reference.
    auto row_ref = rec.reference.row(k);
    for (std::size_t i = 0; i < nv; ++i) {
      if (!failed[i]) link[i].receive(k, onboard[i]);
      const ReferencePacket<Scalar>& r = onboard[i];
      TrackingSetpoint<Scalar> sp;
      sp.feedforward = true;
      sp.position = r.position;
      sp.velocity = r.velocity;
      sp.acceleration = r.acceleration;
      sp.yaw = r.yaw;
      sp.yaw_rate = r.yaw_rate;
      sp.yaw_acceleration = r.yaw_acceleration;
      const TrackingOutput<Scalar> out = ctrl[i].step(state[i], sp);
      // 5. Record.
      const long c12 = static_cast<long>(12 * i), c4 = static_cast<long>(4 * i);
      rec.state.row(k).segment(c12, 12) = state[i].transpose();
      auto ref = row_ref.segment(c12, 12);
      ref.setZero();
      ref.segment(kX, 3) = r.position.transpose();
      ref.segment(kU, 3) = r.velocity.transpose();
      ref(kPhi) = out.attitude_ref(0);
      ref(kTheta) = out.attitude_ref(1);
      ref(kPsi) = r.yaw;
      ref(kR) = r.yaw_rate;
      rec.control.row(k).segment(c4, 4) = out.wrench.transpose();
      rec.rotor_speed.row(k).segment(c4, 4) = out.rotor_speed.transpose();
      if (failed[i] || i == leader) {
        rec.lambda.row(k).segment(c4, 4).setConstant(nan);
        rec.lambda_ref.row(k).segment(c4, 4).setConstant(nan);
      } else {
        rec.lambda.row(k).segment(c4, 4) = relative_state(state[leader], state[i]).transpose();
        rec.lambda_ref.row(k).segment(c4, 4) = offset_of(iv, i).transpose();
      }
    }
    rec.t(k) = t;
    rec.leader(k) = static_cast<int>(leader);
    bool diverged = false;
    for (std::size_t i = 0; i < nv; ++i) diverged = diverged || is_diverged(state[i]);
    if (diverged) {
      rec.diverged = true;
      rec.diverged_at = t;
      ++k;
      break;
    }
    if (k < n_steps) {
      for (std::size_t i = 0; i < nv; ++i) {
        const long c4 = static_cast<long>(4 * i);
        const RotorSpeeds<Scalar> w = rec.rotor_speed.row(k).segment(c4, 4).transpose();
        plant.integrate(state[i], w, t, h, sc.sim.plant_substeps, sc.disturbance);
      }
    }
  }
  rec.rows = k;
  if (k < n_steps + 1) rec.shrink(k);
  return rec;
}

}  // namespace quadform
