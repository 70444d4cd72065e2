// Simulation 2 of the paper: a thin fixed-step loop that wires N vehicles (true plant, sensors, onboard
// controller, receiver), the ground station and the radio links, recorded into preallocated arrays
// (docs/algorithm.md sections 5 and 6).
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "quadform/comm/link.hpp"
#include "quadform/comm/receiver.hpp"
#include "quadform/control/tracking_controller.hpp"
#include "quadform/detail/finite.hpp"
#include "quadform/detail/fork_join.hpp"
#include "quadform/detail/seed.hpp"
#include "quadform/detail/stop.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/formation/ground_station.hpp"
#include "quadform/formation/pair_controller.hpp"
#include "quadform/formation/relative_motion.hpp"
#include "quadform/formation/schedule.hpp"
#include "quadform/formation/trajectory.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/gust.hpp"
#include "quadform/plant/sensors.hpp"
#include "quadform/plant/truth.hpp"
#include "quadform/plant/wind.hpp"
#include "quadform/sim/separation.hpp"
#include "quadform/sim/tracking_sim.hpp"
#include "quadform/sim/vehicle.hpp"
#include "quadform/sim/vehicle_group.hpp"

namespace quadform {

/// One vehicle of the formation: where it starts and the delay of its radio link.
template <typename Scalar>
struct VehicleConfig {
  Vector3<Scalar> position{Vector3<Scalar>::Zero()};  ///< [m] initial position (at rest, level)
  Scalar psi_deg{0};                                  ///< [deg] initial yaw
  Scalar delay{0};                                    ///< [s] tau of its link, [0, 2.55] at h = 0.01 s

