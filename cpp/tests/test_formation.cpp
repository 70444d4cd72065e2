// Formation layer: relative motion (eq 1-3, 7, erratum 4), the pair controller (eq 8-12), eq 13, the link,
// the schedule, leader selection, and Simulation 2 closed in C++.
#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <string>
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
#include "quadform/sim/presets.hpp"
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

// formation.period (not in the paper, whose Table 2 has no sample period): a whole multiple or divisor of the
// control period; the observers are judged at the station's period, not the vehicles'.
TEST(FormationParams, PeriodIsAWholeMultipleOrDivisorOfTheControlPeriod) {
  qf::FormationParams<double> p;
  p.beta_1.setConstant(30.0);
  for (double period : {0.0, 0.01, 0.02, 0.05, 0.005, 0.0025, 0.01 / 3.0, 0.0001}) {
    p.period = period;
    EXPECT_FALSE(p.validate(0.01)) << period;
  }
  for (double period : {0.015, 0.0075, 0.013, -0.01, std::nan(""), HUGE_VAL, 1e-12, 0.01 / 200.0}) {
    p.period = period;
    const auto err = p.validate(0.01);
    ASSERT_TRUE(err) << period;
    EXPECT_EQ(err->field, "period") << period;
    EXPECT_NE(err->message.find("h = 0.01"), std::string::npos) << err->message;
  }
  p.period = 0.05;
  EXPECT_EQ(p.rate(0.01).vehicle_steps, 5);
  EXPECT_EQ(p.rate(0.01).station_steps, 1);
  EXPECT_DOUBLE_EQ(p.station_period(0.01), 0.05);
  p.period = 0.01 / 3.0;
  EXPECT_EQ(p.rate(0.01).vehicle_steps, 1);
  EXPECT_EQ(p.rate(0.01).station_steps, 3);
  p.period = 0.0;
  EXPECT_DOUBLE_EQ(p.station_period(0.01), 0.01);
  EXPECT_EQ(p.rate(0.01).vehicle_steps, 1);
  EXPECT_EQ(p.rate(0.01).station_steps, 1);
}

TEST(FormationParams, ObserversAreCheckedAtTheStationsPeriod) {
  qf::FormationParams<double> paper;  // Table 2: beta_1 = 200, td_h0 = 0.05
  paper.period = 0.005;               // h beta_1 = 1: the closed internal loop is inside the unit circle
  EXPECT_FALSE(paper.validate(0.01));
  EXPECT_LT(std::abs(paper.internal_loop_multiplier(0, paper.station_period(0.01))), 1.0);
  paper.period = 0.02;  // h beta_1 = 4: the observer alone is unstable at the station's period
  auto err = paper.validate(0.01);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "beta_1");
  EXPECT_NE(err->message.find("0.02"), std::string::npos) << err->message;
  qf::FormationParams<double> slow;
  slow.beta_1.setConstant(30.0);
  slow.period = 0.1;  // td_h0 = 0.05 < the station's period
  err = slow.validate(0.01);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "td_h0");
  EXPECT_NE(err->message.find("0.1"), std::string::npos) << err->message;
}

