// Swarm scale (issue 13): the expected-O(N) closest-pair search against the quadratic one, the fork-join
// team, one run on several threads bitwise equal to one thread, and the bounds on the vehicle count.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "quadform/detail/fork_join.hpp"
#include "quadform/sim/batch.hpp"
#include "quadform/sim/formation_metrics.hpp"
#include "quadform/sim/separation.hpp"
#include "quadform/sim/swarm.hpp"

namespace qf = quadform;

namespace {
using Points = std::vector<qf::Vector3<double>>;

double grid_answer(qf::ClosestPair<double>& cp, const Points& p) {
  return cp.min_distance(p.size(), [&](std::size_t i) { return p[i]; });
}
double quadratic_answer(const Points& p) {
  return qf::ClosestPair<double>::brute_force(p.size(), [&](std::size_t i) { return p[i]; });
}
}  // namespace

TEST(ClosestPair, EqualsTheQuadraticSearchOnHostileLayouts) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  qf::ClosestPair<double> cp;
  cp.reserve(3000);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (int trial = 0; trial < 60; ++trial) {
    const std::size_t n = 33 + std::size_t(trial) * 47 % 2900;
    Points p(n);
    const int layout = trial % 6;
    for (std::size_t i = 0; i < n; ++i) {
      switch (layout) {
        case 0: p[i] = 100.0 * qf::Vector3<double>(u(rng), u(rng), u(rng)); break;            // a cube
        case 1: p[i] = {4.0 * double(i % 50) + 0.01 * u(rng), 4.0 * double(i / 50), 0.0}; break;  // a plane grid
        case 2: p[i] = {1e4 * u(rng), 0.0, 0.0}; break;                                       // a line
        case 3: p[i] = (i < n / 2 ? 1e-6 : 1e3) * qf::Vector3<double>(u(rng), u(rng), u(rng)); break;  // clusters
        case 4: p[i] = 5.0 * qf::Vector3<double>(u(rng), u(rng), u(rng)) + qf::Vector3<double>(1e6, -2e6, 3e5); break;
        default: p[i] = qf::Vector3<double>(double(i % 7), 0.0, 0.0); break;  // duplicates: the answer is 0
      }
    }
    if (trial % 4 == 1) {  // some points not finite: ignored by both searches
      p[0] = {nan, 0.0, 0.0};
      p[n / 3] = {inf, 1.0, 2.0};
    }
    const double expected = quadratic_answer(p);
    EXPECT_EQ(grid_answer(cp, p), expected) << "trial " << trial << ", layout " << layout << ", n " << n;
    // Again from the answer just given (the hint), and after the points spread out or close in tenfold.
    EXPECT_EQ(grid_answer(cp, p), expected) << "trial " << trial << " (hinted)";
    for (double scale : {10.0, 0.1}) {
      Points q = p;
      for (auto& x : q) x *= scale;
      EXPECT_EQ(grid_answer(cp, q), quadratic_answer(q)) << "trial " << trial << ", scaled by " << scale;
      cp.reset();
    }
  }
}

