// Formation layer: relative motion (eq 1-3, 7, erratum 4), the pair controller (eq 8-12), eq 13, the link,
// the schedule, leader selection, and Simulation 2 closed in C++.
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "quadform/comm/link.hpp"
#include "quadform/formation/pair_controller.hpp"
#include "quadform/formation/relative_motion.hpp"
#include "quadform/formation/schedule.hpp"
#include "quadform/formation/trajectory.hpp"
#include "quadform/sim/batch.hpp"
#include "quadform/sim/formation_metrics.hpp"
#include "quadform/sim/formation_sim.hpp"
#include "testing.hpp"

namespace qf = quadform;
using State = qf::State12<double>;

namespace {
// A smooth motion of a vehicle: position, velocity, yaw and yaw rate consistent with each other.
State motion(double t, double phase) {
  State s = State::Zero();
  s(qf::kX) = std::sin(0.7 * t + phase) * 3.0;
  s(qf::kY) = std::cos(0.4 * t) * 2.0 + phase;
  s(qf::kZ) = 0.3 * t * t;
  s(qf::kU) = 0.7 * 3.0 * std::cos(0.7 * t + phase);
  s(qf::kV) = -0.4 * 2.0 * std::sin(0.4 * t);
  s(qf::kW) = 0.6 * t;
  s(qf::kPsi) = 0.5 * std::sin(0.9 * t + phase);
  s(qf::kR) = 0.45 * std::cos(0.9 * t + phase);
  return s;
}
}  // namespace

TEST(RelativeMotion, Eq3IsTheDerivativeOfEq2) {
  for (double t : {0.3, 1.7, 4.2}) {
    const double dt = 1e-6;
    const auto ahead = qf::relative_state(motion(t + dt, 0.0), motion(t + dt, 1.0));
    const auto behind = qf::relative_state(motion(t - dt, 0.0), motion(t - dt, 1.0));
    const qf::Vector4<double> fd = (ahead - behind) / (2 * dt);
    EXPECT_LT((qf::relative_rate(motion(t, 0.0), motion(t, 1.0)) - fd).norm(), 1e-6) << t;
  }
}

// Eq 7: lambda' = f(lambda) + u with f as derived from eq 2 (erratum 4), exactly; the printed second row of f
// (cos psi1 u1 instead of sin psi1 u1) does not give eq 3.
TEST(RelativeMotion, Eq7HoldsWithErratum4Fixed) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(-2.0, 2.0);
  for (int i = 0; i < 100; ++i) {
    State l, f;
    for (int j = 0; j < 12; ++j) {
      l(j) = d(rng);
      f(j) = d(rng);
    }
    const auto lam = qf::relative_state(l, f);
    const qf::Vector4<double> rhs = qf::formation_f(lam, l) + qf::follower_input(l, f);
    EXPECT_LT((qf::relative_rate(l, f) - rhs).norm(), 1e-12);
    qf::Vector4<double> printed = qf::formation_f(lam, l);
    printed(1) += -std::sin(l(qf::kPsi)) * l(qf::kU) + std::cos(l(qf::kPsi)) * l(qf::kU);
    if (std::abs(l(qf::kU) * (std::cos(l(qf::kPsi)) - std::sin(l(qf::kPsi)))) > 1e-3) {
      EXPECT_GT((qf::relative_rate(l, f) - printed - qf::follower_input(l, f)).norm(), 1e-4);
    }
  }
}

TEST(RelativeMotion, Eq13InvertsEq7sInput) {
  State l = State::Zero(), f = State::Zero();
  l(qf::kPsi) = 0.7;
  f(qf::kU) = 1.3;
  f(qf::kV) = -0.4;
  f(qf::kW) = 0.2;
  const auto u = qf::follower_input(l, f);
  const auto back = qf::to_earth_frame(u, 0.7);
  EXPECT_NEAR((back - f.segment<3>(qf::kU)).norm(), 0.0, 1e-14);
  EXPECT_NEAR((qf::to_leader_frame(back, 0.0, 0.7).head<3>() - u.head<3>()).norm(), 0.0, 1e-14);
}

