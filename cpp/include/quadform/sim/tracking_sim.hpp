// Simulation 1 of the paper: the fixed-step closed loop of one vehicle, recorded into preallocated arrays.
#pragma once

#include <atomic>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "quadform/control/tracking_controller.hpp"
#include "quadform/detail/finite.hpp"
#include "quadform/detail/stop.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/gust.hpp"
#include "quadform/plant/sensors.hpp"
#include "quadform/plant/truth.hpp"
#include "quadform/plant/wind.hpp"
#include "quadform/sim/vehicle.hpp"

namespace quadform {

/// The divergence verdict's limits (docs/algorithm.md section 4): a tilt beyond 80 deg (its cosine), a tracking
/// error beyond 1000 m.
inline constexpr double kDivergedTiltDeg = 80.0;
inline constexpr double kDivergedTiltCos = 0.17364817766693033;  // cos(80 deg)
inline constexpr double kLevelEnoughRad = 1.3;  // |phi| + |theta| within it: tilted far less than 80 deg (is_diverged)
inline constexpr double kDivergedDistance = 1000.0;              // [m]

template <typename Scalar>
struct TrackingRecord;

template <typename Scalar>
struct SimParams {
  Scalar duration{Scalar(30)};         ///< [s] (0, 1e6]
  Scalar control_period{Scalar(0.01)}; ///< [s] h, (0, 1]
  int plant_substeps{1};               ///< RK4 sub-steps per control period, [1, 1000]
  long long seed{0};                   ///< seed of the run's random numbers (noise, link faults), [0, 2^63)
  Scalar collision_distance{Scalar(0.48)};  ///< [m] two vehicles closer count as a collision, [0, inf); formation only
  Scalar record_budget_mb{Scalar(2048)};    ///< [MB] the largest record one run may allocate, [1, 1e9]
  long long record_every{1};  ///< record the rows k = 0, e, 2e, ... (and the last), [1, 1e6]
  /// Formation only (Simulation 1 refuses any other than 1): its vehicles stepped this many at a time in SIMD
  /// lanes (VehicleGroup), 1, 2, 4 or 8; 1: one at a time. A well-conditioned run's record agrees with that
  /// of 1 to rounding, not bit for bit; a chaotic or diverging one (the paper preset's later seconds) parts
  /// from it as it would from a 1-ulp change of its initial state.
  long long lanes{1};

  Validation validate() const {
    detail::Checker c;
    c.in_range("duration", duration, 0.0, 1e6, true, false);
    c.in_range("control_period", control_period, 0.0, 1.0, true, false);
    c.in_range("plant_substeps", plant_substeps, 1, 1000, false, false);
    c.non_negative("collision_distance", collision_distance);
    c.require(seed >= 0, "seed", [&] {
      return "= " + std::to_string(seed) + " is out of range: allowed [0, 2^63)";
    });
    c.require(duration >= control_period, "duration", [&] {
      return "= " + detail::num(double(duration)) + " is out of range: allowed [control_period, 1e6]";
    });
    c.in_range("record_budget_mb", record_budget_mb, 1.0, 1e9, false, false);
    c.in_range("record_every", record_every, 1.0, 1e6, false, false);
    c.require(lanes == 1 || lanes == 2 || lanes == 4 || lanes == 8, "lanes", [&] {
      return "= " + std::to_string(lanes) + " is out of range: allowed 1, 2, 4, 8";
    });
    return c.result();
  }
  long steps() const { return std::lround(double(duration) / double(control_period)); }
  /// The most rows a record can take: every record_every-th step, the last one and a diverged one.
  long record_rows() const { return record_every == 1 ? steps() + 1 : steps() / long(record_every) + 2; }
  /// Whether step k (of steps()) is recorded when the run does not stop there.
  bool records(long k) const noexcept { return k % long(record_every) == 0 || k == steps(); }

