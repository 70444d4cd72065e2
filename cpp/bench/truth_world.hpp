// The truth-world tracking scenario that the benchmarks time (BM_ClosedLoopPerVehicleTruthWorld) and that
// quadform_flop_count counts (scripts/flops.sh): one definition, so that the count and the time are of the
// same work.
#pragma once

#include <quadform/quadform.hpp>

namespace quadform_bench {

/// Simulation 1's default scenario with the whole truth world on (issue 13, item 4): the rigid-body dynamics,
/// first-order motor lag (20 ms), quadratic drag, Dryden wind (2 m/s mean, light turbulence 0.77 m/s), the
/// paper's gusts, a vehicle drawn +-10 % off the nominal one, and noisy sensors the controller reads.
inline quadform::TrackingScenario<double> truth_world_scenario() {
  quadform::TrackingScenario<double> sc;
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

}  // namespace quadform_bench