// The ESO of eq 8 on lambda' = U + d with a constant unknown d (the pair loop without delay): lambda reaches
// its reference and s2 estimates d.
TEST(PairController, ConvergesAndEstimatesTheDisturbance) {
  qf::FormationParams<double> p;
  p.beta_1.setConstant(30.0);
  p.k.setConstant(0.7);
  ASSERT_FALSE(p.validate(0.01));
  qf::PairController<double> pc;
  pc.configure(p, 0.01, 0.0);
  qf::Vector4<double> lam(1.0, -2.0, 0.5, 0.1);
  const qf::Vector4<double> ref(-1.0, 1.0, 0.0, 0.0), d(0.3, -0.2, 0.1, 0.05);
  pc.reset(lam);
  for (int k = 0; k < 3000; ++k) {
    const auto cmd = pc.step(lam, ref);
    lam += 0.01 * (cmd.u + d);
  }
  EXPECT_LT((lam - ref).norm(), 1e-3);
  EXPECT_LT((pc.disturbance_estimate() - d).norm(), 1e-2);
}

// Erratum/DESIGN item 8: Table 2's beta_1 = 200 at h = 0.01 puts the ESO closed with law (9) outside the unit
// circle, though the observer alone is inside it.
TEST(PairController, TableTwoInternalLoopIsUnstable) {
  const qf::FormationParams<double> paper;
  EXPECT_FALSE(paper.validate(0.01));  // the observer alone is accepted (radius 0.9987)
  EXPECT_LT(paper.eso(0, 0.01).spectral_radius(), 1.0);
  EXPECT_GT(paper.eso(0, 0.01).spectral_radius(), 0.99);
  EXPECT_LT(paper.internal_loop_multiplier(0, 0.01), -1.0);
  qf::FormationParams<double> tuned = paper;
  tuned.beta_1.setConstant(30.0);
  EXPECT_LT(std::abs(tuned.internal_loop_multiplier(0, 0.01)), 1.0);
}

TEST(PairController, PredictorAddsTauTimesTheRate) {
  qf::FormationParams<double> p;
  p.beta_1.setConstant(30.0);
  qf::PairController<double> with, without;
  with.configure(p, 0.01, 0.15);
  p.predictor = false;
  without.configure(p, 0.01, 0.15);
  const qf::Vector4<double> lam = qf::Vector4<double>::Zero(), ref(2.0, 0.0, -1.0, 0.0);
  with.reset(lam);
  without.reset(lam);
  for (int k = 0; k < 20; ++k) {
    const auto a = with.step(lam, ref);
    const auto b = without.step(lam, ref);
    // Same TD state (the predictor only changes the output): u_with - u_without = tau x2 = tau u_rate_without.
    EXPECT_LT((a.u - b.u - 0.15 * b.u_rate).norm(), 1e-12);
  }
}

TEST(Link, DelaysByTheRoundedUpNumberOfSamples) {
  for (auto [tau, steps] : {std::pair{0.15, 15L}, {0.10, 10L}, {0.105, 11L}, {0.0, 0L}, {0.3, 30L}}) {
    qf::Link<double> link;
    ASSERT_FALSE(qf::Link<double>::validate_delay(tau, 0.01));
    link.configure(tau, 0.01);
    EXPECT_EQ(link.delay_steps(), steps) << tau;
    qf::ReferencePacket<double> got;
    got.stamp = -1.0;
    long first = -1;
    for (long k = 0; k < 60; ++k) {
      qf::ReferencePacket<double> p;
      p.stamp = 0.01 * double(k);
      p.position << double(k), 0.0, 0.0;
      link.send(p, k);
      if (link.receive(k, got) && first < 0) first = k;
      if (k >= steps) {
        EXPECT_DOUBLE_EQ(got.position(0), double(k - steps)) << "tau " << tau << " k " << k;
      }
    }
    EXPECT_EQ(first, steps);
  }
  EXPECT_TRUE(qf::Link<double>::validate_delay(3.0, 0.01));
  EXPECT_EQ(qf::Link<double>::validate_delay(-0.1, 0.01)->field, "delay");
}

