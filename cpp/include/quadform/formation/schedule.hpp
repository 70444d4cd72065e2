// Formation schedule: intervals, each with the desired lambda of every follower (paper Table 2).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "quadform/detail/validate.hpp"
#include "quadform/formation/relative_motion.hpp"
#include "quadform/math.hpp"

namespace quadform {

/// One interval of the schedule, from `t0` to the next interval's `t0`. Entry j is follower j (the j-th
/// vehicle after the leader, in vehicle order).
template <typename Scalar>
struct FormationInterval {
  Scalar t0{0};                        ///< [s] start
  std::vector<Scalar> lambda_x{};      ///< [m]
  std::vector<Scalar> lambda_y{};      ///< [m]
  std::vector<Scalar> lambda_z{};      ///< [m]
  std::vector<Scalar> lambda_psi_deg{};  ///< [deg]

  /// lambda_ref of follower j, psi in rad.
  Vector4<Scalar> offset(std::size_t j) const {
    return Vector4<Scalar>(lambda_x[j], lambda_y[j], lambda_z[j], deg_to_rad(lambda_psi_deg[j]));
  }
};

/// Validates a schedule for `followers` followers: first t0 = 0, increasing, every list of that length, finite.
template <typename Scalar>
Validation validate_schedule(const std::vector<FormationInterval<Scalar>>& schedule, std::size_t followers) {
  detail::Checker c;
  c.require(!schedule.empty(), "schedule", "needs at least one interval");
  for (std::size_t i = 0; i < schedule.size() && c.ok(); ++i) {
    const auto& iv = schedule[i];
    const std::string at = "schedule[" + std::to_string(i) + "]";
    c.require(i > 0 || iv.t0 == Scalar(0), (at + ".t0").c_str(), [&] {
      return "= " + detail::num(double(iv.t0)) +
             ": the first interval must start at 0";
    });
    c.require(i == 0 || iv.t0 > schedule[i - 1].t0, (at + ".t0").c_str(), [&] {
      return "= " + detail::num(double(iv.t0)) + ": interval starts must increase strictly";
    });
    const std::vector<Scalar>* lists[4] = {&iv.lambda_x, &iv.lambda_y, &iv.lambda_z, &iv.lambda_psi_deg};
    static const char* names[4] = {"lambda_x", "lambda_y", "lambda_z", "lambda_psi_deg"};
    for (int k = 0; k < 4; ++k) {
      const std::string field = at + "." + names[k];
      c.require(lists[k]->size() == followers, field.c_str(), [&] {
        return "has " + std::to_string(lists[k]->size()) + " entries: needs one per follower (" +
               std::to_string(followers) + ")";
      });
      bool finite = true;
      for (Scalar v : *lists[k]) finite = finite && std::isfinite(double(v));
      c.require(finite, field.c_str(), "must be finite numbers");
    }
  }
  return c.result();
}

/// The index of the interval that contains t (an interval starting within 1e-9 s after t counts as started).
template <typename Scalar>
std::size_t interval_at(const std::vector<FormationInterval<Scalar>>& schedule, Scalar t) noexcept {
  std::size_t i = 0;
  while (i + 1 < schedule.size() && schedule[i + 1].t0 <= t + kEventTimeTolerance<Scalar>) ++i;
  return i;
}

/// Leader selection when the leader fails: the surviving follower with the smallest offset
/// |(lambda_x, lambda_y, lambda_z)| in `interval`; ties go to the lowest number. `alive[j]` says whether
/// follower j survives. Returns the follower index, or -1 if none survives.
template <typename Scalar>
int select_new_leader(const FormationInterval<Scalar>& interval, const std::vector<bool>& alive) noexcept {
  int best = -1;
  Scalar best_norm = Scalar(0);
  for (std::size_t j = 0; j < alive.size(); ++j) {
    if (!alive[j]) continue;
    const Scalar n = interval.offset(j).template head<3>().norm();
    if (best < 0 || n < best_norm) {
      best = static_cast<int>(j);
      best_norm = n;
    }
  }
  return best;
}

}  // namespace quadform