TEST(ClosestPair, FewerThanTwoFinitePointsIsInfinite) {
  qf::ClosestPair<double> cp;
  cp.reserve(100);
  Points p(40, qf::Vector3<double>::Constant(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_TRUE(std::isinf(grid_answer(cp, p)));
  p[3] = qf::Vector3<double>(1.0, 2.0, 3.0);
  EXPECT_TRUE(std::isinf(grid_answer(cp, p)));
  p[9] = qf::Vector3<double>(1.0, 2.0, 5.0);
  EXPECT_EQ(grid_answer(cp, p), 2.0);
}

TEST(ForkJoin, EveryIndexOnceOnAnyTeam) {
  for (unsigned threads : {1u, 2u, 3u, 5u}) {
    qf::detail::ForkJoin team(threads);
    for (std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(2), std::size_t(7), std::size_t(1000)}) {
      for (int rep = 0; rep < 200; ++rep) {
        std::vector<int> hits(n, 0);
        std::atomic<unsigned> chunks{0};
        auto fn = [&](unsigned c, std::size_t b, std::size_t e) noexcept {
          EXPECT_EQ(b, qf::detail::ForkJoin::chunk_begin(n, c, team.size()));
          for (std::size_t i = b; i < e; ++i) ++hits[i];
          chunks.fetch_add(1);
        };
        team.run(n, fn);
        for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(hits[i], 1) << "index " << i << ", threads " << threads;
        EXPECT_EQ(chunks.load(), n < 2 ? 1u : team.size());
      }
    }
  }
}

TEST(ForkJoin, SharedPiecesCoverEveryIndexOnceOnAnyTeam) {
  for (unsigned threads : {1u, 2u, 3u, 5u}) {
    qf::detail::ForkJoin team(threads);
    for (std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(2), std::size_t(7), std::size_t(1000)}) {
      for (std::size_t grain : {std::size_t(0), std::size_t(1), std::size_t(3), std::size_t(16), std::size_t(5000)}) {
        for (int rep = 0; rep < 50; ++rep) {
          std::vector<int> hits(n, 0);
          std::vector<std::size_t> per_thread(team.size(), 0);  // each thread writes only its own
          bool bad_piece = false;
          auto fn = [&](unsigned c, std::size_t b, std::size_t e) noexcept {
            const std::size_t g = grain < 1 ? 1 : grain;
            if (c >= team.size() || b % g != 0 || e <= b || e > n || (e - b != g && e != n)) bad_piece = true;
            for (std::size_t i = b; i < e; ++i) ++hits[i];
            if (c < team.size()) per_thread[c] += e - b;
          };
          team.run_shared(n, grain, fn);
          ASSERT_FALSE(bad_piece) << "threads " << threads << ", n " << n << ", grain " << grain;
          for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(hits[i], 1) << "index " << i << ", threads " << threads;
          std::size_t total = 0;
          for (std::size_t t : per_thread) total += t;
          EXPECT_EQ(total, n);
        }
      }
    }
  }
  qf::detail::ForkJoin two(2);
  EXPECT_EQ(two.grain_for(10, 64, 16), 1u);
  EXPECT_EQ(two.grain_for(1000, 64, 16), 7u);
  EXPECT_EQ(two.grain_for(10000, 64, 16), 16u);
}