  Validation validate(Scalar h, Scalar jitter_max) const {
    detail::Checker c;
    c.require(detail::all_finite(position), "position", "must be 3 finite numbers");
    c.in_range("psi_deg", psi_deg, -360.0, 360.0, false, false);
    c.adopt(Link<Scalar>::validate_delay(delay, h, jitter_max));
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
    c.require(leader_failure_at >= Scalar(0), "leader_failure_at", [&] {
      return "= " + detail::num(double(leader_failure_at)) + " is out of range: allowed [0, inf]";
    });
    for (std::size_t i = 0; i < link_outages.size() && c.ok(); ++i) {
      const auto& o = link_outages[i];
      const std::string row = "row " + std::to_string(i);
      c.require(o[0] >= Scalar(1) && o[0] <= Scalar(vehicles) && std::floor(o[0]) == o[0], "link_outages", [&] {
        return row + ": vehicle = " + detail::num(double(o[0])) + " is out of range: allowed 1.." +
               std::to_string(vehicles);
      });
      c.require(std::isfinite(double(o[1])) && o[1] >= Scalar(0) && o[2] >= o[1], "link_outages", [&] {
        return row + ": needs 0 <= start <= end";
      });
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
struct FormationRecord;

/// The most vehicles a formation may have (every per-step computation is linear in it; the memory a run
/// needs is checked against sim.record_budget_mb).
inline constexpr std::size_t kMaxVehicles = 100000;

/// The longest block of steps a formation run takes (FormationSimulation::run): long enough that a
/// follower's state stays in the cache over its steps, short enough that the leader's copies stay there too.
inline constexpr long kFormationBlockSteps = 64;

/// How a block's followers are shared out among the team's threads (ForkJoin::run_shared): in pieces of about
/// n / (64 threads) followers, at most 16 (a piece of 16 followers is about 1,000 vehicle-steps of a block,
/// so one thread's last piece leaves the other idle for little; 64 pieces per thread make the grabs rare).
inline constexpr std::size_t kPiecesPerThread = 64;
inline constexpr std::size_t kMostVehiclesPerPiece = 16;

/// [bytes] the state a formation run keeps per vehicle besides its record: the vehicle (plant, wind, sensors,
/// controller, receiver), its link's buffer, its pair controller and the loop's per-vehicle arrays. (In lanes a
/// vehicle's share of its VehicleGroup is smaller than a Vehicle, 1.5-2.6 kB against 6.3 kB: a bound there.)
template <typename Scalar>
constexpr long formation_bytes_per_vehicle() {
  return long(sizeof(Vehicle<Scalar>) + sizeof(Link<Scalar>) + sizeof(PairController<Scalar>) +
              2 * sizeof(ReferencePacket<Scalar>) + 3 * sizeof(State12<Scalar>) + sizeof(TrackingSetpoint<Scalar>) +
              sizeof(TrackingOutput<Scalar>) + 64);
}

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
  TruthParams<Scalar> truth{};
  WindParams<Scalar> wind{};
  SensorParams<Scalar> sensors{};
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
    // Between the packets of a slower ground station the vehicles must not take the silence for a lost link.
    c.require(!c.ok() || formation.station_period(h) < link.failsafe_timeout, "formation.period", [&] {
      return "= " + detail::num(double(formation.period)) + " is out of range: the ground station's period must be " +
             "shorter than link.failsafe_timeout = " + detail::num(double(link.failsafe_timeout)) + " s";
    });
    c.nested("events", events.validate(vehicles.size()));
    c.adopt(world().validate(h));
    if (c.ok() && sim.lanes > 1) {
      const std::string why = lanes_cannot_fly(control, truth);
      c.require(why.empty(), "sim.lanes", [&] {
        return "= " + std::to_string(sim.lanes) + " is out of range here: " + why + "; allowed 1";
      });
    }
    // The link buffer holds the delay plus the jitter: jitter_max is judged on its own first (room with no
    // delay), then each vehicle's delay against what the jitter leaves, so that a long delay is blamed on itself.
    const Scalar room = Scalar(Link<Scalar>::capacity - 1) * h;
    c.require(!(link.jitter_max > room), "link.jitter_max", [&] {
      return "= " + detail::num(double(link.jitter_max)) + " is out of range: allowed [0, " +
             detail::num(double(room)) + "] (the link buffer holds " +
             std::to_string(Link<Scalar>::capacity) + " samples, with the delay)";
    });
    c.require(vehicles.size() >= 2 && vehicles.size() <= kMaxVehicles, "vehicles", [&] {
      return "has " + std::to_string(vehicles.size()) + " entries: allowed 2.." + std::to_string(kMaxVehicles) +
             " (a leader and at least one follower)";
    });
    if (c.ok()) {
      const long nv = static_cast<long>(vehicles.size());
      // A Smith predictor's store: the commands of the longest delay at the station's period.
      Scalar longest = 0;
      for (const auto& v : vehicles) longest = std::max(longest, v.delay);
      const double commands = std::ceil(double(longest) / double(formation.station_period(h)));
      const double store = formation.predictor == "smith" ? commands * double(sizeof(Vector4<Scalar>)) : 0.0;
      const double state_mb = double(nv) * (double(formation_bytes_per_vehicle<Scalar>()) + store) / 1e6;
      c.require(!(state_mb > double(sim.record_budget_mb)), "vehicles", [&] {
        return "has " + std::to_string(nv) + " entries: their run state needs " + detail::num(state_mb) + " MB (" +
               detail::num(double(formation_bytes_per_vehicle<Scalar>()) + store) +
               " bytes each), above the budget sim.record_budget_mb = " +
               detail::num(double(sim.record_budget_mb)) + ": fewer vehicles or a larger budget";
      });
      if (c.ok())
        c.nested("sim", sim.validate_record(double(FormationRecord<Scalar>::bytes_per_row(nv)),
                                            std::to_string(nv) + " vehicles"));
    }
    for (std::size_t i = 0; i < vehicles.size() && c.ok(); ++i) {
      c.nested(("vehicles[" + std::to_string(i) + "]").c_str(), vehicles[i].validate(h, link.jitter_max));
    }
    if (c.ok()) c.adopt(validate_schedule(schedule, vehicles.size() - 1));
    return c.result();
  }
  VehicleWorld<Scalar> world() const { return {truth, wind, sensors, disturbance}; }
};

/// Time series of a formation run: rows k at t_k = k h; per vehicle i, columns [12 i, 12 i + 12) of the
/// 12-wide arrays and [4 i, 4 i + 4) of the 4-wide ones (Python reshapes to (n, N, 12) and (n, N, 4)).
template <typename Scalar>
struct FormationRecord {
  using Rows = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  long vehicles{0};
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> t;
  Rows state, reference, control, rotor_speed;
  Rows measured;  ///< what each vehicle's sensors read (its controller's input and its report); `state` is the truth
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
  long gate_rejections{0};  ///< vehicle steps at which a measurement gate replaced a component (all vehicles)
  long gate_reinits{0};     ///< vehicle steps at which a controller re-initialised its observers
  bool cancelled{false};    ///< stopped by the caller (run's `stop`) before its end

