// After set-up, no step function and no simulation loop touches the heap: Eigen's run-time check is on
// (EIGEN_RUNTIME_NO_MALLOC with set_is_malloc_allowed(false)) and a global operator new counts every
// allocation of the process.
#define EIGEN_RUNTIME_NO_MALLOC
#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>

#include <gtest/gtest.h>

#include "quadform/quadform.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

// The replacements pair malloc with free on purpose; GCC cannot see that the pair is consistent.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  if (g_counting.load()) ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace qf = quadform;

namespace {
/// Runs `f` with heap allocation forbidden and returns how many allocations it made anyway.
template <typename F>
long allocations_during(F&& f) {
  g_allocations = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  g_counting = true;
  f();
  g_counting = false;
  Eigen::internal::set_is_malloc_allowed(true);
  return g_allocations.load();
}

/// The loop of a valid formation scenario, set up (which allocates), then run with allocation forbidden.
void expect_formation_run_allocates_nothing(const qf::FormationScenario<double>& fsc, unsigned threads = 1) {
  ASSERT_FALSE(fsc.validate());
  qf::FormationSimulation<double> fsim(fsc, threads);
  qf::FormationRecord<double> frec;
  frec.resize(fsim.rows_needed(), fsim.vehicles());
  EXPECT_EQ(allocations_during([&] { fsim.run(frec); }), 0);
  EXPECT_GT(frec.rows, 0);
}
}  // namespace

