// Google Benchmark suite of quadform: the ADRC building blocks, one controller step, one plant step, the
// closed loop of one vehicle, and whole runs (Simulation 1, Simulation 2 tuned, a 100-follower formation).
//
// Inputs are realistic and vary from one iteration to the next (a slowly varying measurement, or the states a
// real closed-loop run went through), cycled from precomputed tables so that the compiler can neither fold the
// work away nor hoist it out of the loop. Every result goes through benchmark::DoNotOptimize.
//
// Counters: `items_per_second` is calls (or vehicle-steps) per second; `per_step`, `per_vehicle_step` are the
// time of one control period (of one vehicle) in seconds (shown with an SI prefix in the console table).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define QUADFORM_BENCH_AVX2_FMA 1
#endif

#include <quadform/quadform.hpp>

#include "lanes_bench.hpp"
#include "truth_world.hpp"

namespace qf = quadform;

namespace {

constexpr double kH = 0.01;               // control period of Table 1
constexpr std::size_t kTable = 4096;      // length of the input tables (a power of two)
constexpr std::size_t kMask = kTable - 1;
constexpr double kPi = 3.14159265358979323846;
// Angular frequencies that make a signal periodic over the table (no jump when it wraps).
constexpr double omega(int cycles) { return 2.0 * kPi * cycles / (double(kTable) * kH); }

// ---------------------------------------------------------------------------------------------------------
// Scenarios

/// Simulation 2 with the tuned preset (formation_tuned.toml; quadform/sim/presets.hpp, pinned equal to it).
qf::FormationScenario<double> tuned_formation() { return qf::presets::formation_tuned(); }

/// The tuned Simulation 2 with `followers` followers on the library's grid (quadform::grid_formation, 10 per
/// row, 4 m apart; the formation is held while the leader accelerates to 0.54 m/s; minimum separation ~4 m).
/// (Offsets that ask the outer followers to move several metres with 0.15 s delay make some pairs oscillate
/// with the tuned gains, so the grid is held, not reshaped.)
qf::FormationScenario<double> big_formation(int followers, double duration) {
  qf::FormationScenario<double> sc = qf::grid_formation(tuned_formation(), std::size_t(followers), 4.0, 10);
  sc.sim.duration = duration;
  return sc;
}

template <typename Scenario>
bool usable(benchmark::State& state, const Scenario& sc) {
  if (auto err = sc.validate()) {
    state.SkipWithError(("invalid scenario: " + err->what()).c_str());
    return false;
  }
  return true;
}

/// The states, rotor speeds, setpoints the paper's Simulation 1 went through (recorded once).
const qf::TrackingRecord<double>& sim1_record() {
  static const qf::TrackingRecord<double> rec = qf::simulate_tracking(qf::TrackingScenario<double>{});
  return rec;
}

/// The tuned Simulation 2 (recorded once): follower 1 (vehicle 2 of the paper, delay 0.15 s) is used.
const qf::FormationRecord<double>& sim2_record() {
  static const qf::FormationRecord<double> rec = qf::simulate_formation(tuned_formation());
  return rec;
}

std::vector<qf::State12<double>> states_of(const Eigen::Ref<const Eigen::MatrixXd>& block, long rows) {
  std::vector<qf::State12<double>> out(static_cast<std::size_t>(rows));
  for (long k = 0; k < rows; ++k) out[static_cast<std::size_t>(k)] = block.row(k).transpose();
  return out;
}

void per_call_counters(benchmark::State& state) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

/// The benchmark loop over a recorded sequence of n samples: `step(k)` once per iteration, `restart()` before
/// the sequence begins again (so that a controller's state does not run on past the end of its data).
template <typename Restart, typename Step>
void replay(benchmark::State& state, std::size_t n, const Restart& restart, const Step& step) {
  std::size_t k = 0;
  for (auto _ : state) {
    if (k == n) {
      k = 0;
      restart();
    }
    step(k++);
  }
  per_call_counters(state);
}

// ---------------------------------------------------------------------------------------------------------
// ADRC building blocks

/// fal of eq 8 as the observers call it (parameters bound, delta^(alpha-1) precomputed). Args: alpha in
/// hundredths, branch (1: |e| > delta, 0: |e| <= delta). delta = 0.5 (Table 1).
void BM_Fal(benchmark::State& state) {
  const double alpha = double(state.range(0)) / 100.0, delta = 0.5;
  const bool outer = state.range(1) != 0;
  std::vector<double> e(kTable);
  for (std::size_t k = 0; k < kTable; ++k) {
    const double s = std::sin(2.0 * kPi * double(k) / 256.0);
    e[k] = outer ? (s < 0 ? -1.0 : 1.0) * delta * (1.02 + 2.0 * std::abs(s)) : 0.98 * delta * s;
  }
  const qf::Fal<double> fal(alpha, delta);
  std::size_t k = 0;
  for (auto _ : state) {
    double y = fal(e[k++ & kMask]);
    benchmark::DoNotOptimize(y);
  }
  state.SetLabel(std::string(outer ? "|e|>delta" : "|e|<=delta") + " alpha=" + std::to_string(alpha).substr(0, 4));
  per_call_counters(state);
}
BENCHMARK(BM_Fal)->ArgNames({"alpha_x100", "outer"})->Args({50, 1})->Args({50, 0})->Args({65, 1})->Args({65, 0});

/// The free function fal(e, alpha, delta), which recomputes delta^(alpha - 1) on every call (not the hot path).
void BM_FalFreeFunction(benchmark::State& state) {
  const double alpha = double(state.range(0)) / 100.0, delta = 0.5;
  std::vector<double> e(kTable);
  for (std::size_t k = 0; k < kTable; ++k) e[k] = 2.0 * delta * std::sin(2.0 * kPi * double(k) / 256.0);
  std::size_t k = 0;
  for (auto _ : state) {
    double y = qf::fal(e[k++ & kMask], alpha, delta);
    benchmark::DoNotOptimize(y);
  }
  per_call_counters(state);
}
BENCHMARK(BM_FalFreeFunction)->ArgName("alpha_x100")->Arg(50)->Arg(65);

/// fhan on the (x1 - v, x2) pairs of a real TD transient (Table 1: r_z = 0.5, h0 = 0.05; a +-1 square wave
/// every 5 s), so both of its branches are taken as often as in use.
void BM_Fhan(benchmark::State& state) {
  const double r = 0.5, h0 = 0.05;
  std::vector<double> x1(kTable), x2(kTable);
  qf::TrackingDifferentiator<double> td(qf::TdParams<double>{r, h0, kH});
  for (std::size_t k = 0; k < kTable; ++k) {
    const double v = (k / 500) % 2 == 0 ? 1.0 : -1.0;
    x1[k] = td.x1() - v;
    x2[k] = td.x2();
    td.step(v);
  }
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = k++ & kMask;
    double a = qf::fhan(x1[i], x2[i], r, h0);
    benchmark::DoNotOptimize(a);
  }
  per_call_counters(state);
}
BENCHMARK(BM_Fhan);

