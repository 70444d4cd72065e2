// The metrics of a Simulation-2 run (DESIGN.md's definitions), computed where the record is, so that a batch
// computes them on its worker threads. Per pair (leader, follower), per interval of the schedule (a leader
// failure starts a new one), per channel x, y, z [m] and psi [deg], error = lambda - lambda_ref over the
// interval's rows where the follower has a lambda (not the leader, not a failed vehicle):
//   overshoot        how far the error goes past zero on the side opposite to where it starts; for a channel
//                    that starts within its fine band (nothing to converge), its largest excursion |e|;
//   t_within_coarse  time from the interval's start after which |e| stays within 0.1 m (1 deg), last exit;
//   t_within_fine    the same within 0.02 m (0.2 deg);
//   rms_last5        RMS of e over the interval's last 5 s.
// The NumPy reference computes the same from the arrays (python/quadform/reference/metrics.py); the tests
// compare the two on whole runs.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

#include "quadform/math.hpp"
#include "quadform/sim/formation_sim.hpp"
#include "quadform/sim/tracking_metrics.hpp"

namespace quadform {

template <typename Scalar>
struct FormationAxisMetrics {
  Scalar overshoot{0};
  Scalar t_within_coarse{std::numeric_limits<Scalar>::quiet_NaN()};  ///< [s] NaN: ends outside the band
  Scalar t_within_fine{std::numeric_limits<Scalar>::quiet_NaN()};    ///< [s] NaN: ends outside the band
  Scalar rms_last5{std::numeric_limits<Scalar>::quiet_NaN()};        ///< NaN: no row in the window
};

template <typename Scalar>
struct FormationIntervalMetrics {
  Scalar t0{0}, t1{0};                 ///< [s] the interval [t0, t1) (t1 included in the last one)
  FormationAxisMetrics<Scalar> axes[4]{};  ///< x, y, z, psi
};

template <typename Scalar>
struct FormationPairMetrics {
  int leader{0}, follower{0};  ///< vehicle numbers from 1, as in the paper
  Scalar tau{0};               ///< [s] the follower's link delay
  std::vector<FormationIntervalMetrics<Scalar>> intervals{};
};

template <typename Scalar>
struct FormationMetrics {
  static constexpr Scalar kCoarse[4] = {Scalar(0.1), Scalar(0.1), Scalar(0.1), Scalar(1)};   ///< [m, deg]
  static constexpr Scalar kFine[4] = {Scalar(0.02), Scalar(0.02), Scalar(0.02), Scalar(0.2)};  ///< [m, deg]
  static constexpr Scalar kLast = Scalar(5);  ///< [s] RMS window at the end of each interval

  Scalar min_separation{std::numeric_limits<Scalar>::quiet_NaN()};  ///< [m] NaN: no finite row
  long collisions{0};  ///< rows with two vehicles closer than sim.collision_distance (true positions)
  Scalar ground_violation_at{std::numeric_limits<Scalar>::quiet_NaN()};  ///< [s] first vehicle below ground; NaN: never
  /// The pairs of the first leader first, then those formed after a failure; each group by (leader, follower).
  std::vector<FormationPairMetrics<Scalar>> pairs{};
};

namespace detail {
/// One channel's running metrics over the selected rows of one interval, in time order.
template <typename Scalar>
struct AxisAccumulator {
  Scalar coarse, fine;
  bool started{false}, any_nan{false}, out_coarse{false}, out_fine{false};
  Scalar e0{0}, max_abs{0}, max_past{-std::numeric_limits<Scalar>::infinity()};
  Scalar settle_coarse{0}, settle_fine{0}, sum_sq{0};
  long n_last{0};

  // A band is left at a row outside it; the settling time is that of the next row inside it.
  static void band(bool outside, bool& out, Scalar& settle, Scalar rel) {
    if (outside) {
      out = true;
    } else if (out) {
      out = false;
      settle = rel;
    }
  }

  void add(Scalar e, Scalar rel, bool in_last) {
    if (!started) {
      started = true;
      e0 = e;
      settle_coarse = settle_fine = rel;
    }
    if (e != e) any_nan = true;
    const Scalar a = std::abs(e);
    max_abs = std::max(max_abs, a);
    max_past = std::max(max_past, -sign(e0) * e);
    band(a > coarse, out_coarse, settle_coarse, rel);  // NaN compares false: not outside, as NumPy's |e| > band
    band(a > fine, out_fine, settle_fine, rel);
    if (in_last) {
      sum_sq += e * e;
      ++n_last;
    }
  }

