// The metrics of a Simulation-1 run (DESIGN.md's definitions), computed where the record is, so that a batch
// computes them on its worker threads. Per axis x, y, z [m] and psi [deg], error = state - setpoint:
// settling time into the 2 % band of the step (last exit), peak-to-peak and max |error| over t >= 15 s,
// RMS over t >= 10 s; plus the largest tilt, the thrust range and its mean over t >= 15 s, the rows with a
// rotor at a limit, and when the vehicle first went below the ground after take-off.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "quadform/math.hpp"
#include "quadform/sim/tracking_sim.hpp"

namespace quadform {

template <typename Scalar>
struct AxisMetrics {
  Scalar settling_time_2pct{std::numeric_limits<Scalar>::quiet_NaN()};  ///< [s] NaN: never settled / no step
  Scalar p2p_ss{std::numeric_limits<Scalar>::quiet_NaN()};              ///< NaN: the run is shorter than 15 s
  Scalar max_abs_ss{std::numeric_limits<Scalar>::quiet_NaN()};
  Scalar rms{std::numeric_limits<Scalar>::quiet_NaN()};
};

template <typename Scalar>
struct TrackingMetrics {
  static constexpr Scalar kSteadyStart = Scalar(15);  ///< [s] window of p2p_ss and max_abs_ss
  static constexpr Scalar kRmsStart = Scalar(10);     ///< [s] window of rms
  static constexpr int kColumns[4] = {kX, kY, kZ, kPsi};

  AxisMetrics<Scalar> axes[4]{};  ///< x, y, z, psi
  Scalar max_tilt_deg{std::numeric_limits<Scalar>::quiet_NaN()};
  Scalar thrust_min{std::numeric_limits<Scalar>::quiet_NaN()};
  Scalar thrust_max{std::numeric_limits<Scalar>::quiet_NaN()};
  Scalar thrust_mean_ss{std::numeric_limits<Scalar>::quiet_NaN()};  ///< [N] commanded, over t >= 15 s
  long rotor_limit_hits{0};
  Scalar ground_violation_at{std::numeric_limits<Scalar>::quiet_NaN()};  ///< [s] NaN: never
};

namespace detail {
/// Reported, not modelled (docs/algorithm.md section 6): the first t_k at which a vehicle's true z is below 0
/// after it has been above 0.05 m (taken off), or below -0.05 m at all (it sank through the ground without
/// lifting off); NaN if none. `state` holds 12 columns per vehicle.
template <typename Scalar, typename Rows>
Scalar first_ground_violation(const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& t, const Rows& state, long rows,
                              long vehicles) {
  const Scalar margin = Scalar(0.05);
  // Row by row (the record is row-major), an airborne flag per vehicle: the first row with a violation is
  // the first violation (rows are in time order).
  std::vector<std::int8_t> airborne(static_cast<std::size_t>(vehicles), 0);
  for (long k = 0; k < rows; ++k) {
    for (long i = 0; i < vehicles; ++i) {
      const Scalar z = state(k, 12 * i + kZ);
      if ((airborne[std::size_t(i)] && z < Scalar(0)) || z < -margin) return t(k);
      if (z > margin) airborne[std::size_t(i)] = 1;
    }
  }
  return std::numeric_limits<Scalar>::quiet_NaN();
}
}  // namespace detail

/// The metrics of `rec` (rows 0 .. rec.rows-1) for rotor limits [w_min, w_max].
template <typename Scalar>
TrackingMetrics<Scalar> tracking_metrics(const TrackingRecord<Scalar>& rec, Scalar w_min, Scalar w_max) {
  TrackingMetrics<Scalar> m;
  const long n = rec.rows;
  if (n == 0) return m;
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  for (int a = 0; a < 4; ++a) {
    const int col = TrackingMetrics<Scalar>::kColumns[a];
    const Scalar scale = a == 3 ? rad_to_deg(Scalar(1)) : Scalar(1);
    const Scalar band = Scalar(0.02) * std::abs(rec.reference(n - 1, col) - rec.state(0, col)) * scale;
    long last_out = -1;
    Scalar lo = std::numeric_limits<Scalar>::infinity(), hi = -lo, max_abs = 0, sum_sq = 0;
    long n_ss = 0, n_rms = 0;
    for (long k = 0; k < n; ++k) {
      const Scalar e = (rec.state(k, col) - rec.reference(k, col)) * scale;
      if (std::abs(e) > band || !(e == e)) last_out = k;
      if (rec.t(k) >= TrackingMetrics<Scalar>::kSteadyStart) {
        lo = std::min(lo, e);
        hi = std::max(hi, e);
        max_abs = std::max(max_abs, std::abs(e));
        ++n_ss;
      }
      if (rec.t(k) >= TrackingMetrics<Scalar>::kRmsStart) {
        sum_sq += e * e;
        ++n_rms;
      }
    }
    AxisMetrics<Scalar>& out = m.axes[a];
    if (band > Scalar(0)) out.settling_time_2pct = last_out < 0 ? rec.t(0) : (last_out + 1 < n ? rec.t(last_out + 1) : nan);
    if (n_ss > 0) {
      out.p2p_ss = hi - lo;
      out.max_abs_ss = max_abs;
    }
    if (n_rms > 0) out.rms = std::sqrt(sum_sq / Scalar(n_rms));
  }
  const Scalar tol = Scalar(1e-9) * std::max(Scalar(1), w_max);
  Scalar min_cos = std::numeric_limits<Scalar>::infinity();
  m.thrust_min = m.thrust_max = rec.control(0, 0);
  for (long k = 0; k < n; ++k) {
    min_cos = std::min(min_cos, std::cos(rec.state(k, kPhi)) * std::cos(rec.state(k, kTheta)));
    m.thrust_min = std::min(m.thrust_min, rec.control(k, 0));
    m.thrust_max = std::max(m.thrust_max, rec.control(k, 0));
    const auto w = rec.rotor_speed.row(k);
    if (w.maxCoeff() >= w_max - tol || w.minCoeff() <= w_min + tol) ++m.rotor_limit_hits;
  }
  Scalar thrust_sum = 0;
  long n_thrust = 0;
  for (long k = 0; k < n; ++k) {
    if (rec.t(k) < TrackingMetrics<Scalar>::kSteadyStart) continue;
    thrust_sum += rec.control(k, 0);
    ++n_thrust;
  }
  if (n_thrust > 0) m.thrust_mean_ss = thrust_sum / Scalar(n_thrust);
  m.ground_violation_at = detail::first_ground_violation(rec.t, rec.state, n, 1);
  m.max_tilt_deg = rad_to_deg(std::acos(std::min(Scalar(1), std::max(Scalar(-1), min_cos))));
  return m;
}

}  // namespace quadform