  /// [bytes] what one row of the arrays takes with `nv` vehicles.
  static constexpr long bytes_per_row(long nv) {
    return long(sizeof(Scalar)) * (2 + nv * (3 * 12 + 4 * 4)) + long(sizeof(int)) + nv * long(sizeof(std::int8_t));
  }

  /// Room for `n` rows of `nv` vehicles; exception-safe as TrackingRecord::allocate (left empty if it throws).
  void resize(long n, long nv) {
    *this = FormationRecord{};
    try {
      t.resize(n);
      state.resize(n, 12 * nv);
      reference.resize(n, 12 * nv);
      measured.resize(n, 12 * nv);
      control.resize(n, 4 * nv);
      rotor_speed.resize(n, 4 * nv);
      lambda.resize(n, 4 * nv);
      lambda_ref.resize(n, 4 * nv);
      leader.resize(n);
      separation.resize(n);
      failsafe.resize(n, nv);
    } catch (...) {
      *this = FormationRecord{};
      throw;
    }
    vehicles = nv;
  }
  void shrink(long n) {
    t.conservativeResize(n);
    state.conservativeResize(n, Eigen::NoChange);
    reference.conservativeResize(n, Eigen::NoChange);
    measured.conservativeResize(n, Eigen::NoChange);
    control.conservativeResize(n, Eigen::NoChange);
    rotor_speed.conservativeResize(n, Eigen::NoChange);
    lambda.conservativeResize(n, Eigen::NoChange);
    lambda_ref.conservativeResize(n, Eigen::NoChange);
    leader.conservativeResize(n);
    separation.conservativeResize(n);
    failsafe.conservativeResize(n, Eigen::NoChange);
  }
};

/// The closed loop of Simulation 2 (docs/algorithm.md sections 5 and 6), set up once: vehicles, links, the
/// ground station. Requires `sc.validate()` to pass. The constructor allocates (and starts `threads` - 1
/// worker threads: the followers of each block are shared out among them, the ground station's measurement
/// and the leader in between; the results do not depend on the thread count); `run()` does not allocate (the
/// record must have been allocated for at least `rows_needed()` rows of `vehicles()` vehicles: `fit()`).
template <typename Scalar>
class FormationSimulation {
 public:
  /// `block_steps`: the longest block of steps (see run; at least 1, which steps the formation step by step).
  explicit FormationSimulation(const FormationScenario<Scalar>& sc, unsigned threads = 1,
                               long block_steps = kFormationBlockSteps)
      : sc_(sc),
        nv_(sc.vehicles.size()),
        lanes_(static_cast<int>(sc.sim.lanes)),
        link_(nv_),
        initial_(nv_),
        reported_(nv_),
        setpoint_(nv_),
        output_(nv_),
        team_(std::max(1u, std::min<unsigned>(threads, static_cast<unsigned>(nv_)))),
        tally_(team_.size()),
        block_steps_(std::max(1L, block_steps)),
        step_(std::size_t(block_steps_)),
        view_(std::size_t(block_steps_)),
        leader_state_(std::size_t(block_steps_)) {
    const auto seed = static_cast<std::uint64_t>(sc.sim.seed);
    const Scalar h = sc.sim.control_period;
    const VehicleWorld<Scalar> world = sc.world();
    std::vector<Scalar> delays(nv_);
    with_fleet([&](auto& fleet) {
      constexpr int L = std::decay_t<decltype(fleet)>::value_type::kLanes;
      group_ = L;
      fleet.resize((nv_ + L - 1) / L);
      for (std::size_t g = 0; g < fleet.size(); ++g) {
        const std::size_t first = g * L;
        const int count = int(std::min<std::size_t>(L, nv_ - first));
        fleet[g].configure(sc.plant, sc.control, h, world, sc.sim.seed, first, count, sc.link.failsafe_timeout);
      }
    });
    for (std::size_t i = 0; i < nv_; ++i) {
      link_[i].configure(sc.vehicles[i].delay, h, sc.link, detail::derive_seed(seed, i + 1));
      delays[i] = sc.vehicles[i].delay;
      const VehicleConfig<Scalar>& v = sc.vehicles[i];
      initial_[i].setZero();
      initial_[i].template segment<3>(kX) = v.position;
      initial_[i](kPsi) = deg_to_rad(v.psi_deg);
    }
    station_.configure(sc.formation, sc.leader, sc.schedule, sc.noise, delays, h, detail::derive_seed(seed, 0));
    closest_.reserve(nv_);
  }