namespace {
/// A formation with everything that draws random numbers or branches per vehicle: ground-station noise,
/// lossy jittery links, an outage, a leader failure, the truth world with wind and sensors.
qf::FormationScenario<double> busy_formation(std::size_t followers) {
  qf::FormationScenario<double> base;
  base.control.tilt_max_deg = 20;
  base.formation.beta_1.setConstant(30.0);
  base.formation.k.setConstant(0.7);
  base.formation.reference_leash = 1.0;
  base.formation.predictor = "smith";
  base.formation.leader_feedforward = "measured";
  auto sc = qf::grid_formation(base, followers, 3.0);
  sc.sim.duration = 4.0;
  sc.sim.seed = 11;
  sc.noise.position_std = 0.005;
  sc.link.loss_probability = 0.2;
  sc.link.jitter_max = 0.03;
  sc.events.leader_failure_at = 2.0;
  sc.events.link_outages = {{3.0, 0.5, 1.5}};
  sc.truth.spread = 0.1;
  sc.truth.motor_time_constant = 0.02;
  sc.truth.drag = qf::Vector3<double>::Constant(0.1);
  sc.wind.model = "dryden";
  sc.wind.mean = qf::Vector3<double>(2.0, 0.0, 0.0);
  sc.wind.turbulence = 0.5;
  sc.sensors.position_std = 0.002;
  return sc;
}

/// The whole record of `b` equals `a`'s: NaN where NaN, every other value bitwise; the run's outcome too.
::testing::AssertionResult SameRecord(const qf::FormationRecord<double>& a, const qf::FormationRecord<double>& b) {
  if (a.rows != b.rows) return ::testing::AssertionFailure() << "rows " << a.rows << " != " << b.rows;
  const auto same = [&](const auto& x, const auto& y) {
    const auto xs = x.topRows(a.rows).array(), ys = y.topRows(a.rows).array();
    return ((xs == ys) || (xs != xs && ys != ys)).all();
  };
  const std::pair<const char*, bool> checks[] = {
      {"t", same(a.t, b.t)},
      {"state", same(a.state, b.state)},
      {"measured", same(a.measured, b.measured)},
      {"reference", same(a.reference, b.reference)},
      {"control", same(a.control, b.control)},
      {"rotor_speed", same(a.rotor_speed, b.rotor_speed)},
      {"lambda", same(a.lambda, b.lambda)},
      {"lambda_ref", same(a.lambda_ref, b.lambda_ref)},
      {"separation", same(a.separation, b.separation)},
      {"leader", (a.leader.head(a.rows).array() == b.leader.head(a.rows).array()).all()},
      {"failsafe", (a.failsafe.topRows(a.rows).array() == b.failsafe.topRows(a.rows).array()).all()},
      {"diverged", a.diverged == b.diverged && (a.diverged_at == b.diverged_at || !a.diverged)},
      {"leaders", a.failed_leader == b.failed_leader && a.new_leader == b.new_leader},
      {"gate", a.gate_rejections == b.gate_rejections && a.gate_reinits == b.gate_reinits},
      {"cancelled", a.cancelled == b.cancelled}};
  for (const auto& [name, ok] : checks)
    if (!ok) return ::testing::AssertionFailure() << name << " differs";
  return ::testing::AssertionSuccess();
}

qf::FormationRecord<double> run_blocks(const qf::FormationScenario<double>& sc, unsigned threads, long blocks) {
  qf::FormationSimulation<double> sim(sc, threads, blocks);
  qf::FormationRecord<double> rec;
  sim.fit(rec);
  sim.run(rec);
  return rec;
}
}  // namespace

TEST(Swarm, OneRunOnSeveralThreadsIsBitwiseOneThread) {
  const auto sc = busy_formation(40);
  ASSERT_FALSE(sc.validate()) << sc.validate()->what();
  const auto one = qf::simulate_formation(sc, nullptr, 1);
  ASSERT_GT(one.rows, 100);
  EXPECT_GE(one.failed_leader, 0);
  for (unsigned threads : {2u, 3u, 8u}) EXPECT_TRUE(SameRecord(one, qf::simulate_formation(sc, nullptr, threads)));
}

// The blocks of steps (FormationSimulation::run): the record of any block length and thread count is that of
// the formation stepped step by step, one thread; with a leader failure inside a block's reach, record_every,
// a station off the vehicles' period or noisy (one-step blocks), and runs that diverge inside a block.
TEST(Swarm, BlocksOfStepsAreBitwiseStepByStep) {
  auto quiet = busy_formation(12);
  quiet.noise.position_std = 0;  // blocks are only taken without the station's noise
  quiet.events.leader_failure_at = 1.234;
  quiet.sim.record_every = 7;
  auto every_step = quiet;
  every_step.sim.record_every = 1;
  auto slower = quiet, faster = quiet;
  slower.formation.period = 0.02;
  faster.formation.period = 0.005;
  // Divergence: the paper's pair gains (its Simulation 2 diverges at 27.2 s, a follower first: the run is
  // done again), and a gust no vehicle can hold (the paper's gains, no leash): the leader diverges with the
  // others, at a step inside a block.
  qf::FormationScenario<double> paper;
  paper.sim.duration = 30;
  auto stormy = qf::grid_formation(qf::FormationScenario<double>{}, 12, 3.0);
  stormy.sim.duration = 4;
  stormy.disturbance.gust_x = stormy.disturbance.gust_y = 300.0;
  stormy.disturbance.gust_z = 600.0;
  const std::pair<const char*, qf::FormationScenario<double>> cases[] = {
      {"quiet", quiet}, {"every step", every_step}, {"noisy", busy_formation(12)}, {"slower station", slower},
      {"faster station", faster}, {"paper", paper}, {"stormy", stormy}};
  for (const auto& [name, sc] : cases) {
    ASSERT_FALSE(sc.validate()) << name << ": " << sc.validate()->what();
    const auto ref = run_blocks(sc, 1, 1);
    ASSERT_GT(ref.rows, 10) << name;
    for (unsigned threads : {1u, 2u})
      for (long blocks : {3L, 16L, 64L})
        EXPECT_TRUE(SameRecord(ref, run_blocks(sc, threads, blocks))) << name << ", " << threads << " threads, "
                                                                          << blocks << " steps a block";
  }
  EXPECT_TRUE(run_blocks(paper, 1, 16).diverged);
  EXPECT_TRUE(run_blocks(stormy, 1, 16).diverged);
  EXPECT_GE(run_blocks(quiet, 1, 16).failed_leader, 0);
}

