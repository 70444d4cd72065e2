// Issue 12, hostile input: a run that throws on a worker thread reaches the caller as a RunError naming the
// run, a record whose allocation throws is left empty (never freed twice), a record beyond the memory budget
// is refused before it is allocated, the thread count is capped; the measurement gate, what `valid` means,
// verdicts on the tracking error, infeasible set-ups refused, sim.record_every and a run its caller stops.
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quadform/control/tracking_controller.hpp"
#include "quadform/detail/finite.hpp"
#include "quadform/formation/pair_controller.hpp"
#include "quadform/plant/mixer.hpp"
#include "quadform/plant/quadrotor.hpp"
#include "quadform/sim/batch.hpp"

namespace qf = quadform;

// GIVEN jobs 3 and 7 of 10 that throw, WHEN run on 1..4 threads, THEN RunError names run 3 and its reason on
// every thread count, and every run below it ran exactly once.
TEST(Batch, AJobThatThrowsReachesTheCallerNamingTheLowestRun) {
  for (unsigned threads : {1u, 2u, 3u, 4u}) {
    std::vector<std::atomic<int>> calls(10);
    try {
      qf::parallel_for(10, threads, [&](std::size_t i) {
        ++calls[i];
        if (i == 3 || i == 7) throw std::runtime_error("job " + std::to_string(i) + " failed");
      });
      FAIL() << "no RunError on " << threads << " threads";
    } catch (const qf::RunError& e) {
      EXPECT_EQ(e.run(), 3u) << threads << " threads";
      EXPECT_EQ(e.reason(), "job 3 failed");
      EXPECT_EQ(std::string(e.what()), "run 3: job 3 failed");
    }
    for (std::size_t i = 0; i <= 3; ++i) EXPECT_EQ(calls[i].load(), 1) << "run " << i << ", " << threads << " threads";
  }
}

// GIVEN a job that cannot get its memory, THEN the reason says so (not a bare "std::bad_alloc").
TEST(Batch, OutOfMemoryIsNamed) {
  try {
    qf::parallel_for(2, 2, [](std::size_t i) {
      if (i == 1) throw std::bad_alloc();
    });
    FAIL() << "no RunError";
  } catch (const qf::RunError& e) {
    EXPECT_EQ(e.run(), 1u);
    EXPECT_EQ(e.reason(), "out of memory (std::bad_alloc)");
  }
}

// GIVEN a thread local that throws when made, THEN it is reported as the failure of the run it was made for.
TEST(Batch, ALocalThatCannotBeMadeNamesItsRun) {
  EXPECT_THROW(qf::parallel_for_with(
                   4, 1, []() -> int { throw std::bad_alloc(); }, [](int, std::size_t) {}),
               qf::RunError);
}

TEST(Batch, ThreadsAreCapped) {
  EXPECT_EQ(qf::batch_threads(10000, 10000), qf::kMaxBatchThreads);
  EXPECT_EQ(qf::batch_threads(10000, 3), 3u);
}

// GIVEN a record holding rows, WHEN it is asked for more than can be addressed (Eigen throws std::bad_alloc
// after freeing the old array), THEN it is left empty, reusable, and its destructor frees nothing twice (the
// old code aborted here with "double free", which ASan and glibc both catch).
TEST(Records, AnAllocationThatThrowsLeavesTheRecordEmptyAndReusable) {
  const long too_many = 1L << 61;  // times sizeof(double) overflows size_t: refused before malloc
  qf::TrackingRecord<double> tr;
  tr.allocate(10);
  EXPECT_THROW(tr.allocate(too_many), std::bad_alloc);
  EXPECT_EQ(tr.t.size(), 0);
  EXPECT_EQ(tr.state.rows(), 0);
  tr.allocate(5);
  EXPECT_EQ(tr.t.size(), 5);
  EXPECT_EQ(tr.rotor_speed.rows(), 5);

  qf::FormationRecord<double> fr;
  fr.resize(10, 3);
  EXPECT_THROW(fr.resize(too_many, 3), std::bad_alloc);
  EXPECT_EQ(fr.t.size(), 0);
  EXPECT_EQ(fr.vehicles, 0);  // so that fit() allocates again
  fr.resize(4, 2);
  EXPECT_EQ(fr.state.cols(), 24);
}