TEST(Schedule, LookupAndValidation) {
  const qf::FormationScenario<double> sc;
  EXPECT_EQ(qf::interval_at(sc.schedule, 0.0), 0u);
  EXPECT_EQ(qf::interval_at(sc.schedule, 14.999), 0u);
  EXPECT_EQ(qf::interval_at(sc.schedule, 15.0), 1u);
  EXPECT_EQ(qf::interval_at(sc.schedule, 49.0), 2u);
  EXPECT_FALSE(qf::validate_schedule(sc.schedule, 2));
  auto err = qf::validate_schedule(sc.schedule, 3);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "schedule[0].lambda_x");
  auto bad = sc.schedule;
  bad[2].t0 = 10.0;
  EXPECT_EQ(qf::validate_schedule(bad, 2)->field, "schedule[2].t0");
}

TEST(LeaderSelection, NearestSlotWinsTiesGoLow) {
  qf::FormationInterval<double> iv{0.0, {0.0, 0.0, 3.0}, {-3.0, -6.0, 0.0}, {2.0, 4.0, 0.0}, {0.0, 0.0, 0.0}};
  EXPECT_EQ(qf::select_new_leader(iv, {true, true, true}), 2);  // |(3,0,0)| = 3 < |(0,-3,2)| = 3.6
  iv.lambda_z[0] = 0.0;                                         // now 3 = 3: the lower number wins
  EXPECT_EQ(qf::select_new_leader(iv, {true, true, true}), 0);
  EXPECT_EQ(qf::select_new_leader(iv, {false, true, false}), 1);
  EXPECT_EQ(qf::select_new_leader(iv, {false, false, false}), -1);
}

