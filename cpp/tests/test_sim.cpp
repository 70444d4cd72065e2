// Simulation 1 of the paper, closed loop in C++.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "quadform/sim/batch.hpp"
#include "quadform/sim/tracking_metrics.hpp"
#include "quadform/sim/tracking_sim.hpp"
#include "testing.hpp"

namespace qf = quadform;

namespace {
// Peak-to-peak of column `col` minus `ref` over t >= t0.
double p2p(const qf::TrackingRecord<double>& r, int col, double t0) {
  double lo = INFINITY, hi = -INFINITY;
  for (long k = 0; k < r.rows; ++k) {
    if (r.t(k) < t0) continue;
    lo = std::min(lo, r.state(k, col));
    hi = std::max(hi, r.state(k, col));
  }
  return hi - lo;
}
}  // namespace

TEST(Simulation1, PaperPresetWithEsoRejectsTheGusts) {
  qf::TrackingScenario<double> sc;  // defaults are the paper's Simulation 1
  ASSERT_FALSE(sc.validate());
  const auto with = qf::simulate_tracking(sc);
  sc.control.eso = false;
  const auto without = qf::simulate_tracking(sc);
  ASSERT_FALSE(with.diverged);
  ASSERT_FALSE(without.diverged);
  EXPECT_EQ(with.rows, 3001);
  for (int col : {qf::kX, qf::kY}) {
    EXPECT_LE(p2p(with, col, 15.0), 0.04) << col;
    EXPECT_GE(p2p(without, col, 15.0), 2.5 * p2p(with, col, 15.0)) << col;
  }
  // The yaw channel sees no gust.
  EXPECT_LT(p2p(with, qf::kPsi, 15.0), 1e-4);
  EXPECT_NEAR(with.state(with.rows - 1, qf::kPsi), qf::deg_to_rad(10.0), 1e-3);
}

TEST(Simulation1, RecordsInTimeOrderAndStopsOnDivergence) {
  qf::TrackingScenario<double> sc;
  sc.sim.duration = 1.0;
  auto rec = qf::simulate_tracking(sc);
  EXPECT_EQ(rec.rows, 101);
  EXPECT_DOUBLE_EQ(rec.t(100), 1.0);
  // Rolling at 30 rad/s with barely more thrust than the weight (a valid vehicle: the engine requires it):
  // the torque left stops the roll only after it has tipped over.
  sc.initial.rates << 30.0, 0.0, 0.0;
  sc.plant.rotor_speed_max = 212.0;  // hover 211.2 rad/s
  ASSERT_FALSE(sc.validate());
  rec = qf::simulate_tracking(sc);
  EXPECT_TRUE(rec.diverged);
  EXPECT_EQ(rec.rows, rec.t.size());
  EXPECT_LT(rec.rows, 101);
  EXPECT_NEAR(rec.diverged_at, rec.t(rec.rows - 1), 1e-12);
  EXPECT_GT(std::abs(rec.state(rec.rows - 1, qf::kPhi)), qf::deg_to_rad(80.0));
}

TEST(Simulation1, ScenarioRefusesBadFieldsByPath) {
  qf::TrackingScenario<double> sc;
  sc.sim.control_period = 0.0;
  ASSERT_TRUE(sc.validate());
  EXPECT_EQ(sc.validate()->field, "sim.control_period");
  sc = qf::TrackingScenario<double>{};
  sc.plant.mass = -1.0;
  EXPECT_EQ(sc.validate()->field, "plant.mass");
  sc = qf::TrackingScenario<double>{};
  sc.disturbance.gust_frequency = -1.0;
  EXPECT_EQ(sc.validate()->field, "disturbance.gust_frequency");
  sc = qf::TrackingScenario<double>{};
  sc.reference.psi_deg = NAN;
  EXPECT_EQ(sc.validate()->field, "reference.psi_deg");
  sc = qf::TrackingScenario<double>{};
  sc.sim.plant_substeps = 0;
  EXPECT_EQ(sc.validate()->field, "sim.plant_substeps");
}

