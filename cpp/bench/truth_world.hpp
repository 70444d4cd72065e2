// The truth world that the benchmarks time (BM_ClosedLoopPerVehicleTruthWorld, BM_Swarm with truth 1) and that
// quadform_flop_count counts (scripts/flops.sh): one definition, so that the count and the times are of the
// same work. python/quadform/bench/engine.py's TRUTH_WORLD is the same world for the Python swarm rows.
#pragma once

#include <type_traits>

#include <quadform/quadform.hpp>

namespace quadform_bench {

/// The whole truth world on (issue 13, item 4) in a tracking or formation scenario: the rigid-body dynamics,
/// first-order motor lag (20 ms), quadratic drag, Dryden wind (2 m/s mean, light turbulence 0.77 m/s), the
/// paper's gusts (in a formation each vehicle its own phase; the one vehicle of a tracking run keeps the
/// paper's, as BM_ClosedLoopPerVehicleTruthWorld has always timed it), a vehicle drawn +-10 % off the nominal
/// one, and noisy sensors the controller reads.
template <typename Scenario>
Scenario with_truth_world(Scenario sc) {
  if constexpr (std::is_same_v<Scenario, quadform::FormationScenario<double>>) sc.disturbance.independent = true;
  sc.truth.dynamics = "rigid_body";
  sc.truth.motor_time_constant = 0.02;
  sc.truth.drag = quadform::Vector3<double>::Constant(0.1);
  sc.truth.spread = 0.1;
  sc.wind.model = "dryden";
  sc.wind.mean = quadform::Vector3<double>(2.0, 0.0, 0.0);
  sc.wind.turbulence = 0.77;
  sc.sensors.position_std = 0.005;
  sc.sensors.velocity_std = 0.02;
  sc.sensors.attitude_std_deg = 0.1;
  sc.sensors.rate_std_deg = 0.5;
  return sc;
}

/// Simulation 1's default scenario with the whole truth world on.
inline quadform::TrackingScenario<double> truth_world_scenario() {
  return with_truth_world(quadform::TrackingScenario<double>{});
}

}  // namespace quadform_bench