TEST(Swarm, TwoThousandVehiclesSeparationAndMetricsPerRow) {
  auto sc = qf::grid_formation(busy_formation(1), 1999, 4.0);
  sc.sim.duration = 1.0;
  sc.sim.record_every = 10;
  ASSERT_FALSE(sc.validate()) << sc.validate()->what();
  const auto rec = qf::simulate_formation(sc, nullptr, 2);
  ASSERT_EQ(rec.rows, 11);
  for (long k = 0; k < rec.rows; ++k) {
    const auto row = rec.state.row(k);
    const double expected = qf::ClosestPair<double>::brute_force(
        sc.vehicles.size(), [&](std::size_t i) { return row.segment(long(12 * i), 3).transpose(); });
    EXPECT_EQ(rec.separation(k), expected) << "row " << k;
  }
  const auto m = qf::formation_metrics(rec, sc);
  EXPECT_EQ(m.pairs.size(), 1999u);
  for (std::size_t j = 0; j < m.pairs.size(); ++j) {  // ordered by follower, each with its own delay
    EXPECT_EQ(m.pairs[j].follower, int(j) + 2);
    EXPECT_EQ(m.pairs[j].tau, sc.vehicles[j + 1].delay);
    ASSERT_EQ(m.pairs[j].intervals.size(), 1u);
  }
}

TEST(Swarm, TheVehicleCountAndItsMemoryAreBounded) {
  qf::FormationScenario<double> base;
  auto sc = qf::grid_formation(base, 60000);
  sc.sim.duration = 0.1;
  auto v = sc.validate();  // 60,001 vehicles' run state is above the default 2048 MB
  ASSERT_TRUE(v);
  EXPECT_EQ(v->field, "vehicles");
  EXPECT_NE(v->message.find("run state needs"), std::string::npos) << v->message;
  EXPECT_NE(v->message.find("sim.record_budget_mb = 2048"), std::string::npos) << v->message;
  sc.sim.record_budget_mb = 1e4;
  v = sc.validate();
  EXPECT_FALSE(v) << v->what();
  sc.sim.duration = 10.0;  // 1001 rows of 60,001 vehicles: 25 GB of record
  v = sc.validate();
  ASSERT_TRUE(v);
  EXPECT_EQ(v->field, "sim.duration");
  EXPECT_NE(v->message.find("60001 vehicles"), std::string::npos) << v->message;
}