TEST(PairController, PredictorAddsTauTimesTheRate) {
  qf::FormationParams<double> p;
  p.beta_1.setConstant(30.0);
  qf::PairController<double> with, without;
  with.configure(p, 0.01, 0.15);
  p.predictor = "none";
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

// formation.acceleration_feedforward (not in the paper): "derivative" is d/dt of eq 12's u, x2 + tau a;
// "rate" leaves out tau a (the TD's bang-bang second derivative); "none" sends no acceleration. u is the same.
TEST(PairController, AccelerationFeedforwardModes) {
  qf::FormationParams<double> p;
  p.beta_1.setConstant(30.0);
  qf::PairController<double> derivative, rate, none;
  derivative.configure(p, 0.01, 0.15);
  p.acceleration_feedforward = "rate";
  rate.configure(p, 0.01, 0.15);
  p.acceleration_feedforward = "none";
  none.configure(p, 0.01, 0.15);
  const qf::Vector4<double> ref = qf::Vector4<double>::Zero();  // a follower held in its slot
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  qf::Vector4<double> lam = qf::Vector4<double>::Zero();
  for (auto* c : {&derivative, &rate, &none}) c->reset(lam);
  double spread_derivative = 0.0, spread_rate = 0.0;
  for (int k = 0; k < 400; ++k) {
    for (int c = 0; c < 4; ++c) lam(c) = noise(rng);  // the station's noise on a follower held in place
    const auto d = derivative.step(lam, ref), r = rate.step(lam, ref), n = none.step(lam, ref);
    EXPECT_EQ(d.u, r.u);
    EXPECT_EQ(d.u, n.u);
    EXPECT_EQ(n.u_rate, qf::Vector4<double>::Zero());
    if (k >= 200) {
      spread_derivative = std::max(spread_derivative, d.u_rate.head<3>().cwiseAbs().maxCoeff());
      spread_rate = std::max(spread_rate, r.u_rate.head<3>().cwiseAbs().maxCoeff());
    }
  }
  // 1 cm of noise alone: the derivative's tau a (a bang-bang within +-td_r) sends over 1 m/s^2 (measured
  // 1.3); the rate stays below 0.5 (measured 0.19).
  EXPECT_GT(spread_derivative, 1.0);
  EXPECT_LT(spread_rate, 0.5);
  p.acceleration_feedforward = "jerk";
  const auto err = p.validate(0.01);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "acceleration_feedforward");
  p.acceleration_feedforward = "rate";
  p.leader_feedforward = "true";
  ASSERT_TRUE(p.validate(0.01));
  EXPECT_EQ(p.validate(0.01)->field, "leader_feedforward");
}

// formation.leader_feedforward: the known part g of eq 7's f is cancelled in law (9) and fed to the ESO, so
// the ESO sees the same input as without it (on a step from the same state) and U differs by exactly -g.
TEST(PairController, KnownPartOfFIsCancelledAndFedToTheEso) {
  qf::FormationParams<double> p;
  p.beta_1.setConstant(30.0);
  qf::PairController<double> plain, known;
  plain.configure(p, 0.01, 0.15);
  known.configure(p, 0.01, 0.15);
  const qf::Vector4<double> lam(1.0, -2.0, 0.5, 0.1), ref(0.0, -3.0, 1.0, 0.0), g(-0.3, 0.4, -0.2, 0.05);
  plain.reset(lam);
  known.reset(lam);
  const auto a = plain.step(lam, ref);
  const auto b = known.step(lam, ref, g);
  EXPECT_LT((b.virtual_control - (a.virtual_control - g)).norm(), 1e-15);
  for (int c = 0; c < 4; ++c) {
    EXPECT_NEAR(known.eso(c).z1(), plain.eso(c).z1(), 1e-15) << c;  // fed U + g: the same as U without g
  }
  // A follower whose lambda' = g + u (f fully known): the ESO's disturbance estimate stays zero.
  qf::Vector4<double> l = lam;
  for (int k = 0; k < 2000; ++k) {
    const auto out = known.step(l, ref, g);
    l += 0.01 * (g + out.virtual_control);
  }
  EXPECT_LT(known.disturbance_estimate().norm(), 1e-9);
  EXPECT_LT((l - ref).head<3>().norm(), 0.01);
  qf::Vector4<double> bad = g;
  bad(1) = std::nan("");
  EXPECT_FALSE(known.step(l, ref, bad).valid);
}