// GIVEN sim.duration = 1e6 s (documented as allowed), THEN the scenario is refused before anything is
// allocated, naming the field, the size of the record and the budget; a budget that holds it accepts it.
TEST(MemoryBudget, ARecordBeyondTheBudgetIsRefusedWithItsSize) {
  qf::TrackingScenario<double> sc;
  sc.sim.duration = 1e6;
  const qf::Validation v = sc.validate();
  ASSERT_TRUE(v);
  EXPECT_EQ(v->field, "sim.duration");
  EXPECT_NE(v->message.find("36800 MB"), std::string::npos) << v->message;  // 1e8 + 1 rows of 368 bytes
  EXPECT_NE(v->message.find("sim.record_budget_mb = 2048"), std::string::npos) << v->message;
  sc.sim.record_budget_mb = 40000;
  EXPECT_FALSE(sc.validate()) << sc.validate()->what();
  sc.sim.record_budget_mb = 0.5;
  ASSERT_TRUE(sc.validate());
  EXPECT_EQ(sc.validate()->field, "sim.record_budget_mb");

  qf::FormationScenario<double> fs;
  EXPECT_FALSE(fs.validate());
  fs.sim.duration = 2e4;  // 2e6 + 1 rows of 3 vehicles, 1271 bytes each: 2542 MB
  ASSERT_TRUE(fs.validate());
  EXPECT_EQ(fs.validate()->field, "sim.duration");
  EXPECT_NE(fs.validate()->message.find("3 vehicles"), std::string::npos) << fs.validate()->message;
}

TEST(MemoryBudget, TheVehicleCountIsBounded) {
  qf::FormationScenario<double> fs;
  fs.vehicles.resize(qf::kMaxVehicles + 1, fs.vehicles.back());
  const qf::Validation v = fs.validate();
  ASSERT_TRUE(v);
  EXPECT_EQ(v->field, "vehicles");
  EXPECT_NE(v->message.find("allowed 2..100000 "), std::string::npos) << v->message;
}

// ---- class 5: observers that one wild sample cannot poison; `valid` means the command can be trusted ----------

namespace {
using State = qf::State12<double>;

struct HoverRun {
  State final_state = State::Zero();
  std::vector<std::uint16_t> rejected;  // per step
  std::vector<bool> reinitialised, valid;
};

// 10 s of hover at (0, 0, 2) on the nominal plant; `corrupt(k, measured)` may spoil step k's measurement.
template <typename Corrupt>
HoverRun hover(const qf::TrackingControllerParamsd& p, const Corrupt& corrupt) {
  const qf::QuadrotorParamsd plant;
  qf::TrackingControllerd ctrl;
  EXPECT_FALSE(ctrl.configure(plant, p, 0.01));
  const qf::Quadrotord quad(plant);
  State s = State::Zero();
  s(qf::kZ) = 2.0;
  ctrl.reset(s);
  qf::TrackingSetpoint<double> sp;
  sp.position << 0.0, 0.0, 2.0;
  const auto calm = [](double) { return qf::Vector3<double>::Zero().eval(); };
  HoverRun run;
  for (int k = 0; k < 1000; ++k) {
    State measured = s;
    corrupt(k, measured);
    const auto out = ctrl.step(measured, sp);
    run.rejected.push_back(out.rejected);
    run.reinitialised.push_back(out.reinitialised);
    run.valid.push_back(out.valid);
    quad.integrate(s, out.rotor_speed, 0.01 * k, 0.01, 1, calm);
  }
  run.final_state = s;
  return run;
}
}  // namespace

