// One vehicle of either simulation (docs/algorithm.md section 6): the true plant it is, the wind it meets,
// its onboard sensors, its tracking controller (designed for the nominal `[plant]`), and its link receiver.
// The controller only ever reads the sensors.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include "quadform/comm/receiver.hpp"
#include "quadform/control/tracking_controller.hpp"
#include "quadform/detail/random.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/plant/gust.hpp"
#include "quadform/plant/sensors.hpp"
#include "quadform/plant/true_plant.hpp"
#include "quadform/plant/truth.hpp"
#include "quadform/plant/wind.hpp"

namespace quadform {

/// What a vehicle meets besides its controller: the truth it is drawn from, the wind, the gust, its sensors.
template <typename Scalar>
struct VehicleWorld {
  TruthParams<Scalar> truth{};
  WindParams<Scalar> wind{};
  SensorParams<Scalar> sensors{};
  GustParams<Scalar> gust{};

  /// The sections `truth`, `wind`, `sensors` (fields by their dotted paths) and what only makes sense
  /// together, at control period h. (`disturbance` is the scenario's own section.)
  Validation validate(Scalar h) const {
    detail::Checker c;
    c.nested("truth", truth.validate()).nested("wind", wind.validate()).nested("sensors", sensors.validate());
    if (!c.ok() || wind.kind() == WindModel::kNone) return c.result();
    c.require((truth.drag.array() > Scalar(0)).any(), "wind.model", [&] {
      return "= \"" + wind.model + "\" has no effect with truth.drag = [0, 0, 0]: the wind acts only through the "
             "drag; set truth.drag (e.g. [0.1, 0.1, 0.1])";
    });
    if (wind.kind() == WindModel::kDryden) {
      // The discrete filters (docs/algorithm.md section 6) hold their variance to 3 % while h V / L_w <= 0.1.
      const double ratio = double(h) * std::max(double(wind.mean.norm()), 1.0) / double(wind.altitude);
      c.require(ratio <= 0.1, "wind.mean", [&] {
        return "is too fast for the Dryden filters at this altitude and period: h max(|mean|, 1) / altitude = " +
               detail::num(ratio) + ", allowed <= 0.1 (raise wind.altitude, or lower |wind.mean| or "
               "sim.control_period)";
      });
    }
    return c.result();
  }

  /// [rad] the shift of vehicle `index`'s square wave in a run seeded by `seed` (0: the common gust).
  Scalar gust_phase(long long seed, std::size_t index) const noexcept {
    if (!gust.independent) return Scalar(0);
    return Scalar(6.283185307179586 *
                  detail::vehicle_stream(seed, index, detail::VehiclePurpose::kGustPhase).uniform());
  }
};

template <typename Scalar>
class Vehicle {
 public:
  /// Set-up: vehicle `index` (0-based) of a run seeded by `seed`; the controller is configured for the nominal
  /// `plant`, the true plant drawn from `world.truth`; after `failsafe_timeout` [s] of silence the receiver
  /// holds. Keeps the previous configuration and returns the error if the controller's parameters,
  /// `world` (at h) or `failsafe_timeout` are invalid.
  Validation configure(const QuadrotorParams<Scalar>& plant, const TrackingControllerParams<Scalar>& control, Scalar h,
                       const VehicleWorld<Scalar>& world, long long seed, std::size_t index,
                       Scalar failsafe_timeout = Scalar(0.5)) {
    using detail::VehiclePurpose;
    detail::Checker check;
    check.adopt(TrackingController<Scalar>::validate(plant, control, h));
    if (check.ok()) check.adopt(world.validate(h));
    check.positive_or_off("failsafe_timeout", failsafe_timeout);
    if (!check.ok()) return check.result();
    ctrl_.configure(plant, control, h);
    const Scalar phase = world.gust_phase(seed, index);
    // Each part's own check passes after the ones above (a truth drawn from a valid world is physical); were
    // one to fail, its error is returned, not a part silently left as it was.
    check.nested("truth", plant_.configure(draw_vehicle_truth(plant, world.truth, seed, index), world.gust, phase));
    check.nested("wind", wind_.configure(world.wind, detail::vehicle_stream(seed, index, VehiclePurpose::kWind), h));
    check.nested("sensors",
                 sensors_.configure(world.sensors, detail::vehicle_stream(seed, index, VehiclePurpose::kSensors)));
    check.adopt(receiver_.configure(failsafe_timeout));
    return check.result();
  }

  /// Put down at `s0` (true state); the controller starts from it; the receiver holds it until a packet comes.
  void reset(const State12<Scalar>& s0) noexcept {
    plant_.reset(s0);
    ctrl_.reset(s0);
    wind_.reset();
    sensors_.reset();
    receiver_.reset(s0.template head<3>(), s0(kPsi));
    measured_ = s0;
  }

  /// The sensors read the true state: what the controller (and the ground station) will see this step.
  const State12<Scalar>& sense() noexcept {
    measured_ = sensors_.measure(plant_.state());
    return measured_;
  }

  /// The controller steps on the measurement.
  TrackingOutput<Scalar> control(const TrackingSetpoint<Scalar>& sp) noexcept { return ctrl_.step(measured_, sp); }

  /// The true plant flies the command from t over `period`, in this period's wind; the wind then moves on.
  void fly(const RotorSpeeds<Scalar>& command, Scalar t, Scalar period, int substeps) noexcept {
    plant_.advance(command, t, period, substeps, wind_.velocity());
    wind_.advance();
  }

  const State12<Scalar>& state() const noexcept { return plant_.state(); }
  const State12<Scalar>& measured() const noexcept { return measured_; }
  const TrackingController<Scalar>& controller() const noexcept { return ctrl_; }
  const TruePlant<Scalar>& plant() const noexcept { return plant_; }
  Receiver<Scalar>& receiver() noexcept { return receiver_; }
  const Receiver<Scalar>& receiver() const noexcept { return receiver_; }

 private:
  TruePlant<Scalar> plant_{};
  Wind<Scalar> wind_{};
  Sensors<Scalar> sensors_{};
  TrackingController<Scalar> ctrl_{};
  Receiver<Scalar> receiver_{};
  State12<Scalar> measured_{State12<Scalar>::Zero()};
};

}  // namespace quadform