  using Record = FormationRecord<Scalar>;

  long rows_needed() const { return sc_.sim.record_rows(); }
  long vehicles() const { return static_cast<long>(nv_); }
  unsigned threads() const { return team_.size(); }

  /// Allocates `rec` for this run unless it already holds at least `rows_needed()` rows of `vehicles()`
  /// vehicles (a reused buffer).
  void fit(Record& rec) const {
    if (rec.t.size() < rows_needed() || rec.vehicles != vehicles()) rec.resize(rows_needed(), vehicles());
  }

  /// The run: at each step t_k a failure due is handled; the ground station measures the vehicles' reports and
  /// steps (at its own period, formation.period: every m-th step, or m times, at t_k + j period, of which the
  /// first is sent); each vehicle hears its link and its controller steps; the row is recorded (every
  /// sim.record_every-th step, the last and a diverged one); every true plant flies on and senses for the next
  /// step. `stop`: as TrackingSimulation::run.
  ///
  /// The steps go in blocks (docs/algorithm.md section 6, "Swarms"): a follower depends on the rest of the
  /// formation only through what the station takes of the leader, so within a block the leader's steps run
  /// first and each follower then runs all of its steps while its state is in the cache. The record is the
  /// same bit for bit as step by step (`block_steps` = 1). A block is one step where that does not hold: a
  /// noisy station (one random stream over all vehicles), a station not at the vehicles' period, a leader
  /// failure. A follower that diverges inside a block has left the others ahead of it: the run is then done
  /// again with a block ending at that step (a diverged run costs up to twice its steps).
  void run(FormationRecord<Scalar>& rec, const std::atomic<bool>* stop = nullptr) noexcept {
    with_fleet([&](auto& fleet) {
      long cut = std::numeric_limits<long>::max();
      for (;;) {
        const long diverged = attempt(fleet, rec, stop, cut);
        if (diverged < 0) return;
        cut = diverged;
      }
    });
  }

  /// The vehicles are stepped in groups of this many (sim.lanes; 1: one by one).
  int lanes() const noexcept { return group_; }

 private:
  /// What one thread's vehicles count in a block (sums and a least step: the same in any order, on any thread
  /// count); a piece of vehicles counts on its thread's stack and adds its tally to its thread's at its end.
  /// A line each, as two threads end pieces at the same time.
  struct alignas(64) Tally {
    long rejections{0}, reinits{0};
    long diverged_at{std::numeric_limits<long>::max()};  // the block's first step at which one diverged
  };

  /// One step of a block.
  struct Step {
    long k{0};         // the vehicles' step
    long ks{0};        // the station's step (counted at its period)
    Scalar t{0};
    std::size_t iv{0};  // the schedule's interval at t
    bool station{false};  // the station steps at this vehicle step
    long row{-1};         // the record's row, or -1
  };