// GIVEN a hover, WHEN one measurement of z is wild (1e300, or 50 m off) for one step, THEN that step reports
// the rejection of z (and nothing else is ever rejected), every step is valid, and the hover ends within
// 0.05 m of its setpoint. Without the gate the 1e300 sample loses the vehicle (the test can fail).
TEST(MeasurementGate, OneWildSampleIsRejectedAndTheHoverHolds) {
  for (double wild : {1e300, 52.0}) {
    SCOPED_TRACE(wild);
    const auto run = hover(qf::TrackingControllerParamsd{}, [wild](int k, State& m) {
      if (k == 300) m(qf::kZ) = wild;
    });
    for (int k = 0; k < 1000; ++k) {
      EXPECT_EQ(run.rejected[k], k == 300 ? (1u << qf::kZ) : 0u) << k;
      EXPECT_TRUE(run.valid[k]) << k;
      EXPECT_FALSE(run.reinitialised[k]) << k;
    }
    EXPECT_LT((run.final_state.head<3>() - qf::Vector3<double>(0, 0, 2)).norm(), 0.05);
  }
  qf::TrackingControllerParamsd off;
  off.gate.position = std::numeric_limits<double>::infinity();
  const auto lost = hover(off, [](int k, State& m) {
    if (k == 300) m(qf::kZ) = 1e300;
  });
  EXPECT_FALSE(lost.final_state.allFinite() && (lost.final_state.head<3>() - qf::Vector3<double>(0, 0, 2)).norm() < 0.05);
}

// GIVEN a hover, WHEN the z measurement jumps by 5 m for good (a real jump, e.g. a new position fix), THEN it
// is rejected reinit_after times in a row, then accepted with the observers re-initialised, and never again.
TEST(MeasurementGate, ARealJumpIsAcceptedAfterReinitAfterRejections) {
  qf::TrackingControllerParamsd p;
  p.gate.reinit_after = 20;
  const auto run = hover(p, [](int k, State& m) {
    if (k >= 300) m(qf::kZ) += 5.0;
  });
  for (int k = 0; k < 1000; ++k) {
    const bool rejecting = k >= 300 && k < 320;
    EXPECT_EQ(run.rejected[k] != 0, rejecting) << k;
    EXPECT_EQ(run.reinitialised[k], k == 320) << k;
    EXPECT_TRUE(run.valid[k]) << k;
  }
  // The controller then flies the measured z (true z + 5) to the setpoint: the true vehicle settles 5 m lower.
  EXPECT_NEAR(run.final_state(qf::kZ), -3.0, 0.05);
}

// GIVEN reinit_after = 3, WHEN z is wild in bursts of 2 steps with one good step between them, THEN every wild
// sample is rejected and nothing re-initialises: a good sample starts the count of rejections in a row again.
TEST(MeasurementGate, AnAcceptedSampleStartsTheCountOfRejectionsAgain) {
  qf::TrackingControllerParamsd p;
  p.gate.reinit_after = 3;
  const auto wild = [](int k) { return k >= 300 && k < 330 && (k - 300) % 3 != 2; };
  const auto run = hover(p, [&](int k, State& m) {
    if (wild(k)) m(qf::kZ) += 50.0;
  });
  for (int k = 0; k < 1000; ++k) {
    EXPECT_EQ(run.rejected[k], wild(k) ? (1u << qf::kZ) : 0u) << k;
    EXPECT_FALSE(run.reinitialised[k]) << k;
  }
}

// GIVEN a reset on a non-finite state, THEN reset says so and every step is the safe command with valid =
// false (the old controller flew on with every rotor at 0 and valid = true) until a finite reset.
TEST(Validity, ANonFiniteResetLeavesEveryStepInvalidUntilAFiniteOne) {
  const qf::QuadrotorParamsd plant;
  qf::TrackingControllerd ctrl;
  State s = State::Zero();
  s(qf::kZ) = 2.0;
  State bad = s;
  bad(qf::kU) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(ctrl.reset(bad));
  EXPECT_FALSE(ctrl.initialised());
  for (int k = 0; k < 3; ++k) {
    const auto out = ctrl.step(s, qf::TrackingSetpoint<double>{});
    EXPECT_FALSE(out.valid);
    EXPECT_DOUBLE_EQ(out.rotor_speed.minCoeff(), plant.hover_rotor_speed());
    EXPECT_DOUBLE_EQ(out.rotor_speed.maxCoeff(), plant.hover_rotor_speed());
  }
  EXPECT_TRUE(ctrl.reset(s));
  EXPECT_TRUE(ctrl.step(s, qf::TrackingSetpoint<double>{}).valid);
}