  /// Refuses, before anything is allocated, a run whose record (record_rows() of `bytes_per_row`) would
  /// exceed record_budget_mb; `what` says what sets the row size. Requires validate() to pass.
  Validation validate_record(double bytes_per_row, const std::string& what) const {
    const double rows = double(record_rows()), mb = rows * bytes_per_row / 1e6;
    detail::Checker c;
    c.require(!(mb > double(record_budget_mb)), "duration", [&] {
      return "= " + detail::num(double(duration)) + " s at sim.control_period = " +
             detail::num(double(control_period)) + " s needs a record of " + detail::num(mb) + " MB (" +
             detail::num(rows) + " rows of " + detail::num(bytes_per_row) + " bytes, " + what +
             "), above the budget sim.record_budget_mb = " + detail::num(double(record_budget_mb)) +
             ": shorten the run, record fewer rows (sim.record_every), lengthen the control period or "
             "raise the budget";
    });
    return c.result();
  }
};

/// The initial state, in the scenario's units (attitude in degrees).
template <typename Scalar>
struct InitialState {
  Vector3<Scalar> position{Vector3<Scalar>::Zero()};      ///< [m]
  Vector3<Scalar> velocity{Vector3<Scalar>::Zero()};      ///< [m/s]
  Vector3<Scalar> attitude_deg{Vector3<Scalar>::Zero()};  ///< [deg] phi, theta, psi
  Vector3<Scalar> rates{Vector3<Scalar>::Zero()};         ///< [rad/s] p, q, r

  Validation validate() const {
    detail::Checker c;
    c.require(detail::all_finite(position), "position", "must be 3 finite numbers");
    c.require(detail::all_finite(velocity), "velocity", "must be 3 finite numbers");
    c.require(detail::all_finite(attitude_deg), "attitude_deg", "must be 3 finite numbers");
    c.require(attitude_deg.head(2).cwiseAbs().maxCoeff() < Scalar(kDivergedTiltDeg), "attitude_deg",
              "is out of range: roll and pitch allowed (-80, 80) deg (a start at the divergence verdict's tilt)");
    c.require(detail::all_finite(rates), "rates", "must be 3 finite numbers");
    c.require(!(std::abs(attitude_deg(2)) > Scalar(360)), "attitude_deg", "is out of range: yaw allowed [-360, 360] deg");
    return c.result();
  }
  /// Refuses a vehicle that starts tilted beyond the controller's tilt limit (`tilt_max_deg`).
  Validation validate_tilt(Scalar tilt_max_deg) const {
    const Scalar tilt = rad_to_deg(std::acos(std::cos(deg_to_rad(attitude_deg(0))) * std::cos(deg_to_rad(attitude_deg(1)))));
    detail::Checker c;
    c.require(!(tilt > tilt_max_deg), "attitude_deg", [&] {
      return "tilts the vehicle " + detail::num(double(tilt)) + " deg: allowed within control.tilt_max_deg = " +
             detail::num(double(tilt_max_deg)) + " deg";
    });
    return c.result();
  }
  State12<Scalar> state() const {
    State12<Scalar> s;
    for (int i = 0; i < 3; ++i) s(kPhi + i) = deg_to_rad(attitude_deg(i));
    s.template segment<3>(kX) = position;
    s.template segment<3>(kU) = velocity;
    s.template segment<3>(kP) = rates;
    return s;
  }
};

/// A constant setpoint (Simulation 1: x = 3, y = 2, z = 2, psi = 10 deg).
template <typename Scalar>
struct StepReference {
  Vector3<Scalar> position{Scalar(3), Scalar(2), Scalar(2)};  ///< [m]
  Scalar psi_deg{Scalar(10)};                                 ///< [deg]

  Validation validate() const {
    detail::Checker c;
    c.require(detail::all_finite(position), "position", "must be 3 finite numbers");
    c.in_range("psi_deg", psi_deg, -360.0, 360.0, false, false);
    return c.result();
  }
};

/// Everything one Simulation-1 run needs; the sections mirror the scenario file (the presets in
/// python/quadform/presets/ list every field with its unit and range).
template <typename Scalar>
struct TrackingScenario {
  SimParams<Scalar> sim{};
  QuadrotorParams<Scalar> plant{};
  TrackingControllerParams<Scalar> control{};
  GustParams<Scalar> disturbance{};
  InitialState<Scalar> initial{};
  StepReference<Scalar> reference{};
  TruthParams<Scalar> truth{};
  WindParams<Scalar> wind{};
  SensorParams<Scalar> sensors{};