/// One step of the tracking differentiator of eq 11 (Table 1: r_z = 0.5, h0 = 0.05, h = 0.01) on a slowly
/// varying setpoint. Each step needs the last one's state, so this is the step's latency. On this input fhan
/// takes its square-root branch in 98 % of the steps and saturates (|fst| = r) in 37 %.
void BM_TdStep(benchmark::State& state) {
  std::vector<double> v(kTable);
  for (std::size_t k = 0; k < kTable; ++k) {
    const double t = double(k) * kH;
    v[k] = 2.0 + 0.5 * std::sin(omega(2) * t) + 0.1 * std::sin(omega(15) * t);
  }
  qf::TrackingDifferentiator<double> td(qf::TdParams<double>{0.5, 0.05, kH});
  td.reset(v[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    bool ok = td.step(v[k++ & kMask]);
    benchmark::DoNotOptimize(ok);
    double x1 = td.x1(), x2 = td.x2();
    benchmark::DoNotOptimize(x1);
    benchmark::DoNotOptimize(x2);
  }
  per_call_counters(state);
}
BENCHMARK(BM_TdStep);

/// Three independent TDs stepped together (as the controller's x, y, z position TDs are): a single TD is a
/// serial chain (a square root on its sample-to-sample path), so BM_TdStep is its latency; this is the cost
/// per TD when several are in flight. Counter `per_td`: time per TD step.
void BM_TdStepThreeInterleaved(benchmark::State& state) {
  std::vector<double> v(kTable);
  for (std::size_t k = 0; k < kTable; ++k) {
    const double t = double(k) * kH;
    v[k] = 2.0 + 0.5 * std::sin(omega(2) * t) + 0.1 * std::sin(omega(15) * t);
  }
  qf::TrackingDifferentiator<double> td[3];
  const double r[3] = {0.1, 0.1, 0.5};  // Table 1: r_xy, r_xy, r_z
  for (int i = 0; i < 3; ++i) {
    td[i] = qf::TrackingDifferentiator<double>(qf::TdParams<double>{r[i], 0.05, kH});
    td[i].reset(v[0]);
  }
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t j = k++;
    for (int i = 0; i < 3; ++i) {
      bool ok = td[i].step(v[(j + 700 * std::size_t(i)) & kMask]);
      benchmark::DoNotOptimize(ok);
    }
    double x = td[0].x1() + td[1].x1() + td[2].x1();
    benchmark::DoNotOptimize(x);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * 3);
  state.counters["per_td"] =
      benchmark::Counter(3.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_TdStepThreeInterleaved);

/// One step of the second-order ESO of eq 23 (Table 1 outer loop: beta01 = 100, beta02 = 300, alpha 0.5,
/// delta 0.5, h 0.01) on a slowly varying velocity measurement and known input.
void BM_Eso2Step(benchmark::State& state) {
  std::vector<double> y(kTable), b(kTable);
  for (std::size_t k = 0; k < kTable; ++k) {
    const double t = double(k) * kH;
    y[k] = 0.3 * std::sin(omega(3) * t) + 0.05 * std::sin(omega(20) * t);
    b[k] = 0.3 * omega(3) * std::cos(omega(3) * t);
  }
  qf::Eso2<double> eso(qf::Eso2Params<double>{100.0, 300.0, 0.5, 0.5, kH});
  eso.reset(y[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = k++ & kMask;
    bool ok = eso.step(y[i], b[i]);
    benchmark::DoNotOptimize(ok);
    double z1 = eso.z1(), z2 = eso.z2();
    benchmark::DoNotOptimize(z1);
    benchmark::DoNotOptimize(z2);
  }
  per_call_counters(state);
}
BENCHMARK(BM_Eso2Step);

/// One step of the third-order ESO of eq 27 (Table 1 inner loop: beta 200, 600, 2000, alpha 0.5 and 0.25,
/// delta 0.5, h 0.01) on a slowly varying altitude and known input.
void BM_Eso3Step(benchmark::State& state) {
  std::vector<double> y(kTable), b(kTable);
  for (std::size_t k = 0; k < kTable; ++k) {
    const double t = double(k) * kH;
    y[k] = 2.0 + 0.5 * std::sin(omega(2) * t) + 0.02 * std::sin(omega(25) * t);
    b[k] = -0.5 * omega(2) * omega(2) * std::sin(omega(2) * t);
  }
  qf::Eso3<double> eso(qf::Eso3Params<double>{200.0, 600.0, 2000.0, 0.5, 0.25, 0.5, kH});
  eso.reset(y[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = k++ & kMask;
    bool ok = eso.step(y[i], b[i]);
    benchmark::DoNotOptimize(ok);
    double z1 = eso.z1(), z2 = eso.z2(), z3 = eso.z3();
    benchmark::DoNotOptimize(z1);
    benchmark::DoNotOptimize(z2);
    benchmark::DoNotOptimize(z3);
  }
  per_call_counters(state);
}
BENCHMARK(BM_Eso3Step);

// ---------------------------------------------------------------------------------------------------------
// Controllers and plant

/// TrackingController<double>::step with the setpoint arranged by the TDs (Simulation 1, Table 1 gains), on
/// the states the closed-loop Simulation 1 went through. The controller is reset when the states wrap around.
void BM_TrackingControllerStepArranged(benchmark::State& state) {
  const qf::TrackingScenario<double> sc;
  if (!usable(state, sc)) return;
  const auto& rec = sim1_record();
  const auto states = states_of(rec.state, rec.rows);
  qf::TrackingController<double> ctrl;
  ctrl.configure(sc.plant, sc.control, sc.sim.control_period);
  ctrl.reset(states[0]);
  qf::TrackingSetpoint<double> sp;
  sp.position = sc.reference.position;
  sp.yaw = qf::deg_to_rad(sc.reference.psi_deg);
  replay(state, states.size(), [&] { ctrl.reset(states[0]); }, [&](std::size_t k) {
    auto out = ctrl.step(states[k], sp);
    benchmark::DoNotOptimize(out);
  });
}
BENCHMARK(BM_TrackingControllerStepArranged);

/// TrackingController<double>::step fed forward (as every formation vehicle is): the states and references
/// follower 1 of the tuned Simulation 2 went through (accelerations by differencing the reference velocity).
void BM_TrackingControllerStepFeedforward(benchmark::State& state) {
  const auto sc = tuned_formation();
  if (!usable(state, sc)) return;
  const auto& rec = sim2_record();
  const long n = rec.rows, c = 12;  // vehicle index 1
  const auto states = states_of(rec.state.middleCols(c, 12), n);
  std::vector<qf::TrackingSetpoint<double>> sps(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k) {
    const long k1 = k + 1 < n ? k + 1 : k;
    auto& sp = sps[static_cast<std::size_t>(k)];
    sp.feedforward = true;
    for (int a = 0; a < 3; ++a) {
      sp.position(a) = rec.reference(k, c + qf::kX + a);
      sp.velocity(a) = rec.reference(k, c + qf::kU + a);
      sp.acceleration(a) = (rec.reference(k1, c + qf::kU + a) - rec.reference(k, c + qf::kU + a)) / kH;
    }
    sp.yaw = rec.reference(k, c + qf::kPsi);
    sp.yaw_rate = rec.reference(k, c + qf::kR);
    sp.yaw_acceleration = (rec.reference(k1, c + qf::kR) - rec.reference(k, c + qf::kR)) / kH;
  }
  qf::TrackingController<double> ctrl;
  ctrl.configure(sc.plant, sc.control, sc.sim.control_period);
  ctrl.reset(states[0]);
  replay(state, states.size(), [&] { ctrl.reset(states[0]); }, [&](std::size_t k) {
    auto out = ctrl.step(states[k], sps[k]);
    benchmark::DoNotOptimize(out);
  });
}
BENCHMARK(BM_TrackingControllerStepFeedforward);

/// PairController<double>::step (eq 8-12, the tuned Table 2 gains, tau = 0.15 s) on the lambda and lambda_ref
/// follower 1 of the tuned Simulation 2 went through.
void BM_PairControllerStep(benchmark::State& state) {
  const auto sc = tuned_formation();
  if (!usable(state, sc)) return;
  const auto& rec = sim2_record();
  const long n = rec.rows;
  std::vector<qf::Vector4<double>> lam(static_cast<std::size_t>(n)), ref(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k) {
    lam[static_cast<std::size_t>(k)] = rec.lambda.row(k).segment(4, 4).transpose();
    ref[static_cast<std::size_t>(k)] = rec.lambda_ref.row(k).segment(4, 4).transpose();
  }
  qf::PairController<double> pair;
  pair.configure(sc.formation, sc.sim.control_period, sc.vehicles[1].delay);
  pair.reset(lam[0]);
  replay(state, lam.size(), [&] { pair.reset(lam[0]); }, [&](std::size_t k) {
    auto cmd = pair.step(lam[k], ref[k]);
    benchmark::DoNotOptimize(cmd);
  });
}
BENCHMARK(BM_PairControllerStep);

/// One classical RK4 sub-step of the plant (eq 5, 6) over 0.01 s with the gusts, from the states and rotor
/// speeds of Simulation 1.
void BM_PlantIntegrate(benchmark::State& state) {
  const qf::TrackingScenario<double> sc;
  const auto& rec = sim1_record();
  const auto states = states_of(rec.state, rec.rows);
  std::vector<qf::RotorSpeeds<double>> w(states.size());
  for (std::size_t k = 0; k < w.size(); ++k) w[k] = rec.rotor_speed.row(static_cast<long>(k)).transpose();
  const qf::Quadrotor<double> plant(sc.plant);
  replay(state, states.size(), [] {}, [&](std::size_t k) {
    qf::State12<double> s = states[k];
    plant.integrate(s, w[k], double(k) * kH, kH, 1, sc.disturbance);
    benchmark::DoNotOptimize(s);
  });
}
BENCHMARK(BM_PlantIntegrate);

/// The closed loop of one vehicle for one control period: controller step + plant integrate (1 RK4 sub-step,
/// gusts), Simulation 1 with Table 1 gains, without recording. Restarts from rest after each 30 s run.
void BM_ClosedLoopPerVehicle(benchmark::State& state) {
  const qf::TrackingScenario<double> sc;
  if (!usable(state, sc)) return;
  const qf::Quadrotor<double> plant(sc.plant);
  qf::TrackingController<double> ctrl;
  ctrl.configure(sc.plant, sc.control, sc.sim.control_period);
  const qf::State12<double> s0 = sc.initial.state();
  qf::State12<double> s = s0;
  ctrl.reset(s);
  qf::TrackingSetpoint<double> sp;
  sp.position = sc.reference.position;
  sp.yaw = qf::deg_to_rad(sc.reference.psi_deg);
  const auto restart = [&] {
    s = s0;
    ctrl.reset(s);
  };
  replay(state, static_cast<std::size_t>(sc.sim.steps()), restart, [&](std::size_t k) {
    const auto out = ctrl.step(s, sp);
    plant.integrate(s, out.rotor_speed, double(k) * kH, kH, 1, sc.disturbance);
    benchmark::DoNotOptimize(s);
  });
  if (!s.allFinite()) state.SkipWithError("the closed loop diverged");
}
BENCHMARK(BM_ClosedLoopPerVehicle);

/// The closed loop of a tracking scenario's vehicle through the library's Vehicle (the block both simulations
/// fly): sense, control, fly. One RK4 sub-step per period; restarts from rest after each 30 s.
void closed_loop_through_vehicle(benchmark::State& state, const qf::TrackingScenario<double>& sc) {
  if (!usable(state, sc)) return;
  qf::Vehicle<double> v;
  v.configure(sc.plant, sc.control, sc.sim.control_period, sc.world(), sc.sim.seed, 0);
  const qf::State12<double> s0 = sc.initial.state();
  v.reset(s0);
  qf::TrackingSetpoint<double> sp;
  sp.position = sc.reference.position;
  sp.yaw = qf::deg_to_rad(sc.reference.psi_deg);
  replay(state, static_cast<std::size_t>(sc.sim.steps()), [&] { v.reset(s0); }, [&](std::size_t k) {
    v.sense();
    const auto out = v.control(sp);
    v.fly(out.rotor_speed, double(k) * kH, kH, 1);
    benchmark::DoNotOptimize(v.state());
  });
  if (!v.state().allFinite()) state.SkipWithError("the closed loop diverged");
}

/// The closed loop with the whole truth world on (issue 13, item 4; truth_world.hpp).
void BM_ClosedLoopPerVehicleTruthWorld(benchmark::State& state) {
  closed_loop_through_vehicle(state, quadform_bench::truth_world_scenario());
}
BENCHMARK(BM_ClosedLoopPerVehicleTruthWorld);

/// BM_TruthWorldLadder/effects:N: the same closed loop with the truth world's first N effects on
/// (quadform_bench::with_truth_effects: 0 the ideal world through Vehicle, then rigid body and spread, motor
/// lag, drag in a mean wind, turbulence, sensors; N = 5 is BM_ClosedLoopPerVehicleTruthWorld): where its time
/// goes, one effect at a time, in one run.
void BM_TruthWorldLadder(benchmark::State& state) {
  closed_loop_through_vehicle(
      state, quadform_bench::with_truth_effects(qf::TrackingScenario<double>{}, static_cast<int>(state.range(0))));
}
BENCHMARK(BM_TruthWorldLadder)->ArgName("effects")->DenseRange(0, quadform_bench::kTruthEffects);

// ---------------------------------------------------------------------------------------------------------
// Whole runs

using quadform_bench::run_counters;

/// Simulation 1: simulate_tracking on the default TrackingScenario<double> (the paper's: 30 s, 3000 steps),
/// recording included.
void BM_Simulation1(benchmark::State& state) {
  const qf::TrackingScenario<double> sc;
  if (!usable(state, sc)) return;
  bool diverged = false;
  for (auto _ : state) {
    auto rec = qf::simulate_tracking(sc);
    benchmark::DoNotOptimize(rec.state.data());
    benchmark::ClobberMemory();
    diverged = rec.diverged;
  }
  if (diverged) state.SkipWithError("Simulation 1 diverged");
  run_counters(state, double(sc.sim.steps()), "per_step");
}
BENCHMARK(BM_Simulation1)->Unit(benchmark::kMillisecond);

/// Simulation 2 with the tuned gains (3 vehicles, 50 s, 5000 steps), recording included.
void BM_Simulation2Tuned(benchmark::State& state) {
  const auto sc = tuned_formation();
  if (!usable(state, sc)) return;
  bool diverged = false;
  for (auto _ : state) {
    auto rec = qf::simulate_formation(sc);
    benchmark::DoNotOptimize(rec.state.data());
    benchmark::ClobberMemory();
    diverged = rec.diverged;
  }
  if (diverged) state.SkipWithError("Simulation 2 (tuned) diverged");
  run_counters(state, double(sc.sim.steps()) * double(sc.vehicles.size()), "per_vehicle_step");
}
BENCHMARK(BM_Simulation2Tuned)->Unit(benchmark::kMillisecond);

/// A leader and 100 followers, tuned gains, 50 s (5000 steps), recording included.
void BM_Formation100Followers(benchmark::State& state) {
  const auto sc = big_formation(static_cast<int>(state.range(0)), 50.0);
  if (!usable(state, sc)) return;
  bool diverged = false;
  for (auto _ : state) {
    auto rec = qf::simulate_formation(sc);
    benchmark::DoNotOptimize(rec.state.data());
    benchmark::ClobberMemory();
    diverged = rec.diverged;
  }
  if (diverged) state.SkipWithError("the 100-follower formation diverged");
  run_counters(state, double(sc.sim.steps()) * double(sc.vehicles.size()), "per_vehicle_step");
}
BENCHMARK(BM_Formation100Followers)->ArgName("followers")->Arg(100)->Unit(benchmark::kMillisecond);

/// Swarm scale (issue 13): lanes_bench.hpp's formation_swarm, one by one (`block`: 1 steps the formation step
/// by step, the same record; `truth`: 1 puts the whole truth world of truth_world.hpp on every vehicle).
void BM_Swarm(benchmark::State& state) {
  quadform_bench::formation_swarm(state, static_cast<std::size_t>(state.range(0)),
                                  static_cast<unsigned>(state.range(1)), state.range(2), state.range(3) != 0, 1);
}
BENCHMARK(BM_Swarm)
    ->ArgNames({"vehicles", "threads", "block", "truth"})
    ->ArgsProduct({{10, 100, 1000, 10000}, {1, 2}, {1, qf::kFormationBlockSteps}, {0}})
    ->ArgsProduct({{10, 100, 1000, 10000}, {1, 2}, {qf::kFormationBlockSteps}, {1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// The same swarm (ideal world, blocks of 64) with its vehicles in SIMD lanes (sim.lanes: VehicleGroup of 2, 4
/// or 8, the build's flags; quadform_bench_lanes_avx2 times it with AVX2).
void BM_SwarmInLanes(benchmark::State& state) { quadform_bench::formation_in_lanes(state); }
BENCHMARK(BM_SwarmInLanes)
    ->ArgNames({"vehicles", "threads", "lanes"})
    ->ArgsProduct({{10000}, {1, 2}, {2, 4, 8}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// Vehicles in SIMD lanes (issue 13, item 5; lanes_bench.hpp): 10,000 vehicles of Simulation 1's family on one
/// core, scalar (lanes 1) and in TrackingLanes of 2, 4 and 8 with the build's flags (SSE2: 2 doubles an
/// instruction). quadform_bench_lanes_avx2 times the same with AVX2.
void BM_SwarmLanes(benchmark::State& state) { quadform_bench::swarm_lanes(state); }
BENCHMARK(BM_SwarmLanes)
    ->ArgNames({"vehicles", "lanes"})
    ->ArgsProduct({{10000}, {1, 2, 4, 8}})
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------------------------------------
// The machine's limits (issue 13, item 5): the core's double-precision peak, with the bench's own flags and
// with AVX2+FMA, and the memory bandwidth (STREAM triad), for the roofline of one vehicle-step
// (scripts/flops.sh counts its floating-point work).

constexpr int kPeakChains = 28;     // independent multiply-add chains of doubles (14 SSE2 registers)
constexpr long kPeakRounds = 4096;  // rounds of all the chains per benchmark iteration

/// kPeakChains independent chains acc = acc * a + b, `rounds` times. The bench's flags (SSE2, no -march):
/// GCC unrolls the chains and packs them into 14 xmm registers, 14 mulpd + 14 addpd per round, no load or
/// store in the loop (objdump -d). A multiply (3 cycles) then an add (3 cycles) per chain: 12 packed chains
/// keep 2 multipliers and 2 adders busy, 14 give some slack.
double peak_build_kernel(double a, double b, long rounds) {
  double acc[kPeakChains];
  for (int j = 0; j < kPeakChains; ++j) acc[j] = 1.0 + 1e-3 * double(j);
  for (long r = 0; r < rounds; ++r) {
    for (int j = 0; j < kPeakChains; ++j) acc[j] = acc[j] * a + b;
  }
  double sum = 0.0;
  for (int j = 0; j < kPeakChains; ++j) sum += acc[j];
  return sum;
}

/// The double-precision peak of the build's own code: 2 FLOPs (a multiply and an add) per chain and round.
void BM_PeakFlopsBuild(benchmark::State& state) {
  double a = 0.999999, b = 1e-6;  // acc stays near 1: no overflow, no subnormals
  for (auto _ : state) {
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(b);
    double sum = peak_build_kernel(a, b, kPeakRounds);
    benchmark::DoNotOptimize(sum);
  }
  state.counters["flops"] =
      benchmark::Counter(2.0 * kPeakChains * double(kPeakRounds), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PeakFlopsBuild);

#ifdef QUADFORM_BENCH_AVX2_FMA
constexpr int kFmaChains = 12;  // independent chains of 4 doubles (12 ymm registers)

/// 12 independent chains of FMAs on 4 doubles: FMA latency 4 cycles, 2 per cycle on current cores,
/// so 8 chains saturate, 12 give slack; a, b and the 12 accumulators fit the 16 ymm registers (objdump -d:
/// 12 vfmadd132pd per round, no load or store in the loop).
__attribute__((target("avx2,fma"))) double peak_avx2_fma_kernel(double a, double b, long rounds) {
  const __m256d va = _mm256_set1_pd(a), vb = _mm256_set1_pd(b);
  __m256d acc[kFmaChains];
  for (int j = 0; j < kFmaChains; ++j) acc[j] = _mm256_set1_pd(1.0 + 1e-3 * double(j));
  for (long r = 0; r < rounds; ++r) {
    for (int j = 0; j < kFmaChains; ++j) acc[j] = _mm256_fmadd_pd(acc[j], va, vb);
  }
  __m256d sum = acc[0];
  for (int j = 1; j < kFmaChains; ++j) sum = _mm256_add_pd(sum, acc[j]);
  alignas(32) double lanes[4];
  _mm256_store_pd(lanes, sum);
  return lanes[0] + lanes[1] + lanes[2] + lanes[3];
}
#endif

/// The core's real double-precision peak: AVX2 fused multiply-adds (an FMA counted as 2 FLOPs), chosen at
/// run time; skipped where the CPU (or the compiler) has no AVX2+FMA.
void BM_PeakFlopsAvx2Fma(benchmark::State& state) {
#ifdef QUADFORM_BENCH_AVX2_FMA
  if (!(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))) {
    state.SkipWithError("this CPU has no AVX2+FMA");
    return;
  }
  double a = 0.999999, b = 1e-6;
  for (auto _ : state) {
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(b);
    double sum = peak_avx2_fma_kernel(a, b, kPeakRounds);
    benchmark::DoNotOptimize(sum);
  }
  state.counters["flops"] = benchmark::Counter(2.0 * 4.0 * kFmaChains * double(kPeakRounds),
                                               benchmark::Counter::kIsIterationInvariantRate);
#else
  state.SkipWithError("built without x86-64 AVX2+FMA intrinsics");
#endif
}
BENCHMARK(BM_PeakFlopsAvx2Fma);

/// STREAM triad a[i] = b[i] + s c[i] over 3 arrays of 2^23 doubles (64 MB each, 192 MB in all: 6x the 32 MB L3).
/// `bytes_per_second` counts 24 bytes per element, STREAM's convention (read b, c; write a); with ordinary
/// stores the cache also reads a before writing it (write-allocate), so the bus moves 32: 4/3 of the counter.
void BM_StreamTriad(benchmark::State& state) {
  constexpr std::size_t n = std::size_t(1) << 23;
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);  // every page touched before the timing
  double s = 3.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s);
    double* pa = a.data();
    const double* pb = b.data();
    const double* pc = c.data();
    for (std::size_t i = 0; i < n; ++i) pa[i] = pb[i] + s * pc[i];
    benchmark::DoNotOptimize(pa);
    benchmark::ClobberMemory();
  }
  state.counters["bytes_per_second"] =
      benchmark::Counter(24.0 * double(n), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_StreamTriad)->Unit(benchmark::kMillisecond);

}  // namespace