namespace {
/// busy_formation without what the lanes do not fly (motor lag, drag and so wind, a spread of plants): the
/// station's noise, lossy jittery links, an outage, a leader failure, noisy sensors, independent gusts.
qf::FormationScenario<double> lanes_formation(std::size_t followers) {
  auto sc = busy_formation(followers);
  sc.truth = qf::TruthParams<double>{};
  sc.wind = qf::WindParams<double>{};
  sc.disturbance.independent = true;
  return sc;
}

/// b's record against a's (the same run, its vehicles in lanes): the same rows, leaders, failsafes, gate
/// counts and outcome; every array within `tol` of a's, relative to the array's largest magnitude.
::testing::AssertionResult CloseRecord(const qf::FormationRecord<double>& a, const qf::FormationRecord<double>& b,
                                       double tol, double* worst = nullptr) {
  if (a.rows != b.rows) return ::testing::AssertionFailure() << "rows " << a.rows << " != " << b.rows;
  double largest = 0;
  const auto close = [&](const char* name, const auto& x, const auto& y) -> std::string {
    const auto xs = x.topRows(a.rows).array(), ys = y.topRows(a.rows).array();
    if (!((xs != xs) == (ys != ys)).all()) return std::string(name) + ": NaN in different places";
    const double scale = std::max(1.0, (xs == xs).select(xs.abs(), 0.0).maxCoeff());
    const double d = (xs == xs).select((xs - ys).abs(), 0.0).maxCoeff() / scale;
    largest = std::max(largest, d);
    return d <= tol ? std::string() : std::string(name) + " differs by " + std::to_string(d) + " (relative)";
  };
  const std::string diffs[] = {
      close("t", a.t, b.t),          close("state", a.state, b.state),
      close("measured", a.measured, b.measured),   close("reference", a.reference, b.reference),
      close("control", a.control, b.control),      close("rotor_speed", a.rotor_speed, b.rotor_speed),
      close("lambda", a.lambda, b.lambda),          close("lambda_ref", a.lambda_ref, b.lambda_ref),
      close("separation", a.separation, b.separation)};
  if (worst) *worst = largest;
  for (const auto& d : diffs)
    if (!d.empty()) return ::testing::AssertionFailure() << d;
  const std::pair<const char*, bool> checks[] = {
      {"leader", (a.leader.head(a.rows).array() == b.leader.head(a.rows).array()).all()},
      {"failsafe", (a.failsafe.topRows(a.rows).array() == b.failsafe.topRows(a.rows).array()).all()},
      {"diverged", a.diverged == b.diverged && (a.diverged_at == b.diverged_at || !a.diverged)},
      {"leaders", a.failed_leader == b.failed_leader && a.new_leader == b.new_leader},
      {"gate", a.gate_rejections == b.gate_rejections && a.gate_reinits == b.gate_reinits}};
  for (const auto& [name, ok] : checks)
    if (!ok) return ::testing::AssertionFailure() << name << " differs";
  return ::testing::AssertionSuccess();
}

qf::FormationScenario<double> with_lanes(qf::FormationScenario<double> sc, long long lanes) {
  sc.sim.lanes = lanes;
  return sc;
}
}  // namespace