TEST(Trajectory, RampCircleAndWaypoints) {
  qf::LeaderTrajectory<double> tr;
  auto p = tr.sample(10.0);
  EXPECT_NEAR((p.position - qf::Vector3<double>(3.0, 4.0, 2.0)).norm(), 0.0, 1e-12);
  tr.trajectory = "circle";
  tr.radius = 2.0;
  tr.angular_rate = 0.5;
  p = tr.sample(1.0);
  EXPECT_NEAR(p.velocity.norm(), 1.0, 1e-12);
  EXPECT_NEAR(p.acceleration.norm(), 0.5, 1e-12);
  tr.trajectory = "waypoints";
  tr.waypoints = {{0.0, 0.0, 0.0, 1.0}, {10.0, 5.0, 0.0, 1.0}, {20.0, 5.0, 5.0, 1.0}};
  ASSERT_FALSE(tr.validate());
  p = tr.sample(15.0);
  EXPECT_NEAR((p.position - qf::Vector3<double>(5.0, 2.5, 1.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((p.velocity - qf::Vector3<double>(0.0, 0.5, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((tr.sample(25.0).position - qf::Vector3<double>(5.0, 5.0, 1.0)).norm(), 0.0, 1e-12);
  tr.trajectory = "spiral";
  EXPECT_EQ(tr.validate()->field, "trajectory");
}

using quadform_testing::tuned_scenario;

TEST(Simulation2, PaperPresetDivergesAsItsInternalLoopPredicts) {
  const qf::FormationScenario<double> sc;
  ASSERT_FALSE(sc.validate());
  const auto rec = qf::simulate_formation(sc);
  EXPECT_TRUE(rec.diverged);
  EXPECT_EQ(rec.rows, rec.t.size());
}

TEST(Simulation2, TunedFormsEveryFormation) {
  const auto sc = tuned_scenario();
  ASSERT_FALSE(sc.validate());
  const auto rec = qf::simulate_formation(sc);
  ASSERT_FALSE(rec.diverged);
  for (double t_check : {14.9, 29.9, 50.0}) {
    const long k = std::lround(t_check / 0.01);
    for (int i = 1; i < 3; ++i) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(rec.lambda(k, 4 * i + c), rec.lambda_ref(k, 4 * i + c), 0.02) << t_check << " " << i << " " << c;
      }
    }
    EXPECT_TRUE(std::isnan(rec.lambda(k, 0)));  // the leader has no lambda
  }
}

TEST(Simulation2, LeaderFailureHandsOverToTheNearestFollower) {
  auto sc = tuned_scenario();
  sc.events.leader_failure_at = 20.0;
  const auto rec = qf::simulate_formation(sc);
  ASSERT_FALSE(rec.diverged);
  EXPECT_EQ(rec.failed_leader, 0);
  EXPECT_EQ(rec.new_leader, 1);  // vehicle 2: offset (0, -3, 2) is nearer than (0, -6, 4)
  EXPECT_EQ(rec.leader(1999), 0);
  EXPECT_EQ(rec.leader(2000), 1);
  // Vehicle 3 re-forms on vehicle 2 at (0,-6,4) - (0,-3,2) = (0,-3,2) within 10 s.
  const long k = 3000 - 1;
  EXPECT_NEAR(rec.lambda_ref(k, 8 + 1), -3.0, 1e-12);
  EXPECT_NEAR(rec.lambda_ref(k, 8 + 2), 2.0, 1e-12);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(rec.lambda(k, 8 + c), rec.lambda_ref(k, 8 + c), 0.1) << c;
  // The failed leader holds its position.
  EXPECT_NEAR(rec.state(4000, 0) - rec.state(2001, 0), 0.0, 0.05);
}

TEST(FormationMetrics, DefinitionsOnAKnownRecord) {
  // Two vehicles, 10 s at 0.01 s, one interval. Follower (vehicle 2) error per channel: x decays from 1 m to 0
  // over 2 s with a dip to -0.05 m at 3-3.5 s, y stays 0.01 m, z stays 0.5 m, psi is 0. The leader has NaN.
  qf::FormationScenario<double> sc;
  sc.sim.duration = 10.0;
  sc.vehicles.resize(2);
  sc.schedule = {{0.0, {0.0}, {0.0}, {0.0}, {0.0}}};
  const long n = 1001;
  qf::FormationRecord<double> rec;
  rec.resize(n, 2);
  rec.rows = n;
  rec.lambda.setConstant(std::nan(""));
  rec.lambda_ref.setZero();
  rec.leader.setZero();
  for (long k = 0; k < n; ++k) {
    const double t = 0.01 * double(k);
    rec.t(k) = t;
    rec.separation(k) = 3.0 - 0.1 * std::sin(t);
    double x = t < 2.0 ? 1.0 - t / 2.0 : 0.0;
    if (t >= 3.0 && t < 3.5) x = -0.05;
    rec.lambda.row(k).segment<4>(4) << x, 0.01, 0.5, 0.0;
  }
  const auto m = qf::formation_metrics(rec, sc);
  ASSERT_EQ(m.pairs.size(), 1u);
  EXPECT_EQ(m.pairs[0].leader, 1);
  EXPECT_EQ(m.pairs[0].follower, 2);
  ASSERT_EQ(m.pairs[0].intervals.size(), 1u);
  const auto& iv = m.pairs[0].intervals[0];
  EXPECT_EQ(iv.t0, 0.0);
  EXPECT_EQ(iv.t1, 10.0);
  const auto &x = iv.axes[0], &y = iv.axes[1], &z = iv.axes[2], &psi = iv.axes[3];
  EXPECT_NEAR(x.overshoot, 0.05, 1e-12);           // past zero, opposite to where it starts
  EXPECT_NEAR(x.t_within_coarse, 1.8, 0.011);      // the dip stays inside 0.1 m
  EXPECT_NEAR(x.t_within_fine, 3.5, 1e-9);         // but not inside 0.02 m: its end is the last exit
  EXPECT_EQ(x.rms_last5, 0.0);
  EXPECT_NEAR(y.overshoot, 0.01, 1e-15);           // starts inside its fine band: its largest excursion
  EXPECT_EQ(y.t_within_fine, 0.0);
  EXPECT_NEAR(y.rms_last5, 0.01, 1e-15);
  EXPECT_TRUE(std::isnan(z.t_within_coarse));      // never within 0.1 m
  EXPECT_NEAR(z.rms_last5, 0.5, 1e-15);
  EXPECT_EQ(psi.overshoot, 0.0);
  EXPECT_EQ(psi.t_within_coarse, 0.0);
  EXPECT_NEAR(m.min_separation, 2.9, 1e-3);
  // A failure at 4 s starts a second interval; a diverged run ends its last interval at its last row.
  rec.failed_leader = 0;
  rec.failed_at = 4.0;
  rec.diverged = true;
  rec.rows = 801;
  const auto m2 = qf::formation_metrics(rec, sc);
  ASSERT_EQ(m2.pairs[0].intervals.size(), 2u);
  EXPECT_EQ(m2.pairs[0].intervals[0].t1, 4.0);
  EXPECT_EQ(m2.pairs[0].intervals[1].t0, 4.0);
  EXPECT_NEAR(m2.pairs[0].intervals[1].t1, 8.0, 1e-12);
}

TEST(FormationMetrics, BatchSummariesFromReusedBuffersEqualThoseOfSeparateRuns) {
  // Runs of different lengths (a thread's buffer grows, then holds more rows than a run fills), a leader
  // failure, and the paper's diverging preset. Each summary must equal that of its own run.
  std::vector<qf::FormationScenario<double>> scs(4, tuned_scenario());
  scs[0].sim.duration = 8.0;
  scs[1].sim.duration = 30.0;
  scs[1].events.leader_failure_at = 20.0;
  scs[2].sim.duration = 12.0;
  scs[3] = qf::FormationScenario<double>{};  // paper: diverges at 27.2 s (vehicle 3's reference 1 km away)
  for (const auto& sc : scs) ASSERT_FALSE(sc.validate());
  const auto summaries = quadform_testing::BatchSummariesAgainstSeparateRuns(scs, [](const auto& got, const auto& want) {
    EXPECT_EQ(got.rows, want.rows);
    EXPECT_EQ(got.diverged, want.diverged);
    EXPECT_EQ(got.failed_leader, want.failed_leader);
    EXPECT_EQ(got.new_leader, want.new_leader);
    EXPECT_EQ(got.metrics.min_separation, want.metrics.min_separation);
    ASSERT_EQ(got.metrics.pairs.size(), want.metrics.pairs.size());
    for (std::size_t p = 0; p < want.metrics.pairs.size(); ++p) {
      const auto &gp = got.metrics.pairs[p], &wp = want.metrics.pairs[p];
      EXPECT_EQ(std::make_pair(gp.leader, gp.follower), std::make_pair(wp.leader, wp.follower));
      ASSERT_EQ(gp.intervals.size(), wp.intervals.size());
      for (std::size_t j = 0; j < wp.intervals.size(); ++j)
        for (int c = 0; c < 4; ++c) {
          const auto &g = gp.intervals[j].axes[c], &w = wp.intervals[j].axes[c];
          EXPECT_TRUE(quadform_testing::SameOrBothNan({{g.overshoot, w.overshoot},
                                                       {g.t_within_coarse, w.t_within_coarse},
                                                       {g.t_within_fine, w.t_within_fine},
                                                       {g.rms_last5, w.rms_last5}}))
              << "pair " << p << " interval " << j << " channel " << c;
        }
    }
  });
  EXPECT_TRUE(summaries[3].diverged);
  EXPECT_NEAR(summaries[3].diverged_at, 27.2, 1e-9);  // the NumPy reference: 27.20 s too
  EXPECT_EQ(summaries[1].new_leader, 1);
  EXPECT_EQ(summaries[1].metrics.pairs.size(), 3u);  // (1,2), (1,3), then (2,3) after the failure
  EXPECT_EQ(summaries[1].metrics.pairs[2].leader, 2);
}
