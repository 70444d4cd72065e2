// Vehicles in SIMD lanes (issue 13, item 5), timed: `vehicles` independent vehicles of Simulation 1's family
// (the default TrackingScenario: Table 1 gains, its gusts, one RK4 sub-step per period), each control period
// one TrackingController step and one plant step per vehicle, in groups of `lanes` (TrackingLanes<lanes>;
// 1: TrackingController<double>, the scalar loop, for the ratio in the same run). The vehicles are cold in
// cache when their turn comes, as in a formation stepped period by period. Included by bench_main.cpp (the
// build's flags) and bench_lanes_avx2.cpp (-mavx2 -mfma), each its own executable: the library's inline
// functions compiled with two instruction sets never meet in one program.
#pragma once

#include <benchmark/benchmark.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include <quadform/quadform.hpp>
#include <quadform/sim/presets.hpp>
#include <quadform/sim/swarm.hpp>

#include "truth_world.hpp"

namespace quadform_bench {

/// Items processed and the counter `per_name`: the time of one of `vehicle_steps` per iteration.
inline void run_counters(benchmark::State& state, double vehicle_steps, const char* per_name) {
  state.SetItemsProcessed(static_cast<std::int64_t>(double(state.iterations()) * vehicle_steps));
  state.counters[per_name] =
      benchmark::Counter(vehicle_steps, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

/// 2 s of flight (200 periods) per iteration, restarted from the initial state each iteration.
inline constexpr int kLanesPeriods = 200;

/// N vehicles stepped as one: TrackingLanes<N>, or (N = 1) one TrackingController<double>.
template <int N>
struct Group {
  using Value = quadform::Lanes<N>;
  quadform::TrackingLanes<N> ctrl;
  quadform::State12<Value> s;
  static bool valid(const quadform::TrackingLanesOutput<N>& out) { return quadform::simd::all(out.valid); }
};
template <>
struct Group<1> {
  using Value = double;
  quadform::TrackingController<double> ctrl;
  quadform::State12<double> s;
  static bool valid(const quadform::TrackingOutput<double>& out) { return out.valid; }
};

template <int N>
void lanes_swarm(benchmark::State& state, std::size_t vehicles) {
  namespace qf = quadform;
  using Value = typename Group<N>::Value;
  const qf::TrackingScenario<double> sc;
  const qf::Quadrotor<double> plant(sc.plant);
  const qf::State12<double> s0 = sc.initial.state();
  std::vector<Group<N>> groups(vehicles / std::size_t(N));
  qf::State12<Value> start;
  for (int i = 0; i < 12; ++i) start(i) = Value(s0(i));
  for (auto& g : groups) {
    if (auto err = g.ctrl.configure(sc.plant, sc.control, sc.sim.control_period)) {
      state.SkipWithError(err->what().c_str());
      return;
    }
  }
  qf::TrackingSetpoint<Value> sp;
  for (int i = 0; i < 3; ++i) sp.position(i) = Value(sc.reference.position(i));
  sp.yaw = Value(qf::deg_to_rad(sc.reference.psi_deg));
  std::int64_t invalid = 0;
  for (auto _ : state) {
    state.PauseTiming();
    for (auto& g : groups) {
      g.s = start;
      g.ctrl.reset(g.s);
    }
    state.ResumeTiming();
    for (int k = 0; k < kLanesPeriods; ++k) {
      for (auto& g : groups) {
        const auto out = g.ctrl.step(g.s, sp);
        invalid += !Group<N>::valid(out);
        plant.integrate(g.s, out.rotor_speed, double(k) * sc.sim.control_period, sc.sim.control_period, 1,
                        sc.disturbance);
      }
    }
    benchmark::DoNotOptimize(groups.data());
    benchmark::ClobberMemory();
  }
  if (invalid != 0) state.SkipWithError("a command was not valid");
}

/// BM_SwarmLanes/vehicles:V/lanes:N: per_vehicle_step is the time of one vehicle's control period.
inline void swarm_lanes(benchmark::State& state) {
  const auto vehicles = static_cast<std::size_t>(state.range(0));
  switch (state.range(1)) {
    case 1:
      lanes_swarm<1>(state, vehicles);
      break;
    case 2:
      lanes_swarm<2>(state, vehicles);
      break;
    case 4:
      lanes_swarm<4>(state, vehicles);
      break;
    case 8:
      lanes_swarm<8>(state, vehicles);
      break;
    default:
      state.SkipWithError("lanes: allowed 1, 2, 4, 8");
      return;
  }
  const double vehicle_steps = double(vehicles) * kLanesPeriods;
  run_counters(state, vehicle_steps, "per_vehicle_step");
}

/// Swarm scale (issue 13): the tuned grid formation (quadform::grid_formation, square, 4 m apart) of `vehicles`
/// vehicles on `threads` threads, recording every 10th row; the loop set up once and rerun (its record reused),
/// so the time is the steps' and the rows'. 10 s of flight, 2 s for 10,000 vehicles (per vehicle-step the same
/// family). `block`: the longest block of steps (FormationSimulation; 1 steps the formation step by step, the
/// same record). `truth`: the whole truth world of truth_world.hpp on every vehicle (each its own wind, gust
/// phase, sensors and drawn vehicle). `lanes`: sim.lanes.
inline void formation_swarm(benchmark::State& state, std::size_t vehicles, unsigned threads, long block, bool truth,
                            long long lanes) {
  namespace qf = quadform;
  auto sc = qf::grid_formation(qf::presets::formation_tuned<double>(), vehicles - 1);
  if (truth) sc = with_truth_world(sc);
  sc.sim.duration = vehicles >= 10000 ? 2.0 : 10.0;
  sc.sim.record_every = 10;
  sc.sim.lanes = lanes;
  if (auto err = sc.validate()) {
    state.SkipWithError(("invalid scenario: " + err->what()).c_str());
    return;
  }
  qf::FormationSimulation<double> sim(sc, threads, block);
  qf::FormationRecord<double> rec;
  sim.fit(rec);
  bool diverged = false;
  for (auto _ : state) {
    sim.run(rec);
    benchmark::DoNotOptimize(rec.state.data());
    benchmark::ClobberMemory();
    diverged = rec.diverged;
  }
  if (diverged) state.SkipWithError("the swarm diverged");
  const double vehicle_steps = double(sc.sim.steps() + 1) * double(vehicles);
  run_counters(state, vehicle_steps, "per_vehicle_step");
}

/// BM_SwarmInLanes/vehicles:V/threads:T/lanes:N: formation_swarm in blocks of 64, ideal world, sim.lanes = N.
inline void formation_in_lanes(benchmark::State& state) {
  formation_swarm(state, static_cast<std::size_t>(state.range(0)), static_cast<unsigned>(state.range(1)),
                  quadform::kFormationBlockSteps, false, state.range(2));
}

}  // namespace quadform_bench