  /// The first bad field, by its dotted path in the scenario file.
  Validation validate() const {
    detail::Checker c;
    c.nested("sim", sim.validate());
    c.require(!c.ok() || sim.lanes == 1, "sim.lanes", [&] {
      return "= " + std::to_string(sim.lanes) + " is out of range here: Simulation 1 flies one vehicle; allowed 1";
    });
    if (c.ok()) c.nested("sim", sim.validate_record(double(TrackingRecord<Scalar>::bytes_per_row()), "one vehicle"));
    if (c.ok()) {
      // sim.control_period is valid here, so the controller can only report plant.* or control.* fields.
      c.adopt(TrackingController<Scalar>::validate(plant, control, sim.control_period));
    }
    c.nested("disturbance", disturbance.validate()).nested("initial", initial.validate());
    if (c.ok()) c.nested("initial", initial.validate_tilt(control.tilt_max_deg));
    c.nested("reference", reference.validate());
    if (c.ok()) c.adopt(world().validate(sim.control_period));
    return c.result();
  }
  VehicleWorld<Scalar> world() const { return {truth, wind, sensors, disturbance}; }
};

/// Why a run was stopped early (docs/algorithm.md section 4): a state that is not finite, a tilt beyond
/// kDivergedTiltDeg, or a tracking error `|position - reference|` beyond kDivergedDistance (distance from the
/// origin is no verdict).
template <typename Scalar>
inline bool is_diverged(const State12<Scalar>& s, const Vector3<Scalar>& reference) noexcept {
  if (!detail::all_finite(s)) return true;
  // cos a cos b = (cos(a - b) + cos(a + b)) / 2 >= cos(|a| + |b|) while |a| + |b| <= pi: within 1.3 rad
  // (74.5 deg, cos 0.27) the tilt is far inside 80 deg (cos 0.17) and its two cosines need not be computed.
  const bool near_level = std::abs(s(kPhi)) + std::abs(s(kTheta)) <= Scalar(kLevelEnoughRad);
  if (!near_level && std::cos(s(kPhi)) * std::cos(s(kTheta)) < Scalar(kDivergedTiltCos)) return true;
  return !((s.template head<3>() - reference).norm() <= Scalar(kDivergedDistance));
}

/// The time series of one run: rows k = 0 .. rows-1 at t_k = k h.
template <typename Scalar>
struct TrackingRecord {
  using Rows12 = Eigen::Matrix<Scalar, Eigen::Dynamic, 12, Eigen::RowMajor>;
  using Rows4 = Eigen::Matrix<Scalar, Eigen::Dynamic, 4, Eigen::RowMajor>;
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> t;
  Rows12 state, reference;
  Rows12 measured;  ///< what the vehicle's sensors read (the controller's input); `state` is the truth
  Rows4 control, rotor_speed;
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> disturbance_estimate_x;  ///< outer ESO z2 of x (diagnostic)
  long rows{0};
  bool diverged{false};
  Scalar diverged_at{std::numeric_limits<Scalar>::quiet_NaN()};
  long saturated_steps{0};
  long gate_rejections{0};  ///< steps at which the measurement gate replaced a component
  long gate_reinits{0};     ///< steps at which the controller re-initialised its observers
  bool cancelled{false};    ///< stopped by the caller (run's `stop`) before its end

  /// [bytes] what one row of the arrays takes.
  static constexpr long bytes_per_row() { return long(sizeof(Scalar)) * (1 + 3 * 12 + 2 * 4 + 1); }

  /// Room for `n` rows. Exception-safe: the old arrays are freed first and, if an allocation throws, the record
  /// is left empty (Eigen 3.4's resize frees and then allocates, so a throwing resize of a non-empty array
  /// would leave a freed pointer behind, to be freed again by the destructor).
  void allocate(long n) {
    *this = TrackingRecord{};
    try {
      t.resize(n);
      state.resize(n, 12);
      reference.resize(n, 12);
      measured.resize(n, 12);
      control.resize(n, 4);
      rotor_speed.resize(n, 4);
      disturbance_estimate_x.resize(n);
    } catch (...) {
      *this = TrackingRecord{};
      throw;
    }
  }
  void shrink(long n) {
    t.conservativeResize(n);
    state.conservativeResize(n, 12);
    reference.conservativeResize(n, 12);
    measured.conservativeResize(n, 12);
    control.conservativeResize(n, 4);
    rotor_speed.conservativeResize(n, 4);
    disturbance_estimate_x.conservativeResize(n);
  }
};

/// The closed loop of Simulation 1 (docs/algorithm.md section 4), set up once. Requires `sc.validate()` to pass.
/// `run()` allocates nothing: the record must have been allocated for at least `rows_needed()` rows (`fit()`).
template <typename Scalar>
class TrackingSimulation {
 public:
  explicit TrackingSimulation(const TrackingScenario<Scalar>& sc) : sc_(sc) {
    vehicle_.configure(sc.plant, sc.control, sc.sim.control_period, sc.world(), sc.sim.seed, 0);
  }