  /// The run up to its end, a divergence or `stop` (returns -1), or up to a follower's divergence inside a
  /// block, which it returns as the step at which the next attempt must end a block. No block goes past `cut`.
  /// `fleet`: the vehicles in their groups (of sim.lanes); vehicle i is lane i % L of group i / L.
  template <typename Fleet>
  long attempt(Fleet& fleet, FormationRecord<Scalar>& rec, const std::atomic<bool>* stop, long cut) noexcept {
    constexpr std::size_t L = std::size_t(Fleet::value_type::kLanes);
    reset(fleet);
    const long n_steps = sc_.sim.steps();
    const Scalar h = sc_.sim.control_period;
    rec.diverged = false;
    rec.cancelled = false;
    rec.failed_leader = rec.new_leader = -1;
    rec.failed_at = std::numeric_limits<Scalar>::quiet_NaN();
    rec.gate_rejections = rec.gate_reinits = 0;
    long r = 0;  // the record's next row
    // formation.period: the station steps every `every`-th vehicle step, `sub` times each (one is 1).
    const auto rate = sc_.formation.rate(h);
    const long every = rate.vehicle_steps, sub = rate.station_steps;
    const Scalar hs = station_.period();
    const long max_steps = every == 1 && sub == 1 && !station_.noisy() ? block_steps_ : 1;
    long ks = 0;           // the station's step
    bool frozen = false;   // the leader has failed (the station learns it at its next step)
    long n = 0;            // steps in this block
    std::size_t leader = station_.leader();
    const std::size_t ng = fleet.size();
    // The leader's group's steps of the block (on this thread): the station's measurement and the leader's
    // reference, then each vehicle's station part and link, the controllers, the row parts; the leader's true
    // state and what the followers' pairs take of it are kept for the followers' turn.
    Tally lead{};
    auto lead_block = [&]() noexcept {
      const std::size_t g = leader / L;
      for (long j = 0; j < n; ++j) {
        const Step& s = step_[std::size_t(j)];
        if (s.station) station_.begin_step(s.t, reported_);
        view_[std::size_t(j)] = station_.leader_view();
        leader_state_[std::size_t(j)] = fleet[g].state(int(leader % L));
        for (std::size_t i = g * L; i < g * L + std::size_t(fleet[g].count()); ++i) station_part(i, s, j);
        if (group_step(fleet, lead, g, j, n, rec)) {
          n = j + 1;  // the followers stop there too
          return;
        }
      }
    };
    // The other groups' steps of the block, on the team: each group all of its steps in turn. The pieces go
    // to whichever thread is free (ForkJoin::run_shared); a thread adds its pieces' counts to its own tally.
    auto follow_block = [&](unsigned c, std::size_t b, std::size_t e) noexcept {
      Tally tally{};  // on this thread's stack, added to the thread's tally at the piece's end
      for (std::size_t g = b; g < e; ++g) {
        if (g == leader / L) continue;
        for (long j = 0; j < n; ++j) {
          const Step& s = step_[std::size_t(j)];
          for (std::size_t i = g * L; i < g * L + std::size_t(fleet[g].count()); ++i) station_part(i, s, j);
          if (group_step(fleet, tally, g, j, n, rec)) break;
        }
      }
      Tally& mine = tally_[c];
      mine.rejections += tally.rejections;
      mine.reinits += tally.reinits;
      mine.diverged_at = std::min(mine.diverged_at, tally.diverged_at);
    };
    // A faster station's further sub-steps of this vehicle step (on the reports of t_k; nothing is sent).
    Scalar ts = 0;
    std::size_t ivs = 0;
    auto station_only = [&](unsigned, std::size_t b, std::size_t e) noexcept {
      station_.step_followers(ks, ivs, ts, b, e, reported_, station_.leader_view());
    };
    long row_now = -1;  // a diverged step's row, when it was not one of the recorded steps
    auto record_all = [&](unsigned, std::size_t b, std::size_t e) noexcept {
      for (std::size_t i = b; i < e; ++i)
        record_vehicle(fleet, rec, row_now, step_[std::size_t(n - 1)].iv, i, n - 1);
    };
    Scalar t_fly = 0;
    auto fly = [&](unsigned, std::size_t b, std::size_t e) noexcept {
      for (std::size_t g = b; g < e; ++g) fly_group(fleet, g, t_fly);
    };
    auto sense = [&](unsigned, std::size_t b, std::size_t e) noexcept {
      for (std::size_t g = b; g < e; ++g) fleet[g].sense(&reported_[g * L]);
    };
    team_.run(ng, sense);
    for (long k0 = 0; k0 <= n_steps;) {
      if (detail::stop_requested(stop, k0)) {
        rec.cancelled = true;
        break;
      }
      // A failure due at the block's first step is handled there (the block is then that step alone).
      const Scalar t0 = Scalar(k0) * h;
      const bool failure_due = t0 + kEventTimeTolerance<Scalar> >= sc_.events.leader_failure_at;
      if (failure_due && !frozen) {
        freeze_leader(fleet, rec, t0);
        frozen = true;
      }
      if (failure_due && k0 % every == 0 && rec.failed_leader < 0) fail_leader(rec, interval_at(sc_.schedule, t0), t0);
      leader = station_.leader();
      // The block: up to max_steps steps, ending before a failure due (or a stop poll), at `cut` or the end.
      n = 0;
      for (long k = k0, ksk = ks, rk = r; k <= n_steps && n < max_steps; ++k) {
        const Scalar t = Scalar(k) * h;
        if (k > k0 && (k % detail::kStopPollSteps == 0 ||
                       (t + kEventTimeTolerance<Scalar> >= sc_.events.leader_failure_at && rec.failed_leader < 0)))
          break;
        Step& s = step_[std::size_t(n++)];
        s.k = k;
        s.t = t;
        s.iv = interval_at(sc_.schedule, t);
        s.station = k % every == 0;
        s.ks = ksk;
        if (s.station) ksk += sub;
        s.row = sc_.sim.records(k) ? rk++ : -1;
        if (k == cut) break;
      }
      lead_block();
      std::fill(tally_.begin(), tally_.end(), Tally{});
      team_.run_shared(ng, team_.grain_for(ng, kPiecesPerThread, std::max<std::size_t>(1, kMostVehiclesPerPiece / L)),
                       follow_block);
      const Step& last = step_[std::size_t(n - 1)];
      for (long j = 1; j < sub; ++j) {
        ts = last.t + Scalar(j) * hs;
        ivs = interval_at(sc_.schedule, ts);
        ks = last.ks + j;
        station_.begin_step(ts, reported_);
        team_.run(nv_, station_only);
      }
      ks = last.ks + (last.station ? sub : 0);
      long diverged_at = lead.diverged_at;
      rec.gate_rejections += lead.rejections;
      rec.gate_reinits += lead.reinits;
      lead = Tally{};
      for (const Tally& c : tally_) {
        rec.gate_rejections += c.rejections;
        rec.gate_reinits += c.reinits;
        diverged_at = std::min(diverged_at, c.diverged_at);
      }
      if (diverged_at < n - 1) return step_[std::size_t(diverged_at)].k;  // a follower left the others behind
      const bool diverged = diverged_at == n - 1;
      for (long j = 0; j < n; ++j)
        if (step_[std::size_t(j)].row >= 0) r = step_[std::size_t(j)].row + 1;
      if (diverged && last.row < 0) {
        row_now = r++;
        team_.run(nv_, record_all);
      }
      for (long j = 0; j < n; ++j) {
        const Step& s = step_[std::size_t(j)];
        if (s.row >= 0) record_row(rec, s.row, s.t);
      }
      if (row_now >= 0) record_row(rec, row_now, last.t);
      if (diverged) {
        rec.diverged = true;
        rec.diverged_at = last.t;
        break;
      }
      if (last.k < n_steps) {
        t_fly = last.t;
        team_.run(ng, fly);
      }
      k0 = last.k + 1;
    }
    rec.rows = r;
    return -1;
  }