// formation.predictor = "smith" (not in the paper) on the model the pair controller is designed for, eq 7
// with a constant f and the command acting n = 50 samples (0.5 s) late: it settles with no overshoot, where
// eq 12's predictor is left oscillating and no compensation overshoots by a third of a metre.
// Measured (worst |lambda - lambda_ref| over the last 10 s; largest excursion past lambda_ref over x, y, z):
// smith 0 / 0.0005 m, paper 0.060 / 0.111 m, none 0.037 / 0.371 m.
TEST(PairController, SmithPredictorSettlesALongDelay) {
  const double h = 0.01, tau = 0.5;
  const int n = 50;
  const qf::Vector4<double> ref(2.0, -1.0, 0.5, 0.2), d(0.1, -0.05, 0.02, 0.0);
  const auto run = [&](const char* predictor) {
    qf::FormationParams<double> p;
    p.beta_1.setConstant(30.0);
    p.k.setConstant(0.8);
    p.predictor = predictor;
    p.acceleration_feedforward = "rate";
    EXPECT_FALSE(p.validate(h));
    qf::PairController<double> c;
    c.configure(p, h, tau);
    qf::Vector4<double> lam = qf::Vector4<double>::Zero();
    c.reset(lam);
    std::vector<qf::Vector4<double>> flying(n, qf::Vector4<double>::Zero());  // the link
    double late = 0.0, past = 0.0;
    for (int k = 0; k < 3000; ++k) {
      const auto out = c.step(lam, ref);
      EXPECT_TRUE(out.valid);
      const qf::Vector4<double> acting = flying[static_cast<std::size_t>(k % n)];
      flying[static_cast<std::size_t>(k % n)] = out.u;
      lam += h * (d + acting);
      for (int a = 0; a < 3; ++a) {
        const double e = lam(a) - ref(a);
        past = std::max(past, ref(a) > 0 ? e : -e);
        if (k >= 2000) late = std::max(late, std::abs(e));
      }
    }
    return std::make_pair(late, past);
  };
  const auto [smith_late, smith_past] = run("smith");
  const auto [paper_late, paper_past] = run("paper");
  const auto [none_late, none_past] = run("none");
  EXPECT_LT(smith_late, 1e-4);
  EXPECT_LT(smith_past, 0.005);
  EXPECT_GT(paper_late, 0.02);
  EXPECT_GT(none_past, 0.2);
  qf::FormationParams<double> p;
  p.predictor = "smyth";
  ASSERT_TRUE(p.validate(h));
  EXPECT_EQ(p.validate(h)->field, "predictor");
}