TEST(NoAllocation, EveryStepFunction) {
  qf::TrackingControllerd ctrl;
  qf::PairController<double> pair;
  qf::FormationParams<double> fp;
  pair.configure(fp, 0.01, 0.15);
  const qf::Quadrotord quad(qf::QuadrotorParamsd{});
  qf::Link<double> link;
  qf::LinkParams<double> faults;
  faults.loss_probability = 0.3;
  faults.loss_burst_length = 4.0;
  faults.jitter_max = 0.2;
  link.configure(0.15, 0.01, faults, 7);
  qf::TrackingDifferentiatord td;
  qf::Eso2d eso2;
  qf::Eso3d eso3;
  qf::State12<double> s = qf::State12<double>::Zero();
  ctrl.reset(s);
  const qf::GustParams<double> gust;
  volatile double sink = 0.0;
  const long n = allocations_during([&] {
    for (long k = 0; k < 2000; ++k) {
      qf::TrackingSetpoint<double> sp;
      sp.position << 1.0, 2.0, 3.0;
      sp.feedforward = (k % 2) == 0;
      const auto out = ctrl.step(s, sp);
      quad.integrate(s, out.rotor_speed, 0.01 * double(k), 0.01, 2, gust);
      pair.step(qf::Vector4<double>(0.1, 0.2, 0.3, 0.0), qf::Vector4<double>::Zero());
      qf::ReferencePacket<double> p, got;
      p.stamp = 0.01 * double(k);
      link.send(p, k);
      link.receive(k, got);
      td.step(1.0);
      eso2.step(0.5, 0.1);
      eso3.step(0.5, 0.1);
      sink = out.rotor_speed(0) + got.stamp + qf::fal(0.3, 0.5, 0.5) + qf::fhan(0.1, 0.2, 1.0, 0.05);
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

// The lanes' step and plant, healthy and with a lane that steps on stand-ins (a NaN measurement), allocate
// nothing either.
TEST(NoAllocation, TrackingLanesStepAndPlant) {
  using L = qf::Lanes<4>;
  qf::TrackingLanes<4> lanes;
  const qf::Quadrotord quad(qf::QuadrotorParamsd{});
  qf::State12<L> s = qf::State12<L>::Zero();
  lanes.reset(s);
  const qf::GustParams<double> gust;
  qf::TrackingSetpoint<L> sp;
  sp.position(0) = L(1.0);
  volatile double sink = 0.0;
  const long n = allocations_during([&] {
    for (long k = 0; k < 500; ++k) {
      qf::State12<L> measured = s;
      if (k % 7 == 0) measured(qf::kZ)[2] = std::numeric_limits<double>::quiet_NaN();
      const auto out = lanes.step(measured, sp);
      quad.integrate(s, out.rotor_speed, 0.01 * double(k), 0.01, 1, gust);
      sink = out.rotor_speed(0)[1];
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(NoAllocation, SimulationLoops) {
  qf::TrackingScenario<double> tsc;
  qf::TrackingSimulation<double> tsim(tsc);
  qf::TrackingRecord<double> trec;
  trec.allocate(tsim.rows_needed());
  EXPECT_EQ(allocations_during([&] { tsim.run(trec); }), 0);
  EXPECT_EQ(trec.rows, tsim.rows_needed());

  qf::FormationScenario<double> fsc;  // with every optional path: noise, faults, an outage, a failure
  fsc.formation.beta_1.setConstant(30.0);
  fsc.formation.k.setConstant(0.7);
  fsc.formation.reference_leash = 1.0;
  fsc.formation.predictor = "smith";  // its store of commands in flight is sized at configure
  fsc.formation.leader_feedforward = "reference";
  fsc.formation.acceleration_feedforward = "rate";
  fsc.leader.yaw = "along_path";
  fsc.noise.position_std = 0.01;
  fsc.link.loss_probability = 0.3;
  fsc.link.loss_burst_length = 3.0;
  fsc.link.jitter_max = 0.3;
  fsc.events.link_outages = {{3.0, 10.0, 12.0}};
  fsc.events.leader_failure_at = 20.0;
  fsc.sim.duration = 25.0;
  expect_formation_run_allocates_nothing(fsc);

  // A swarm on two threads: the fork-join team, the grid search of the separation (more than 32 vehicles).
  qf::FormationScenario<double> swarm = qf::grid_formation(fsc, 60);
  swarm.events = {};
  swarm.sim.duration = 2.0;
  expect_formation_run_allocates_nothing(swarm, 2);
  // The same in lanes (sim.lanes = 4; 61 vehicles, the last group part-filled), and the first formation with
  // its leader failure and outage in lanes of 2.
  swarm.sim.lanes = 4;
  expect_formation_run_allocates_nothing(swarm, 2);
  fsc.sim.lanes = 2;
  expect_formation_run_allocates_nothing(fsc);
}

namespace {
/// Every effect of the truth world on at once (docs/algorithm.md section 6).
template <typename Scenario>
void all_truth_effects(Scenario& sc, const char* dynamics) {
  sc.truth.mass_scale = 1.2;
  sc.truth.inertia_scale << 1.3, 1.3, 1.2;
  sc.truth.spread = 0.1;
  sc.truth.motor_time_constant = 0.02;
  sc.truth.drag << 0.1, 0.1, 0.2;
  sc.truth.dynamics = dynamics;
  sc.wind.model = "dryden";
  sc.wind.mean << 2.0, 1.0, 0.0;
  sc.wind.turbulence = 1.0;
  sc.sensors.position_std = 0.01;
  sc.sensors.velocity_std = 0.02;
  sc.sensors.attitude_std_deg = 0.2;
  sc.sensors.rate_std_deg = 0.5;
  sc.disturbance.independent = true;
  sc.sim.seed = 11;
}
}  // namespace

TEST(NoAllocation, SimulationLoopsWithTheTruthWorld) {
  for (const char* dynamics : {"paper", "rigid_body"}) {
    SCOPED_TRACE(dynamics);
    qf::TrackingScenario<double> tsc;
    all_truth_effects(tsc, dynamics);
    ASSERT_FALSE(tsc.validate());
    qf::TrackingSimulation<double> tsim(tsc);
    qf::TrackingRecord<double> trec;
    trec.allocate(tsim.rows_needed());
    EXPECT_EQ(allocations_during([&] { tsim.run(trec); }), 0);
    EXPECT_EQ(trec.rows, tsim.rows_needed());

    qf::FormationScenario<double> fsc;
    all_truth_effects(fsc, dynamics);
    fsc.formation.beta_1.setConstant(30.0);
    fsc.formation.k.setConstant(0.7);
    fsc.events.leader_failure_at = 5.0;
    fsc.sim.duration = 10.0;
    expect_formation_run_allocates_nothing(fsc);
  }
}
