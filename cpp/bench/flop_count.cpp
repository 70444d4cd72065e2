// quadform_flop_count: the closed loop of bench_main.cpp's BM_ClosedLoopPerVehicle (mode `ideal`) or
// BM_ClosedLoopPerVehicleTruthWorld (mode `truth`) run for a given number of control periods, for an
// instrument to count (scripts/flops.sh: valgrind's lackey and callgrind, the run of 0 periods subtracted,
// divided by the periods). Built with -O2 -fno-tree-vectorize and EIGEN_DONT_VECTORIZE, so that each double
// operation of the library is one scalar instruction (a packed one could carry padding lanes).
//
//   quadform_flop_count ideal|truth [periods=3000] [vehicles=1] [effects=5]
//
// `effects` (truth only): the truth world's first that many effects (quadform_bench::with_truth_effects, the
// ladder of BM_TruthWorldLadder); 5, the default, is the whole truth world.
//
// With vehicles > 1, that many independent copies of the vehicle each step once per period in turn (a
// formation stepped step by step: each vehicle's state is cold when its step comes, for cachegrind to count
// the cache lines a vehicle-step touches). Prints the sizes of the per-vehicle objects and a checksum of the
// final states (so that nothing is optimised away).
#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <quadform/quadform.hpp>

#include "truth_world.hpp"

namespace qf = quadform;

namespace {

constexpr double kH = 0.01;  // control period of Table 1

/// One vehicle of the ideal closed loop: its own controller, plant and state (as a formation's vehicle).
struct IdealVehicle {
  qf::Quadrotor<double> plant;
  qf::TrackingController<double> ctrl;
  qf::State12<double> s;
};

qf::TrackingSetpoint<double> setpoint(const qf::TrackingScenario<double>& sc) {
  qf::TrackingSetpoint<double> sp;
  sp.position = sc.reference.position;
  sp.yaw = qf::deg_to_rad(sc.reference.psi_deg);
  return sp;
}

double ideal(long periods, std::size_t vehicles) {
  const qf::TrackingScenario<double> sc;
  if (auto err = sc.validate()) {
    std::fprintf(stderr, "invalid scenario: %s\n", err->what().c_str());
    std::exit(2);
  }
  const qf::State12<double> s0 = sc.initial.state();
  std::vector<IdealVehicle> v(vehicles, IdealVehicle{qf::Quadrotor<double>(sc.plant), {}, s0});
  for (auto& x : v) {
    x.ctrl.configure(sc.plant, sc.control, sc.sim.control_period);
    x.ctrl.reset(x.s);
  }
  const auto sp = setpoint(sc);
  std::printf("ideal: sizeof(Quadrotor) %zu + sizeof(TrackingController) %zu + sizeof(State12) %zu = %zu bytes\n",
              sizeof(qf::Quadrotor<double>), sizeof(qf::TrackingController<double>), sizeof(qf::State12<double>),
              sizeof(IdealVehicle));
  for (long k = 0; k < periods; ++k) {
    for (auto& x : v) {
      const auto out = x.ctrl.step(x.s, sp);
      x.plant.integrate(x.s, out.rotor_speed, double(k) * kH, kH, 1, sc.disturbance);
    }
  }
  double sum = 0.0;
  for (const auto& x : v) sum += x.s.sum();
  return sum;
}

double truth(long periods, std::size_t vehicles, int effects) {
  const auto sc = quadform_bench::with_truth_effects(qf::TrackingScenario<double>{}, effects);
  if (auto err = sc.validate()) {
    std::fprintf(stderr, "invalid scenario: %s\n", err->what().c_str());
    std::exit(2);
  }
  const qf::State12<double> s0 = sc.initial.state();
  std::vector<qf::Vehicle<double>> v(vehicles);
  for (auto& x : v) {
    if (auto err = x.configure(sc.plant, sc.control, sc.sim.control_period, sc.world(), sc.sim.seed, 0)) {
      std::fprintf(stderr, "vehicle: %s\n", err->what().c_str());
      std::exit(2);
    }
    x.reset(s0);
  }
  const auto sp = setpoint(sc);
  std::printf("truth: sizeof(Vehicle) %zu bytes\n", sizeof(qf::Vehicle<double>));
  for (long k = 0; k < periods; ++k) {
    for (auto& x : v) {
      x.sense();
      const auto out = x.control(sp);
      x.fly(out.rotor_speed, double(k) * kH, kH, 1);
    }
  }
  double sum = 0.0;
  for (const auto& x : v) sum += x.state().sum();
  return sum;
}

/// argv[i] as an integer in [lo, hi], or `fallback` when absent; false for anything else (text, a fraction, a
/// number out of range).
bool argument(int argc, char** argv, int i, long lo, long hi, long fallback, long* out) {
  if (argc <= i) {
    *out = fallback;
    return true;
  }
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(argv[i], &end, 10);
  if (end == argv[i] || *end != '\0' || errno == ERANGE || v < lo || v > hi) return false;
  *out = v;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const bool is_ideal = argc >= 2 && std::strcmp(argv[1], "ideal") == 0;
  const bool is_truth = argc >= 2 && std::strcmp(argv[1], "truth") == 0;
  long periods = 0, vehicles = 0, effects = 0;
  if (!(is_ideal || is_truth) || argc > (is_truth ? 5 : 4) ||
      !argument(argc, argv, 2, 0, 100000000, 3000, &periods) || !argument(argc, argv, 3, 1, 1000000, 1, &vehicles) ||
      !argument(argc, argv, 4, 0, quadform_bench::kTruthEffects, quadform_bench::kTruthEffects, &effects)) {
    std::fprintf(stderr, "usage: %s ideal [periods 0..1e8, default 3000] [vehicles 1..1e6, default 1] | truth "
                 "[periods] [vehicles] [effects 0..%d, default %d]\n", argv[0], quadform_bench::kTruthEffects,
                 quadform_bench::kTruthEffects);
    return 2;
  }
  const double sum = is_ideal ? ideal(periods, std::size_t(vehicles))
                              : truth(periods, std::size_t(vehicles), static_cast<int>(effects));
  if (is_ideal) {
    std::printf("ideal: %ld periods x %ld vehicles, checksum %.17g\n", periods, vehicles, sum);
  } else {
    std::printf("truth (effects %ld): %ld periods x %ld vehicles, checksum %.17g\n", effects, periods, vehicles, sum);
  }
  return 0;
}