  /// Vehicle i's station part of step s (the block's j-th): the leader's packet is sent (the station measured
  /// and stepped it in begin_step); a follower's pair controller steps and its packet is sent.
  void station_part(std::size_t i, const Step& s, long j) noexcept {
    if (!s.station || station_.failed(i)) return;
    if (i != station_.leader())
      station_.step_followers(s.ks, s.iv, s.t, i, i + 1, reported_, view_[std::size_t(j)]);
    if (!sc_.events.in_outage(i, s.t)) link_[i].send(station_.packet(i), s.k);
  }

  /// Group g's step j of the block of n: each vehicle hears its link, the controllers step on their
  /// measurements, the row parts are recorded, and, unless one diverged (its true state against the reference
  /// it tracks) or the step is the block's last (flown for all once the block is judged), they fly on and
  /// sense. True if one diverged.
  template <typename Fleet>
  bool group_step(Fleet& fleet, Tally& tally, std::size_t g, long j, long n, FormationRecord<Scalar>& rec) noexcept {
    constexpr std::size_t L = std::size_t(Fleet::value_type::kLanes);
    const Step& s = step_[std::size_t(j)];
    auto& group = fleet[g];
    const std::size_t first = g * L, end = first + std::size_t(group.count());
    for (std::size_t i = first; i < end; ++i) {
      Receiver<Scalar>& receiver = group.receiver(int(i - first));
      receiver.hear(link_[i], s.k, s.t, reported_[i]);
      setpoint_[i] = receiver.setpoint(s.t);
    }
    group.control(&setpoint_[first], &output_[first]);
    bool diverged = false;
    for (std::size_t i = first; i < end; ++i) {
      tally.rejections += output_[i].rejected != 0 ? 1 : 0;
      tally.reinits += output_[i].reinitialised ? 1 : 0;
      if (s.row >= 0) record_vehicle(fleet, rec, s.row, s.iv, i, j);
      diverged = diverged || is_diverged(group.state(int(i - first)), setpoint_[i].position);
    }
    if (diverged) {
      tally.diverged_at = std::min(tally.diverged_at, j);
      return true;
    }
    if (j + 1 < n) fly_group(fleet, g, s.t);
    return false;
  }