// The metric definitions on a record made by hand: x sits at 0 until t = 2 s, then at the 1 m setpoint (in
// the 2 % band from t = 2 s on); after 15 s it oscillates +-0.01 m; yaw has no step (no settling time).
TEST(TrackingMetrics, DefinitionsOnAKnownRecord) {
  qf::TrackingRecord<double> rec;
  const long n = 2001;  // 20 s at 0.01 s
  rec.allocate(n);
  rec.rows = n;
  rec.state.setZero();
  rec.reference.setZero();
  rec.control.setConstant(9.81);
  rec.rotor_speed.setConstant(211.0);
  for (long k = 0; k < n; ++k) {
    const double t = 0.01 * double(k);
    rec.t(k) = t;
    rec.reference(k, qf::kX) = 1.0;
    rec.state(k, qf::kX) = k < 200 ? 0.0 : 1.0 + (t >= 15.0 ? 0.01 * (k % 2 ? 1.0 : -1.0) : 0.0);
  }
  rec.rotor_speed(5, 2) = 350.0;
  rec.state(7, qf::kPhi) = qf::deg_to_rad(3.0);
  const auto m = qf::tracking_metrics(rec, 0.0, 350.0);
  EXPECT_NEAR(m.axes[0].settling_time_2pct, 2.0, 1e-12);
  EXPECT_NEAR(m.axes[0].p2p_ss, 0.02, 1e-12);
  EXPECT_NEAR(m.axes[0].max_abs_ss, 0.01, 1e-12);
  EXPECT_GT(m.axes[0].rms, 0.0);
  EXPECT_TRUE(std::isnan(m.axes[3].settling_time_2pct));
  EXPECT_EQ(m.axes[3].p2p_ss, 0.0);
  EXPECT_EQ(m.rotor_limit_hits, 1);
  EXPECT_NEAR(m.max_tilt_deg, 3.0, 1e-9);
  EXPECT_EQ(m.thrust_min, 9.81);
}

TEST(Batch, ParallelForWithTakesEachIndexOnceAndMakesOneLocalPerThread) {
  std::vector<int> taken(1000, 0);
  std::atomic<int> locals{0};
  qf::parallel_for_with(
      taken.size(), 2, [&] { return ++locals; }, [&](int, std::size_t i) { ++taken[i]; });
  EXPECT_EQ(std::count(taken.begin(), taken.end(), 1), 1000);
  EXPECT_EQ(locals.load(), 2);
  qf::parallel_for(taken.size(), 0, [&](std::size_t i) { --taken[i]; });  // 0: all hardware threads
  EXPECT_EQ(std::count(taken.begin(), taken.end(), 0), 1000);
}

TEST(Batch, SummariesFromReusedBuffersEqualThoseOfSeparateRuns) {
  // Runs of different lengths in an order that makes a thread's buffer grow and then hold more rows than the
  // next run fills; one run diverges (its record ends early). Each summary must equal that of its own run.
  std::vector<qf::TrackingScenario<double>> scs(6);
  const double durations[6] = {5.0, 20.0, 8.0, 30.0, 16.0, 20.0};
  for (int i = 0; i < 6; ++i) {
    scs[i].sim.duration = durations[i];
    scs[i].plant.mass = 0.95 + 0.02 * i;
  }
  scs[5].initial.rates << 300.0, 0.0, 0.0;  // spun up far beyond what the loop can hold: diverges
  for (const auto& sc : scs) ASSERT_FALSE(sc.validate());
  const auto summaries = quadform_testing::BatchSummariesAgainstSeparateRuns(scs, [](const auto& got, const auto& want) {
    EXPECT_EQ(got.rows, want.rows);
    EXPECT_EQ(got.diverged, want.diverged);
    EXPECT_EQ(got.saturated_steps, want.saturated_steps);
    EXPECT_EQ(got.metrics.max_tilt_deg, want.metrics.max_tilt_deg);
    EXPECT_EQ(got.metrics.rotor_limit_hits, want.metrics.rotor_limit_hits);
    for (int a = 0; a < 4; ++a) {
      const auto &g = got.metrics.axes[a], &w = want.metrics.axes[a];
      EXPECT_TRUE(quadform_testing::SameOrBothNan({{g.p2p_ss, w.p2p_ss}, {g.rms, w.rms},
                                                   {g.settling_time_2pct, w.settling_time_2pct},
                                                   {g.max_abs_ss, w.max_abs_ss}}))
          << "axis " << a;
    }
  });
  EXPECT_TRUE(summaries[5].diverged);
  EXPECT_TRUE(std::isnan(summaries[0].metrics.axes[0].p2p_ss));  // 5 s: no steady-state window
  // With their records: each the record of the run on its own, the diverged one trimmed.
  const auto records = qf::simulate_batch(scs, 2);
  ASSERT_EQ(records.size(), scs.size());
  for (std::size_t i = 0; i < scs.size(); ++i) {
    const auto alone = qf::simulate_tracking(scs[i]);
    EXPECT_EQ(records[i].rows, alone.rows) << i;
    EXPECT_TRUE(records[i].state == alone.state) << i;
  }
  EXPECT_EQ(records[5].state.rows(), records[5].rows);
}