  using Record = TrackingRecord<Scalar>;

  long rows_needed() const { return sc_.sim.record_rows(); }

  /// Allocates `rec` for this run unless it already holds at least `rows_needed()` rows (a reused buffer).
  void fit(Record& rec) const {
    if (rec.t.size() < rows_needed()) rec.allocate(rows_needed());
  }

  /// docs/algorithm.md sections 4 and 6: sense, control, record, fly. `stop`, when given, is polled every
  /// kStopPollSteps steps: once it is set the run ends there with `rec.cancelled` (the rows so far kept).
  void run(TrackingRecord<Scalar>& rec, const std::atomic<bool>* stop = nullptr) noexcept {
    const Scalar h = sc_.sim.control_period;
    const long n_steps = sc_.sim.steps();
    vehicle_.reset(sc_.initial.state());
    TrackingSetpoint<Scalar> sp;
    sp.position = sc_.reference.position;
    sp.yaw = deg_to_rad(sc_.reference.psi_deg);
    rec.diverged = false;
    rec.cancelled = false;
    rec.saturated_steps = rec.gate_rejections = rec.gate_reinits = 0;
    long r = 0;  // the record's row
    for (long k = 0; k <= n_steps; ++k) {
      if (detail::stop_requested(stop, k)) {
        rec.cancelled = true;
        break;
      }
      const Scalar t = Scalar(k) * h;
      const State12<Scalar>& s = vehicle_.state();
      const bool diverged = is_diverged(s, sp.position);
      const State12<Scalar>& measured = vehicle_.sense();
      const TrackingOutput<Scalar> out = vehicle_.control(sp);
      rec.saturated_steps += out.saturated ? 1 : 0;
      rec.gate_rejections += out.rejected != 0 ? 1 : 0;
      rec.gate_reinits += out.reinitialised ? 1 : 0;
      if (diverged || sc_.sim.records(k)) {
        rec.t(r) = t;
        rec.measured.row(r) = measured.transpose();
        rec.state.row(r) = s.transpose();
        auto ref = rec.reference.row(r);
        ref.setZero();
        ref.template segment<3>(kX) = sp.position.transpose();
        ref(kPhi) = out.attitude_ref(0);
        ref(kTheta) = out.attitude_ref(1);
        ref(kPsi) = sp.yaw;
        rec.control.row(r) = out.wrench.transpose();
        rec.rotor_speed.row(r) = out.rotor_speed.transpose();
        rec.disturbance_estimate_x(r) = vehicle_.controller().outer_disturbance()(0);
        ++r;
      }
      if (diverged) {  // the diverged state is the last row
        rec.diverged = true;
        rec.diverged_at = t;
        break;
      }
      if (k < n_steps) vehicle_.fly(out.rotor_speed, t, h, sc_.sim.plant_substeps);
    }
    rec.rows = r;
  }

 private:
  TrackingScenario<Scalar> sc_;
  Vehicle<Scalar> vehicle_;
};

namespace detail {
/// One whole run of a closed loop (TrackingSimulation, FormationSimulation): allocates the record, runs the
/// loop (which allocates nothing; `stop` as in run()), trims a run that ended early. `args` go to the
/// loop's constructor after the scenario.
template <typename Simulation, typename Scenario, typename... Args>
typename Simulation::Record run_whole(const Scenario& sc, const std::atomic<bool>* stop, Args... args) {
  Simulation sim(sc, args...);
  typename Simulation::Record rec;
  sim.fit(rec);
  sim.run(rec, stop);
  if (rec.rows < sim.rows_needed()) rec.shrink(rec.rows);
  return rec;
}
}  // namespace detail

/// Runs Simulation 1 (requires `sc.validate()` to pass) and returns its whole record.
template <typename Scalar>
TrackingRecord<Scalar> simulate_tracking(const TrackingScenario<Scalar>& sc, const std::atomic<bool>* stop = nullptr) {
  return detail::run_whole<TrackingSimulation<Scalar>>(sc, stop);
}

}  // namespace quadform