  /// Group g flies the commands of the step at t and senses for the next.
  template <typename Fleet>
  void fly_group(Fleet& fleet, std::size_t g, Scalar t) noexcept {
    constexpr std::size_t L = std::size_t(Fleet::value_type::kLanes);
    fleet[g].fly(&output_[g * L], t, sc_.sim.control_period, sc_.sim.plant_substeps);
    fleet[g].sense(&reported_[g * L]);
  }

  template <typename Fleet>
  void reset(Fleet& fleet) noexcept {
    constexpr std::size_t L = std::size_t(Fleet::value_type::kLanes);
    for (std::size_t g = 0; g < fleet.size(); ++g) fleet[g].reset(&initial_[g * L]);
    for (std::size_t i = 0; i < nv_; ++i) link_[i].reset();
    station_.reset(initial_);
    closest_.reset();
  }

  /// The leader fails: it holds where it measures itself.
  template <typename Fleet>
  void freeze_leader(Fleet& fleet, FormationRecord<Scalar>& rec, Scalar t) noexcept {
    constexpr std::size_t L = std::size_t(Fleet::value_type::kLanes);
    const std::size_t failed = station_.leader();
    fleet[failed / L].receiver(int(failed % L)).freeze(t, reported_[failed]);
    rec.failed_at = t;
  }

  /// The ground station, at its first step since the failure, picks the new leader and remaps.
  void fail_leader(FormationRecord<Scalar>& rec, std::size_t iv, Scalar t) noexcept {
    rec.failed_leader = static_cast<int>(station_.leader());
    const int chosen = station_.fail_leader(iv, t, reported_);
    if (chosen >= 0) rec.new_leader = chosen;
  }