// GIVEN finite measurements that overflow inside the laws (the gate off, rates of 1e300: p r = inf), THEN the
// wrench is never mixed: the safe command, valid = false, the controller re-initialised, and the next sane
// step valid with finite observers (the mixer used to turn the NaN into rotor_speed_min and call it valid).
TEST(Validity, AnInternalOverflowGivesTheSafeCommandAndACleanStart) {
  const qf::QuadrotorParamsd plant;
  qf::TrackingControllerParamsd p;
  p.gate.angular_acceleration_deg = std::numeric_limits<double>::infinity();
  qf::TrackingControllerd ctrl;
  ASSERT_FALSE(ctrl.configure(plant, p, 0.01));
  State s = State::Zero();
  s(qf::kZ) = 2.0;
  ctrl.reset(s);
  State wild = s;
  wild(qf::kP) = 1e300;
  wild(qf::kR) = 1e300;
  const auto out = ctrl.step(wild, qf::TrackingSetpoint<double>{});
  EXPECT_FALSE(out.valid);
  EXPECT_TRUE(out.reinitialised);
  EXPECT_DOUBLE_EQ(out.rotor_speed.maxCoeff(), plant.hover_rotor_speed());
  EXPECT_DOUBLE_EQ(out.rotor_speed.minCoeff(), plant.hover_rotor_speed());
  ctrl.reset(s);
  const auto next = ctrl.step(s, qf::TrackingSetpoint<double>{});
  EXPECT_TRUE(next.valid);
  for (int c = 0; c < 4; ++c) {
    const auto& eso = ctrl.inner().eso(static_cast<qf::InnerLoop<double>::Channel>(c));
    EXPECT_TRUE(std::isfinite(eso.z1()) && std::isfinite(eso.z2()) && std::isfinite(eso.z3())) << c;
  }
}

// The mixer reports a wrench it cannot turn into speeds; the safe command is inside the rotor limits even for
// a vehicle whose hover speed is not (the validation refuses such a vehicle; the clamp is the last guard).
TEST(Validity, TheMixerReportsANanAndTheSafeCommandIsInsideTheLimits) {
  const qf::Mixerd mixer;
  bool saturated = false, defined = true;
  mixer.rotor_speeds(qf::Wrench<double>(std::numeric_limits<double>::quiet_NaN(), 0, 0, 0), &saturated, &defined);
  EXPECT_FALSE(defined);
  mixer.rotor_speeds(qf::Wrench<double>(9.81, 0, 0, 0), &saturated, &defined);
  EXPECT_TRUE(defined);
  qf::QuadrotorParamsd heavy;
  heavy.mass = 10.0;  // hover 668 rad/s, above rotor_speed_max = 350
  EXPECT_DOUBLE_EQ(qf::Mixerd::safe_rotor_speeds(heavy).maxCoeff(), heavy.rotor_speed_max);
  qf::QuadrotorParamsd light;
  light.rotor_speed_min = 300.0;  // above the 211 rad/s hover speed
  EXPECT_DOUBLE_EQ(qf::Mixerd::safe_rotor_speeds(light).minCoeff(), 300.0);
}

// PairController.reset(command = inf) used to give an infinite output; it now resets nothing.
TEST(Validity, APairControllerResetOnNonFiniteValuesResetsNothing) {
  qf::FormationParams<double> p;
  p.beta_1.setConstant(30.0);
  qf::PairController<double> pc;
  pc.configure(p, 0.01, 0.15);
  ASSERT_TRUE(pc.reset(qf::Vector4<double>(1, -1, 0.5, 0.1), qf::Vector4<double>(0.2, 0, 0, 0)));
  EXPECT_FALSE(pc.reset(qf::Vector4<double>(1, -1, 0.5, 0.1),
                        qf::Vector4<double>(std::numeric_limits<double>::infinity(), 0, 0, 0)));
  const auto out = pc.step(qf::Vector4<double>(1, -1, 0.5, 0.1), qf::Vector4<double>(-5, -5, 0, 0));
  EXPECT_TRUE(out.valid);
  EXPECT_TRUE(out.u.allFinite());
}