// sim.lanes: the formation's vehicles in groups of 2, 4 and 8, against the run one by one: the same record to
// rounding, the same flags. Busy: 13 followers and the leader, everything per vehicle that the lanes fly, a
// leader failure (the new leader's group then steps first), outages. Turned: 12 followers (a last group of one
// at 4 lanes), every vehicle starting at 40 deg of yaw, a failsafe after 0.1 s of silence, three RK4 sub-steps.
// Noisy: sensors noisy enough for the gates to reject. Stormy: strong gusts, each vehicle its own phase, noisy
// sensors: a follower holding through an outage diverges alone (lane 1 of its group, or 5), inside a block
// (the run is done again).
TEST(SwarmLanes, AFormationInLanesIsTheScalarRunToRounding) {
  auto busy = lanes_formation(13);
  busy.events.link_outages = {{3.0, 0.5, 1.5}, {6.0, 1.0, 3.0}};
  busy.sim.duration = 6.0;
  auto turned = lanes_formation(12);
  for (auto& v : turned.vehicles) v.psi_deg = 40.0;
  turned.link.failsafe_timeout = 0.1;
  turned.link.loss_probability = 0;
  turned.events.link_outages = {{5.0, 0.5, 1.0}, {13.0, 2.0, 2.6}};
  turned.sim.plant_substeps = 3;
  auto noisy = lanes_formation(7);
  noisy.sensors.position_std = 0.5;
  auto stormy = lanes_formation(11);
  stormy.noise.position_std = 0;
  stormy.events.leader_failure_at = std::numeric_limits<double>::infinity();
  stormy.events.link_outages = {{6.0, 0.5, 4.0}};  // vehicle 5 holds where it is, and is the one that diverges
  stormy.disturbance.gust_x = stormy.disturbance.gust_y = 150.0;
  stormy.disturbance.gust_z = 300.0;
  const struct {
    const char* name;
    qf::FormationScenario<double> sc;
    double tol;
  } cases[] = {{"busy", busy, 1e-11}, {"turned", turned, 1e-11}, {"noisy", noisy, 1e-8}, {"stormy", stormy, 1e-8}};
  for (const auto& c : cases) {
    ASSERT_FALSE(c.sc.validate()) << c.name << ": " << c.sc.validate()->what();
    const auto ref = run_blocks(c.sc, 1, qf::kFormationBlockSteps);
    if (std::string(c.name) == "busy") {
      EXPECT_GE(ref.failed_leader, 0);
      EXPECT_GE(ref.new_leader, 1);
    }
    if (std::string(c.name) == "turned") {
      EXPECT_TRUE((ref.failsafe.topRows(ref.rows).array() != 0).any());
    }
    if (std::string(c.name) == "noisy") {
      EXPECT_GT(ref.gate_rejections, 0);
    }
    EXPECT_EQ(ref.diverged, std::string(c.name) == "stormy") << c.name;
    std::vector<qf::FormationRecord<double>> in_lanes;
    for (long long lanes : {2LL, 4LL, 8LL}) {
      const auto lsc = with_lanes(c.sc, lanes);
      ASSERT_FALSE(lsc.validate()) << lsc.validate()->what();
      EXPECT_EQ(qf::FormationSimulation<double>(lsc).lanes(), int(lanes));
      in_lanes.push_back(run_blocks(lsc, 2, qf::kFormationBlockSteps));
      double worst = 0;
      EXPECT_TRUE(CloseRecord(ref, in_lanes.back(), c.tol, &worst)) << c.name << ", " << lanes << " lanes";
      EXPECT_GT(worst, 0.0) << c.name << ", " << lanes << " lanes: bit for bit the scalar run (lanes not flown?)";
      RecordProperty(std::string("worst_relative_") + c.name + "_" + std::to_string(lanes),
                     (testing::Message() << worst).GetString());
    }
    // What a lane computes does not depend on its group's size or its neighbours (nor on the unused lanes).
    EXPECT_TRUE(SameRecord(in_lanes[0], in_lanes[1])) << c.name;
    EXPECT_TRUE(SameRecord(in_lanes[1], in_lanes[2])) << c.name;
  }
}

// As the scalar formation: one record for any thread count and block length, a run that diverges inside a
// block (done again) included.
TEST(SwarmLanes, LanesAreBitwiseTheSameOnAnyThreadsAndBlocks) {
  auto quiet = with_lanes(lanes_formation(12), 4);
  quiet.noise.position_std = 0;  // blocks are only taken without the station's noise
  quiet.events.leader_failure_at = 1.234;
  quiet.sim.record_every = 7;
  auto stormy = with_lanes(qf::grid_formation(qf::FormationScenario<double>{}, 12, 3.0), 8);
  stormy.sim.duration = 4;
  stormy.disturbance.gust_x = stormy.disturbance.gust_y = 300.0;
  stormy.disturbance.gust_z = 600.0;
  for (const auto& sc : {quiet, with_lanes(lanes_formation(12), 2), stormy}) {
    ASSERT_FALSE(sc.validate()) << sc.validate()->what();
    const auto ref = run_blocks(sc, 1, 1);
    ASSERT_GT(ref.rows, 10);
    for (unsigned threads : {1u, 2u, 3u})
      for (long blocks : {5L, 64L})
        EXPECT_TRUE(SameRecord(ref, run_blocks(sc, threads, blocks))) << sc.sim.lanes << " lanes, " << threads
                                                                        << " threads, " << blocks << " steps a block";
  }
  const auto diverged = run_blocks(stormy, 2, 64);
  EXPECT_TRUE(diverged.diverged);
  EXPECT_TRUE(CloseRecord(run_blocks(with_lanes(stormy, 1), 1, 64), diverged, 1e-11));
}

