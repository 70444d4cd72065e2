// The one configure() contract: every block's configure(...) takes its parameters and returns a Validation,
// empty when configured; with an error it names the field and the block goes on exactly as it was configured.
#include <vector>

#include <gtest/gtest.h>

#include "quadform/comm/link.hpp"
#include "quadform/comm/receiver.hpp"
#include "quadform/control/outer_loop.hpp"
#include "quadform/formation/ground_station.hpp"
#include "quadform/formation/pair_controller.hpp"
#include "quadform/plant/mixer.hpp"
#include "quadform/plant/true_plant.hpp"
#include "quadform/sim/presets.hpp"

namespace qf = quadform;

namespace {

// GIVEN a pair controller configured with the tuned gains WHEN configured again with a bad k or a negative
// delay THEN the error names the field and the controller steps exactly as its untouched copy does.
TEST(Configure, APairControllerKeepsItsConfigurationOnAnError) {
  const qf::PairControllerParams<double> good = qf::presets::formation_tuned().formation;
  qf::PairController<double> pc, copy;
  ASSERT_FALSE(pc.configure(good, 0.01, 0.15));
  ASSERT_FALSE(copy.configure(good, 0.01, 0.15));
  qf::PairControllerParams<double> bad = good;
  bad.k(2) = -1.0;
  const auto err = pc.configure(bad, 0.01, 0.15);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "k");
  const auto tau = pc.configure(good, 0.01, -0.1);
  ASSERT_TRUE(tau);
  EXPECT_EQ(tau->field, "tau");
  const qf::Vector4<double> lam(1.0, -2.0, 0.5, 0.1), ref(0.0, -1.0, 0.0, 0.0);
  pc.reset(lam);
  copy.reset(lam);
  for (int k = 0; k < 50; ++k) {
    const auto a = pc.step(lam, ref), b = copy.step(lam, ref);
    ASSERT_EQ(a.u, b.u) << "step " << k;
  }
}

// GIVEN FormationParams with the station at 50 ms WHEN a pair controller takes them at h = 10 ms THEN it is
// judged at its own period (td_h0 = 0.05 >= 0.01 passes), as it runs; the station judges the same
// parameters at 50 ms, where Table 2's beta_1 = 200 is unstable.
TEST(Configure, APairControllerIsJudgedAtItsOwnPeriodNotTheStations) {
  qf::FormationParams<double> p;
  p.period = 0.05;
  qf::PairController<double> pc;
  EXPECT_FALSE(pc.configure(p, 0.01, 0.0));
  const auto station = p.validate(0.01);
  ASSERT_TRUE(station);
  EXPECT_EQ(station->field, "beta_1");
}

TEST(Configure, AMixerKeepsItsMatrixAndTakesAVehicleTooHeavyToFly) {
  qf::Mixer<double> mixer;
  const qf::Mixer<double> copy;
  qf::QuadrotorParams<double> bad;
  bad.arm_length = -0.24;
  const auto err = mixer.configure(bad);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "arm_length");
  EXPECT_EQ(mixer.matrix(), copy.matrix());
  // Three times the mass: a controller cannot be designed for it (its rotors cannot carry it), but the truth
  // world draws such vehicles and the mixer and plant must fly them as they are.
  qf::QuadrotorParams<double> heavy;
  heavy.mass = 3.0;
  ASSERT_TRUE(heavy.validate());
  EXPECT_EQ(heavy.validate()->field, "rotor_speed_max");
  EXPECT_FALSE(heavy.validate_physical());
  EXPECT_FALSE(mixer.configure(heavy));
  qf::TruePlant<double> plant;
  qf::VehicleTruth<double> truth;
  truth.params = heavy;
  EXPECT_FALSE(plant.configure(truth, qf::GustParams<double>{}, 0.0));
  EXPECT_EQ(plant.truth().params.mass, 3.0);
  // A drawn vehicle's motor lag and drag have the ranges of the [truth] section, named alike.
  qf::VehicleTruth<double> draggy = truth;
  draggy.drag(1) = -0.1;
  const auto drag = plant.configure(draggy, qf::GustParams<double>{}, 0.0);
  ASSERT_TRUE(drag);
  EXPECT_EQ(drag->field, "drag[1]");
  draggy.drag(1) = 0.0;
  draggy.motor_time_constant = 2.0;
  const auto lag = plant.configure(draggy, qf::GustParams<double>{}, 0.0);
  ASSERT_TRUE(lag);
  EXPECT_EQ(lag->field, "motor_time_constant");
  EXPECT_EQ(plant.truth().motor_time_constant, 0.0);
}

TEST(Configure, ALinkAndAReceiverKeepTheirsOnAnError) {
  qf::Link<double> link;
  ASSERT_FALSE(link.configure(0.15, 0.01));
  qf::LinkParams<double> faults;
  faults.loss_probability = 1.0;
  const auto err = link.configure(0.15, 0.01, faults);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "loss_probability");
  EXPECT_EQ(link.delay_steps(), 15);
  const auto delay = link.configure(1e3, 0.01);
  ASSERT_TRUE(delay);
  EXPECT_EQ(delay->field, "delay");
  EXPECT_EQ(link.delay_steps(), 15);
  qf::Receiver<double> rx;
  const auto timeout = rx.configure(0.0);
  ASSERT_TRUE(timeout);
  EXPECT_EQ(timeout->field, "failsafe_timeout");
}

TEST(Configure, AnOuterLoopRefusesAnUnstableObserverByName) {
  qf::OuterLoop<double> outer;
  qf::OuterLoopParams<double> p;
  p.beta_01 = -1.0;
  const auto err = outer.configure(p, 0.01);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->field, "beta_01");
}

TEST(Configure, AGroundStationNeedsALeaderAndAFollowerAndAValidSchedule) {
  const auto sc = qf::presets::formation_tuned();
  qf::GroundStation<double> station;
  const auto one = station.configure(sc.formation, sc.leader, sc.schedule, sc.noise, {0.0}, 0.01, 1);
  ASSERT_TRUE(one);
  EXPECT_EQ(one->field, "vehicles");
  const auto bad_delay =
      station.configure(sc.formation, sc.leader, sc.schedule, sc.noise, {0.0, -0.1, 0.1}, 0.01, 1);
  ASSERT_TRUE(bad_delay);
  EXPECT_EQ(bad_delay->field, "delay");
  qf::FormationParams<double> bad = sc.formation;
  bad.reference_leash = 0.0;
  const auto leash = station.configure(bad, sc.leader, sc.schedule, sc.noise, {0.0, 0.15, 0.1}, 0.01, 1);
  ASSERT_TRUE(leash);
  EXPECT_EQ(leash->field, "formation.reference_leash");
  EXPECT_FALSE(station.configure(sc.formation, sc.leader, sc.schedule, sc.noise, {0.0, 0.15, 0.1}, 0.01, 1));
}

}  // namespace
