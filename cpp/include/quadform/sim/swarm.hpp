// A large formation for scale studies (docs/algorithm.md section 6, "swarms"): the same scenario family at
// any vehicle count, so that per-vehicle costs can be compared across counts (the benchmarks, the tests and
// `quadform.grid_formation` in Python all build it here).
#pragma once

#include <cmath>
#include <cstddef>

#include "quadform/sim/formation_sim.hpp"

namespace quadform {

/// `base` (its gains, world, leader and settings) with its vehicles and schedule replaced: the leader at the
/// origin, yaw 0, no delay; `followers` at rest, level, on a grid behind it, `columns` per row (0: a square,
/// ceil(sqrt(followers))) `spacing` [m] apart, the rows centred on the leader's x and stepping along -y from
/// -spacing; one interval from t = 0 whose offsets are that grid (the formation is held while the leader
/// flies its trajectory); link delays spread over 0.05 .. 0.15 s (follower j: 0.05 + 0.01 (j mod 11)).
/// Requires spacing > 0.
template <typename Scalar>
FormationScenario<Scalar> grid_formation(FormationScenario<Scalar> base, std::size_t followers,
                                         Scalar spacing = Scalar(4), std::size_t columns = 0) {
  if (columns == 0) columns = static_cast<std::size_t>(std::ceil(std::sqrt(double(followers))));
  if (columns == 0) columns = 1;
  base.vehicles.assign(1, VehicleConfig<Scalar>{Vector3<Scalar>::Zero(), Scalar(0), Scalar(0)});
  base.vehicles.reserve(followers + 1);
  FormationInterval<Scalar> iv;
  iv.t0 = Scalar(0);
  for (auto* list : {&iv.lambda_x, &iv.lambda_y, &iv.lambda_z, &iv.lambda_psi_deg}) list->reserve(followers);
  for (std::size_t j = 0; j < followers; ++j) {
    const Scalar x = spacing * (Scalar(j % columns) - Scalar(columns - 1) / Scalar(2));
    const Scalar y = -spacing * Scalar(1 + j / columns);
    base.vehicles.push_back({Vector3<Scalar>(x, y, Scalar(0)), Scalar(0), Scalar(0.05) + Scalar(0.01) * Scalar(j % 11)});
    iv.lambda_x.push_back(x);
    iv.lambda_y.push_back(y);
    iv.lambda_z.push_back(Scalar(0));
    iv.lambda_psi_deg.push_back(Scalar(0));
  }
  base.schedule = {iv};
  return base;
}

}  // namespace quadform