// A simulation run again starts over: its vehicles, sensors' streams, receivers and links are put back (as the
// benchmarks and a run done again after a divergence inside a block rely on).
TEST(SwarmLanes, ARunDoneAgainIsTheSameRecord) {
  for (long long lanes : {1LL, 4LL}) {
    const auto sc = with_lanes(lanes_formation(9), lanes);
    ASSERT_FALSE(sc.validate()) << sc.validate()->what();
    qf::FormationSimulation<double> sim(sc, 2);
    qf::FormationRecord<double> first, again;
    sim.fit(first);
    sim.run(first);
    sim.fit(again);
    sim.run(again);
    EXPECT_TRUE(SameRecord(first, again)) << lanes << " lanes";
    EXPECT_GE(first.failed_leader, 0);
  }
}

TEST(SwarmLanes, WhatTheLanesCannotFlyIsRefusedNamingSimLanes) {
  auto sc = with_lanes(lanes_formation(3), 3);
  auto v = sc.validate();
  ASSERT_TRUE(v);
  EXPECT_EQ(v->what(), "sim.lanes = 3 is out of range: allowed 1, 2, 4, 8");
  const auto refused = [&](auto change, const char* why) {
    auto x = with_lanes(lanes_formation(3), 4);
    change(x);
    const auto e = x.validate();
    if (!e) return ::testing::AssertionFailure() << why << ": accepted";
    if (e->field != "sim.lanes" || e->message.find(why) == std::string::npos || e->message.find("allowed 1") ==
        std::string::npos)
      return ::testing::AssertionFailure() << e->what();
    auto one = x;
    one.sim.lanes = 1;  // the same world flies one by one
    if (const auto e1 = one.validate()) return ::testing::AssertionFailure() << "lanes 1: " << e1->what();
    return ::testing::AssertionSuccess();
  };
  using S = qf::FormationScenario<double>;
  EXPECT_TRUE(refused([](S& x) { x.control.kind = "pid"; }, "ADRC controller only (control.kind = 'pid')"));
  EXPECT_TRUE(refused([](S& x) { x.truth.dynamics = "rigid_body"; }, "truth.dynamics = 'rigid_body'"));
  EXPECT_TRUE(refused([](S& x) { x.truth.motor_time_constant = 0.02; }, "truth.motor_time_constant"));
  EXPECT_TRUE(refused([](S& x) { x.truth.drag.setConstant(0.1); }, "truth.drag"));
  EXPECT_TRUE(refused([](S& x) { x.truth.spread = 0.05; }, "truth.spread"));
  qf::FormationScenario<float> f;
  f.sim.lanes = 4;
  const auto ef = f.validate();
  ASSERT_TRUE(ef);
  EXPECT_EQ(ef->field, "sim.lanes");
  EXPECT_NE(ef->message.find("double precision"), std::string::npos) << ef->what();
  // A group refuses on its own too (a caller that skips the scenario's check).
  qf::VehicleGroup<double, 4> g;
  auto drag = lanes_formation(3);
  drag.truth.drag.setConstant(0.1);
  const auto eg = g.configure(drag.plant, drag.control, 0.01, drag.world(), 0, 0, 4, 0.5);
  ASSERT_TRUE(eg);
  EXPECT_EQ(eg->field, "lanes");
}
