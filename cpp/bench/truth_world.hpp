// The truth world that the benchmarks time (BM_ClosedLoopPerVehicleTruthWorld, BM_Swarm with truth 1) and that
// quadform_flop_count counts (scripts/flops.sh): one definition, so that the count and the times are of the
// same work. python/quadform/bench/engine.py's TRUTH_WORLD is the same world for the Python swarm rows.
#pragma once

#include <type_traits>
#include <utility>

#include <quadform/quadform.hpp>

namespace quadform_bench {

/// The truth world's effects in the order the ladder of BM_TruthWorldLadder adds them (each row has the ones
/// before it): 1 the rigid-body dynamics and a vehicle drawn +-10 % off the nominal one (in a formation each
/// vehicle its own gust phase; the one vehicle of a tracking run keeps the paper's, as
/// BM_ClosedLoopPerVehicleTruthWorld has always timed it); 2 first-order motor lag (20 ms); 3 quadratic drag
/// in a 2 m/s mean wind; 4 Dryden turbulence on it (light, 0.77 m/s); 5 noisy sensors that the controller reads.
inline constexpr int kTruthEffects = 5;

/// `sc` with the first `effects` (0 .. kTruthEffects) of the truth world on.
template <typename Scenario>
Scenario with_truth_effects(Scenario sc, int effects) {
  if (effects >= 1) {
    if constexpr (std::is_same_v<Scenario, quadform::FormationScenario<double>>) sc.disturbance.independent = true;
    sc.truth.dynamics = "rigid_body";
    sc.truth.spread = 0.1;
  }
  if (effects >= 2) sc.truth.motor_time_constant = 0.02;
  if (effects >= 3) {
    sc.truth.drag = quadform::Vector3<double>::Constant(0.1);
    sc.wind.model = "constant";
    sc.wind.mean = quadform::Vector3<double>(2.0, 0.0, 0.0);
  }
  if (effects >= 4) {
    sc.wind.model = "dryden";
    sc.wind.turbulence = 0.77;
  }
  if (effects >= 5) {
    sc.sensors.position_std = 0.005;
    sc.sensors.velocity_std = 0.02;
    sc.sensors.attitude_std_deg = 0.1;
    sc.sensors.rate_std_deg = 0.5;
  }
  return sc;
}

/// The whole truth world on (issue 13, item 4) in a tracking or formation scenario: every effect above.
template <typename Scenario>
Scenario with_truth_world(Scenario sc) {
  return with_truth_effects(std::move(sc), kTruthEffects);
}

/// Simulation 1's default scenario with the whole truth world on.
inline quadform::TrackingScenario<double> truth_world_scenario() {
  return with_truth_world(quadform::TrackingScenario<double>{});
}

}  // namespace quadform_bench