  FormationAxisMetrics<Scalar> result() const {
    const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    FormationAxisMetrics<Scalar> m;
    if (std::abs(e0) <= fine)
      m.overshoot = any_nan ? nan : max_abs;
    else
      m.overshoot = any_nan ? Scalar(0) : std::max(Scalar(0), max_past);
    m.t_within_coarse = out_coarse ? nan : settle_coarse;
    m.t_within_fine = out_fine ? nan : settle_fine;
    if (n_last > 0) m.rms_last5 = std::sqrt(sum_sq / Scalar(n_last));
    return m;
  }
};
}  // namespace detail

/// The metrics of `rec`, a finished run of `sc` (rows 0 .. rec.rows-1).
template <typename Scalar>
FormationMetrics<Scalar> formation_metrics(const FormationRecord<Scalar>& rec, const FormationScenario<Scalar>& sc) {
  using M = FormationMetrics<Scalar>;
  M out;
  const long n = rec.rows, nv = rec.vehicles;
  for (long k = 0; k < n; ++k)
    if (std::isfinite(rec.separation(k)) && !(rec.separation(k) >= out.min_separation))
      out.min_separation = rec.separation(k);
  for (long k = 0; k < n; ++k) out.collisions += rec.separation(k) < sc.sim.collision_distance ? 1 : 0;
  out.ground_violation_at = detail::first_ground_violation(rec.t, rec.state, n, nv);
  if (n == 0) return out;

  // Interval bounds: the schedule's starts and the failure, those before the end, then the end.
  std::vector<Scalar> bounds;
  for (const auto& iv : sc.schedule) bounds.push_back(iv.t0);
  if (rec.failed_leader >= 0) bounds.push_back(rec.failed_at);
  std::sort(bounds.begin(), bounds.end());
  bounds.erase(std::unique(bounds.begin(), bounds.end()), bounds.end());
  const Scalar end = rec.diverged ? rec.t(n - 1) : sc.sim.duration;
  bounds.erase(std::remove_if(bounds.begin(), bounds.end(), [&](Scalar b) { return !(b < end); }), bounds.end());
  bounds.push_back(end);

  const Scalar scale[4] = {Scalar(1), Scalar(1), Scalar(1), rad_to_deg(Scalar(1))};
  const int first_leader = rec.leader(0) + 1;
  const Scalar* t_begin = rec.t.data();
  const Scalar* t_end = t_begin + n;
  // Row by row (the record is row-major: one pass over memory), a channel accumulator per vehicle; the pair
  // of (leader, follower) found through an index, so the whole is O(rows x vehicles).
  std::vector<detail::AxisAccumulator<Scalar>> acc(static_cast<std::size_t>(4 * nv));
  std::vector<int> lead(static_cast<std::size_t>(nv));
  std::unordered_map<long long, std::size_t> pair_index;
  for (std::size_t j = 0; j + 1 < bounds.size(); ++j) {
    const Scalar t0 = bounds[j], t1 = bounds[j + 1];
    const bool last_interval = j + 2 == bounds.size();
    const long start = std::lower_bound(t_begin, t_end, t0) - t_begin;  // t is ascending
    const long stop = (last_interval ? std::upper_bound(t_begin, t_end, t1) : std::lower_bound(t_begin, t_end, t1)) -
                      t_begin;
    const long last_from = std::lower_bound(t_begin + start, t_begin + stop, t1 - M::kLast) - t_begin;
    for (std::size_t a = 0; a < acc.size(); ++a) {
      acc[a] = detail::AxisAccumulator<Scalar>{};
      acc[a].coarse = M::kCoarse[a % 4];
      acc[a].fine = M::kFine[a % 4];
    }
    std::fill(lead.begin(), lead.end(), -1);
    for (long k = start; k < stop; ++k) {
      const Scalar rel = rec.t(k) - t0;
      const bool in_last = k >= last_from;
      const auto lam = rec.lambda.row(k);
      const auto ref = rec.lambda_ref.row(k);
      for (long i = 0; i < nv; ++i) {
        const long col = 4 * i;
        if (!std::isfinite(lam(col))) continue;  // the leader, or a failed vehicle
        if (lead[std::size_t(i)] < 0) lead[std::size_t(i)] = rec.leader(k) + 1;
        for (int c = 0; c < 4; ++c) acc[std::size_t(col + c)].add((lam(col + c) - ref(col + c)) * scale[c], rel, in_last);
      }
    }
    for (long i = 0; i < nv; ++i) {
      const int l = lead[std::size_t(i)];
      if (l < 0) continue;
      const long long key = (long long)l * (nv + 1) + (i + 1);
      auto found = pair_index.find(key);
      if (found == pair_index.end()) {
        found = pair_index.emplace(key, out.pairs.size()).first;
        out.pairs.push_back({l, int(i) + 1, sc.vehicles[std::size_t(i)].delay, {}});
      }
      FormationIntervalMetrics<Scalar> iv;
      iv.t0 = t0;
      iv.t1 = t1;
      for (int c = 0; c < 4; ++c) iv.axes[c] = acc[std::size_t(4 * i + c)].result();
      out.pairs[found->second].intervals.push_back(iv);
    }
  }
  std::stable_sort(out.pairs.begin(), out.pairs.end(), [&](const auto& a, const auto& b) {
    return std::make_tuple(a.leader != first_leader, a.leader, a.follower) <
           std::make_tuple(b.leader != first_leader, b.leader, b.follower);
  });
  return out;
}

}  // namespace quadform