  /// Vehicle i's part of row `row`: its state, measurement, reference and command of the block's step j.
  template <typename Fleet>
  void record_vehicle(const Fleet& fleet, FormationRecord<Scalar>& rec, long row, std::size_t iv, std::size_t i,
                      long j) noexcept {
    constexpr std::size_t L = std::size_t(Fleet::value_type::kLanes);
    const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    const std::size_t leader = station_.leader();
    const auto& group = fleet[i / L];
    const TrackingSetpoint<Scalar>& sp = setpoint_[i];
    const TrackingOutput<Scalar>& out = output_[i];
    const State12<Scalar>& s = group.state(int(i % L));
    const long c12 = static_cast<long>(12 * i), c4 = static_cast<long>(4 * i);
    rec.state.row(row).segment(c12, 12) = s.transpose();
    rec.measured.row(row).segment(c12, 12) = reported_[i].transpose();
    auto ref = rec.reference.row(row).segment(c12, 12);
    ref.setZero();
    ref.segment(kX, 3) = sp.position.transpose();
    ref.segment(kU, 3) = sp.velocity.transpose();
    ref(kPhi) = out.attitude_ref(0);
    ref(kTheta) = out.attitude_ref(1);
    ref(kPsi) = sp.yaw;
    ref(kR) = sp.yaw_rate;
    rec.control.row(row).segment(c4, 4) = out.wrench.transpose();
    rec.rotor_speed.row(row).segment(c4, 4) = out.rotor_speed.transpose();
    if (station_.failed(i) || i == leader) {
      rec.lambda.row(row).segment(c4, 4).setConstant(nan);
      rec.lambda_ref.row(row).segment(c4, 4).setConstant(nan);
    } else {
      rec.lambda.row(row).segment(c4, 4) = relative_state(leader_state_[std::size_t(j)], s).transpose();
      rec.lambda_ref.row(row).segment(c4, 4) = station_.offset(iv, i).transpose();
    }
    rec.failsafe(row, static_cast<long>(i)) = group.receiver(int(i % L)).holding() ? 1 : 0;
  }

  /// The row's own columns once every vehicle's part is in: t, the leader, the separation (expected O(N)).
  void record_row(FormationRecord<Scalar>& rec, long row, Scalar t) noexcept {
    const auto positions = rec.state.row(row);
    rec.separation(row) = closest_.min_distance(
        nv_, [&](std::size_t i) { return positions.segment(static_cast<long>(12 * i), 3).transpose(); });
    rec.t(row) = t;
    rec.leader(row) = static_cast<int>(station_.leader());
  }

  /// Calls f with the fleet of sim.lanes (double only has lanes; a float formation steps one by one).
  template <typename F>
  void with_fleet(F&& f) {
    if constexpr (std::is_same<Scalar, double>::value) {
      switch (lanes_) {
        case 2:
          return f(std::get<1>(fleets_));
        case 4:
          return f(std::get<2>(fleets_));
        case 8:
          return f(std::get<3>(fleets_));
        default:
          break;
      }
    }
    f(std::get<0>(fleets_));
  }

  /// The vehicles in groups of N (where N is not 1, of double only: a float formation has only the first).
  template <int N>
  using Fleet = std::vector<VehicleGroup<Scalar, std::is_same<Scalar, double>::value ? N : 1>>;

  FormationScenario<Scalar> sc_;
  std::size_t nv_;
  int lanes_;      // sim.lanes, which with_fleet's switch reads
  int group_{1};  // the size of the groups of the fleet it picked
  std::tuple<Fleet<1>, Fleet<2>, Fleet<4>, Fleet<8>> fleets_;
  std::vector<Link<Scalar>> link_;
  GroundStation<Scalar> station_;
  std::vector<State12<Scalar>> initial_;   // where each vehicle is put down
  std::vector<State12<Scalar>> reported_;  // each vehicle's measurement of this step
  std::vector<TrackingSetpoint<Scalar>> setpoint_;  // what each vehicle tracks at this step
  std::vector<TrackingOutput<Scalar>> output_;      // each controller's output of this step
  detail::ForkJoin team_;
  std::vector<Tally> tally_;  // one per thread of the team
  long block_steps_;
  std::vector<Step> step_;                   // the block's steps
  std::vector<LeaderView<Scalar>> view_;     // what the followers' pairs take of the leader at each of them
  std::vector<State12<Scalar>> leader_state_;  // the leader's true state at each of them (the rows' lambda)
  ClosestPair<Scalar> closest_;
};

/// Runs Simulation 2 (requires `sc.validate()` to pass) and returns its whole record.
/// `threads`: as FormationSimulation (the record is the same for any count).
template <typename Scalar>
FormationRecord<Scalar> simulate_formation(const FormationScenario<Scalar>& sc,
                                           const std::atomic<bool>* stop = nullptr, unsigned threads = 1) {
  return detail::run_whole<FormationSimulation<Scalar>>(sc, stop, threads);
}

}  // namespace quadform