// ---- class 7: verdicts on the tracking error; infeasible vehicles, trajectories and angles refused -----------

TEST(Verdicts, AHoverFarFromTheOriginIsNotDiverged) {
  qf::TrackingScenario<double> sc;
  sc.sim.duration = 2.0;
  sc.initial.position << 2000.0, 0.0, 2.0;
  sc.reference.position << 2000.0, 0.0, 2.0;
  ASSERT_FALSE(sc.validate());
  const auto rec = qf::simulate_tracking(sc);
  EXPECT_FALSE(rec.diverged);
  EXPECT_EQ(rec.rows, 201);
  State s = State::Zero();
  s(qf::kX) = 2000.0;
  EXPECT_FALSE(qf::is_diverged(s, qf::Vector3<double>(2000, 0, 0)));
  EXPECT_TRUE(qf::is_diverged(s, qf::Vector3<double>(0, 0, 0)));  // 2000 m from its reference
}

// The tilt verdict skips its cosines when |phi| + |theta| <= 1.3 rad (is_diverged): on a grid over +-4 rad
// that is dense near the 80 deg boundary, and at the skip's edge, the verdict is the cosines' own.
TEST(Verdicts, TheTiltVerdictIsTheCosinesOwnWhereverItSkipsThem) {
  const qf::Vector3<double> ref = qf::Vector3<double>::Zero();
  long tilted = 0, skipped_region = 0;
  const auto check = [&](double phi, double theta) {
    State s = State::Zero();
    s(qf::kPhi) = phi;
    s(qf::kTheta) = theta;
    const bool expected = std::cos(phi) * std::cos(theta) < qf::kDivergedTiltCos;
    tilted += expected ? 1 : 0;
    skipped_region += std::abs(phi) + std::abs(theta) <= qf::kLevelEnoughRad ? 1 : 0;
    ASSERT_EQ(qf::is_diverged(s, ref), expected) << "phi " << phi << " theta " << theta;
  };
  for (int i = -400; i <= 400; ++i)
    for (int j = -400; j <= 400; ++j) check(0.01 * i, 0.01 * j);
  const double edge = qf::kDivergedTiltDeg * 3.14159265358979323846 / 180.0;
  for (int i = 0; i < 2000; ++i) {
    const double a = edge * i / 2000.0;
    for (double d : {-1e-12, 0.0, 1e-12}) {
      check(a, std::acos(qf::kDivergedTiltCos / std::cos(a)) + d);  // on the 80 deg boundary
      check(-a, -(qf::kLevelEnoughRad - a) + d);                       // on the skip's edge
    }
  }
  EXPECT_GT(tilted, 100000);
  EXPECT_GT(skipped_region, 30000);
}

// all_finite (detail/finite.hpp), which the controllers and the verdicts use at every step, is Eigen's
// allFinite() on every kind of coefficient, in every position, for fixed and dynamic sizes.
TEST(Verdicts, AllFiniteIsEigensAllFinite) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const double values[] = {0.0, -0.0, 1.0, -3.5, std::numeric_limits<double>::max(),
                           -std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min(), inf,
                           -inf, nan, -nan};
  for (double v : values) {
    for (int at = 0; at < 12; ++at) {
      State s = State::Constant(0.25);
      s(at) = v;
      EXPECT_EQ(qf::detail::all_finite(s), s.allFinite()) << v << " at " << at;
      Eigen::MatrixXd m = Eigen::MatrixXd::Constant(3, 4, -1.0);
      m(at % 3, at / 3) = v;
      EXPECT_EQ(qf::detail::all_finite(m), m.allFinite()) << v << " at " << at;
      EXPECT_EQ(qf::detail::all_finite(s.segment<3>(at / 4 * 3)), s.segment<3>(at / 4 * 3).allFinite());
      const Eigen::Vector4f f = Eigen::Vector4f::Constant(float(v)).cwiseProduct(Eigen::Vector4f(1, 0, 1, 1));
      EXPECT_EQ(qf::detail::all_finite(f), f.allFinite()) << v;
    }
  }
  EXPECT_TRUE(qf::detail::all_finite(Eigen::VectorXd(0)));
}