// "smith" with no delay: nothing in flight, the ESO fed this step's u; after a reset the store holds the
// reset's command, so a controller reset with the command it was sending goes on without a jump.
TEST(PairController, SmithPredictorWithoutDelayAndAfterAReset) {
  qf::FormationParams<double> p;
  p.beta_1.setConstant(30.0);
  p.predictor = "smith";
  qf::PairController<double> c, again;
  c.configure(p, 0.01, 0.0);
  const qf::Vector4<double> lam(0.5, 0.0, -0.2, 0.0), ref = qf::Vector4<double>::Zero();
  c.reset(lam);
  const auto out = c.step(lam, ref);
  // s1 after the step: s1 + h(-beta_1 (s1 - lambda) + u + s2) with s1 = lambda, s2 = 0: lambda + h u.
  for (int a = 0; a < 4; ++a) EXPECT_NEAR(c.eso(a).z1(), lam(a) + 0.01 * out.u(a), 1e-15) << a;
  again.configure(p, 0.01, 0.3);
  const qf::Vector4<double> command(0.2, -0.1, 0.05, 0.0);
  again.reset(lam, command);
  const auto first = again.step(lam, ref);
  // Predicted 30 samples ahead with the command in flight: the law sees lambda + 0.3 command.
  qf::FormationParams<double> q = p;
  q.predictor = "none";
  qf::PairController<double> plain;
  plain.configure(q, 0.01, 0.3);
  plain.reset(lam + 0.3 * command, command);
  EXPECT_LT((first.virtual_control - plain.step(lam + 0.3 * command, ref).virtual_control).norm(), 1e-12);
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

// The ring of a link starts on what one send and one receipt per step can keep in flight and grows when a
// caller keeps more (comm/link.hpp): against a model of the link with no buffer limit at all (every packet
// kept, delivered at its arrival step, the newest by stamp taken), with jitter that reorders the packets and
// with three packets sent per step, the packet taken at every step is the same; a copy made in flight goes on
// as the original does.
TEST(Link, ItsRingLosesNothingThatAnUnlimitedBufferWouldDeliver) {
  struct Case {
    double tau, jitter;
    int sends;  // per step
  };
  for (const Case& c : {Case{0.0, 0.0, 1}, Case{0.15, 0.0, 1}, Case{0.05, 0.3, 1}, Case{0.0, 0.07, 1},
                        Case{0.3, 2.2, 1}, Case{0.15, 0.0, 3}, Case{0.05, 0.3, 3}}) {
    const double h = 0.01;
    qf::LinkParams<double> faults;
    faults.jitter_max = c.jitter;
    qf::Link<double> link;
    ASSERT_FALSE(link.configure(c.tau, h, faults, 11));
    EXPECT_EQ(link.ring_slots(), std::min(256L, qf::delay_steps(c.tau + c.jitter, h) + 2));
    std::mt19937_64 rng(11);  // the link's own draws: one uniform per packet sent with jitter
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<std::pair<long, double>> flight;  // (arrival, stamp) of every packet not yet delivered
    bool have = false;
    double newest = 0.0;
    qf::ReferencePacket<double> got, got_copy;
    std::optional<qf::Link<double>> copy;
    const auto where = [&](long k) {
      return "tau " + std::to_string(c.tau) + " jitter " + std::to_string(c.jitter) + " sends " +
             std::to_string(c.sends) + " k " + std::to_string(k);
    };
    for (long k = 0; k < 3000; ++k) {
      for (int j = 0; j < c.sends; ++j) {
        qf::ReferencePacket<double> p;
        p.stamp = h * double(k) + 1e-4 * double(j);
        p.position << double(k), double(j), 0.0;
        link.send(p, k);
        if (copy) copy->send(p, k);
        const double delay = c.jitter > 0 ? c.tau + c.jitter * u(rng) : c.tau;
        flight.emplace_back(k + qf::delay_steps(delay, h), p.stamp);
      }
      bool model_got = false;
      for (auto it = flight.begin(); it != flight.end();) {
        if (it->first > k) {
          ++it;
          continue;
        }
        if (!have || it->second > newest) {
          newest = it->second;
          have = model_got = true;
        }
        it = flight.erase(it);
      }
      ASSERT_EQ(link.receive(k, got), model_got) << where(k);
      if (have) {
        ASSERT_EQ(got.stamp, newest) << where(k);
      }
      if (copy) {
        ASSERT_EQ(copy->receive(k, got_copy), model_got) << "the copy, " << where(k);
        if (have) {
          ASSERT_EQ(got_copy.stamp, newest) << "the copy, " << where(k);
        }
      }
      if (k == 1234) {
        copy.emplace(link);
        got_copy = got;
      }
    }
    if (c.sends > 1) {
      EXPECT_EQ(link.ring_slots(), 256) << "the ring grew";
    }
  }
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

// leader.yaw = "along_path" (not in the paper): the heading of the horizontal velocity, continuous in t.
TEST(Trajectory, YawAlongThePath) {
  const double pi = 3.141592653589793;
  qf::LeaderTrajectory<double> tr;
  tr.yaw = "along_path";
  ASSERT_FALSE(tr.validate());
  EXPECT_NEAR(tr.sample(3.0).yaw, std::atan2(0.4, 0.3), 1e-15);  // the ramp's heading
  tr.psi_deg = 90.0;                                              // an offset to it
  EXPECT_NEAR(tr.sample(3.0).yaw, std::atan2(0.4, 0.3) + pi / 2, 1e-12);
  tr.psi_deg = 0.0;
  tr.trajectory = "circle";
  for (double w : {0.4, -0.4}) {
    tr.angular_rate = w;
    double last = tr.sample(0.0).yaw;
    for (double t = 0.5; t <= 40.0; t += 0.5) {
      const auto p = tr.sample(t);
      // Along the velocity, and continuous: 0.5 s at 0.4 rad/s turns 0.2 rad, never a 2 pi jump.
      EXPECT_NEAR(std::cos(p.yaw), p.velocity(0) / p.velocity.norm(), 1e-12) << w << " " << t;
      EXPECT_NEAR(std::sin(p.yaw), p.velocity(1) / p.velocity.norm(), 1e-12) << w << " " << t;
      EXPECT_NEAR(p.yaw - last, 0.5 * w, 1e-12);
      EXPECT_EQ(p.yaw_rate, w);
      last = p.yaw;
    }
  }
  tr.trajectory = "waypoints";
  // up (no horizontal motion), east, north, back south-west past the start, up again, then held.
  tr.waypoints = {{0, 0, 0, 0}, {2, 0, 0, 2}, {4, 2, 0, 2}, {6, 2, 2, 2}, {8, 0, -1, 2}, {10, 0, -1, 4}};
  ASSERT_FALSE(tr.validate());
  const double east = 0.0, north = pi / 2, back = north + std::remainder(std::atan2(-3.0, -2.0) - north, 2 * pi);
  const std::pair<double, double> expected[] = {{1.0, east}, {3.0, east}, {5.0, north}, {7.0, back},
                                                 {9.0, back}, {20.0, back}};
  for (const auto& [t, heading] : expected) EXPECT_NEAR(tr.sample(t).yaw, heading, 1e-12) << t;
  EXPECT_GT(back, pi);  // north then south-west: the short way is on through west (+2.55 rad), not back through east
  tr.yaw = "sideways";
  EXPECT_EQ(tr.validate()->field, "yaw");
  tr.yaw = "constant";
  tr.psi_deg = 30.0;
  EXPECT_NEAR(tr.sample(5.0).yaw, pi / 6, 1e-15);
  EXPECT_EQ(tr.sample(5.0).yaw_rate, 0.0);
}


TEST(Simulation2, PaperPresetDivergesAsItsInternalLoopPredicts) {
  const qf::FormationScenario<double> sc;
  ASSERT_FALSE(sc.validate());
  const auto rec = qf::simulate_formation(sc);
  EXPECT_TRUE(rec.diverged);
  EXPECT_EQ(rec.rows, rec.t.size());
}

TEST(Simulation2, TunedFormsEveryFormation) {
  const auto sc = qf::presets::formation_tuned();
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
  auto sc = qf::presets::formation_tuned();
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

// formation.period = 5 h: the station steps and sends every fifth control period, so a follower's reference
// velocity (held between packets) changes only at steps k = 5 j + n_i (n_i = 15 and 10 samples of delay).
TEST(Simulation2, ASlowerGroundStationSendsEveryMthStep) {
  auto sc = qf::presets::formation_tuned();
  sc.formation.period = 0.05;
  ASSERT_FALSE(sc.validate());
  const auto rec = qf::simulate_formation(sc);
  ASSERT_FALSE(rec.diverged);
  for (int i = 1; i < 3; ++i) {
    long changes = 0;
    for (long k = 1; k < rec.rows; ++k) {
      const bool changed = rec.reference(k, 12 * i + qf::kU) != rec.reference(k - 1, 12 * i + qf::kU);
      changes += changed ? 1 : 0;
      if (changed) {
        EXPECT_EQ(k % 5, 0) << "vehicle " << i + 1 << " step " << k;
      }
    }
    EXPECT_GT(changes, 100) << i;
  }
  for (double t_check : {29.9, 50.0}) {  // and it still forms (the formation errors at the switch ends)
    const long k = std::lround(t_check / 0.01);
    for (int i = 1; i < 3; ++i) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(rec.lambda(k, 4 * i + c), rec.lambda_ref(k, 4 * i + c), 0.05) << t_check << " " << i << " " << c;
      }
    }
  }
}

// formation.period = h / 2: two station steps per control period (the second on the same reports, with its
// own noise draws); not the same run as at h, and it forms.
TEST(Simulation2, AFasterGroundStationStepsTwicePerControlPeriod) {
  auto sc = qf::presets::formation_tuned();
  const auto at_h = qf::simulate_formation(sc);
  sc.formation.period = 0.005;
  ASSERT_FALSE(sc.validate());
  const auto rec = qf::simulate_formation(sc);
  ASSERT_FALSE(rec.diverged);
  EXPECT_GT((rec.reference - at_h.reference).cwiseAbs().maxCoeff(), 1e-6);
  const long k = rec.rows - 1;
  for (int i = 1; i < 3; ++i) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(rec.lambda(k, 4 * i + c), rec.lambda_ref(k, 4 * i + c), 0.02) << i << c;
  }
}