TEST(Verdicts, InfeasibleVehiclesTrajectoriesAndAnglesAreRefusedByName) {
  const auto field_of = [](const auto& sc) { return sc.validate() ? sc.validate()->field : std::string("valid"); };
  qf::TrackingScenario<double> sc;
  sc.plant.rotor_speed_max = 200.0;  // below the 211 rad/s hover speed
  EXPECT_EQ(field_of(sc), "plant.rotor_speed_max");
  sc = {};
  sc.plant.rotor_speed_min = 250.0;
  EXPECT_EQ(field_of(sc), "plant.rotor_speed_min");
  sc = {};
  sc.initial.attitude_deg << 40.0, 0.0, 0.0;  // beyond tilt_max_deg = 30
  EXPECT_EQ(field_of(sc), "initial.attitude_deg");
  sc = {};
  sc.reference.psi_deg = 1e20;
  EXPECT_EQ(field_of(sc), "reference.psi_deg");
  sc = {};
  sc.control.gate.position = 0.0;
  EXPECT_EQ(field_of(sc), "control.gate.position");
  sc = {};
  sc.sim.record_every = 0;
  EXPECT_EQ(field_of(sc), "sim.record_every");

  qf::FormationScenario<double> fs;
  fs.leader.trajectory = "circle";
  fs.leader.angular_rate = 1e200;  // derivatives overflow
  EXPECT_EQ(field_of(fs), "leader.angular_rate");
  fs.leader.angular_rate = 0.4;
  EXPECT_EQ(field_of(fs), "valid");
  fs.leader.trajectory = "waypoints";
  fs.leader.waypoints = {{0.0, 0.0, 0.0, 0.0}, {1e-3, 100.0, 0.0, 0.0}};  // 1e5 m/s
  EXPECT_EQ(field_of(fs), "leader.waypoints");
  fs = {};
  fs.vehicles[1].psi_deg = 1e20;
  EXPECT_EQ(field_of(fs), "vehicles[1].psi_deg");
}

// ---- sim.record_every, and a run stopped by its caller -------------------------------------------------------

TEST(Records, RecordEveryKeepsEveryKthRowAndTheLast) {
  qf::TrackingScenario<double> sc;
  sc.sim.duration = 1.05;  // N = 105
  sc.sim.record_every = 10;
  ASSERT_FALSE(sc.validate());
  const auto rec = qf::simulate_tracking(sc);
  ASSERT_EQ(rec.rows, 12);  // k = 0, 10, ..., 100 and the last, 105
  for (long r = 0; r < 11; ++r) EXPECT_NEAR(rec.t(r), 0.1 * double(r), 1e-12);
  EXPECT_NEAR(rec.t(11), 1.05, 1e-12);
  qf::TrackingScenario<double> every = sc;
  every.sim.record_every = 1;
  const auto full = qf::simulate_tracking(every);
  EXPECT_EQ(rec.state.row(5), full.state.row(50));  // the same run, fewer rows
  EXPECT_EQ(rec.state.row(11), full.state.row(105));

  qf::FormationScenario<double> fs;
  fs.sim.duration = 1.0;
  fs.sim.record_every = 25;
  const auto frec = qf::simulate_formation(fs);
  EXPECT_EQ(frec.rows, 5);
  EXPECT_NEAR(frec.t(4), 1.0, 1e-12);
}

TEST(Records, ARunStoppedByItsCallerEndsEarlyAndSaysSo) {
  qf::TrackingScenario<double> sc;
  const std::atomic<bool> stop{true};
  const auto rec = qf::simulate_tracking(sc, &stop);
  EXPECT_TRUE(rec.cancelled);
  EXPECT_EQ(rec.rows, 0);
  std::atomic<int> ran{0};
  qf::parallel_for(8, 2, [&](std::size_t) { ++ran; }, &stop);
  EXPECT_EQ(ran.load(), 0);
  const auto whole = qf::simulate_tracking(sc);
  EXPECT_FALSE(whole.cancelled);
}