// With a slower station the leader fails (holds) at its step, and the station hands over at its next step.
TEST(Simulation2, ASlowerGroundStationLearnsOfTheFailureAtItsNextStep) {
  auto sc = qf::presets::formation_tuned();
  sc.formation.period = 0.05;
  sc.events.leader_failure_at = 20.02;
  const auto rec = qf::simulate_formation(sc);
  ASSERT_FALSE(rec.diverged);
  EXPECT_DOUBLE_EQ(rec.failed_at, 20.02);
  EXPECT_EQ(rec.new_leader, 1);
  EXPECT_EQ(rec.leader(2004), 0);
  EXPECT_EQ(rec.leader(2005), 1);
  // The failed leader holds from 20.02 s: its reference stops moving there.
  EXPECT_EQ(rec.reference(2003, 0), rec.reference(2100, 0));
  EXPECT_NE(rec.reference(2001, 0), rec.reference(2002, 0));
}

// formation.leader_yaw_rate_max_deg: a leader starting at 10 deg on a circle whose path heads at 90 deg turns its
// yaw reference at the limit (60 deg/s) until it meets the path's, then follows the path's (0.4 rad/s, under
// the limit).
TEST(Simulation2, TheLeadersYawReferenceTurnsNoFasterThanTheLimit) {
  auto sc = qf::presets::formation_tuned();
  sc.leader.trajectory = "circle";
  sc.leader.radius = 5.0;
  sc.leader.angular_rate = 0.4;
  sc.leader.center = qf::Vector3<double>(-5.0, 0.0, 2.0);
  sc.leader.yaw = "along_path";
  sc.sim.duration = 8.0;
  const auto free_turn = qf::simulate_formation(sc);
  EXPECT_NEAR(free_turn.reference(0, qf::kPsi), M_PI / 2, 1e-12);  // off: the path's heading from the start
  sc.formation.leader_yaw_rate_max_deg = 60.0;
  ASSERT_FALSE(sc.validate());
  const auto rec = qf::simulate_formation(sc);
  ASSERT_FALSE(rec.diverged);
  const double step = qf::deg_to_rad(60.0) * 0.01;
  EXPECT_NEAR(rec.reference(0, qf::kPsi), qf::deg_to_rad(10.0) + step, 1e-12);
  for (long k = 1; k < rec.rows; ++k) {
    ASSERT_LE(std::abs(rec.reference(k, qf::kPsi) - rec.reference(k - 1, qf::kPsi)), step + 1e-12) << k;
  }
  // 80 deg at 60 deg/s, the path turning at 0.4 rad/s (22.9 deg/s) meanwhile: met after about 2.2 s, then the
  // path's.
  const long late = rec.rows - 1;
  EXPECT_NEAR(rec.reference(late, qf::kPsi), 0.4 * rec.t(late) + M_PI / 2, 1e-9);
  EXPECT_NEAR(rec.reference(late, qf::kR), 0.4, 1e-12);
  EXPECT_NEAR(rec.reference(100, qf::kR), qf::deg_to_rad(60.0), 1e-12);
  sc.formation.leader_yaw_rate_max_deg = 0.0;
  const auto err = sc.validate();
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "formation.leader_yaw_rate_max_deg");
}

TEST(Simulation2, AGroundStationSlowerThanTheFailsafeIsRefused) {
  auto sc = qf::presets::formation_tuned();
  sc.formation.period = 0.05;
  sc.link.failsafe_timeout = 0.05;
  const auto err = sc.validate();
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "formation.period");
  EXPECT_NE(err->message.find("failsafe_timeout = 0.05"), std::string::npos) << err->message;
  sc.link.failsafe_timeout = 0.06;
  EXPECT_FALSE(sc.validate());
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
  std::vector<qf::FormationScenario<double>> scs(4, qf::presets::formation_tuned());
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
