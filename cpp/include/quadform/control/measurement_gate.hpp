// The tracking controller's measurement gate (docs/algorithm.md section 3, step 0; not in the paper): a
// measured component whose innovation against a one-step model prediction is beyond its gate is replaced by
// the prediction, so that one wild sample cannot poison the observers or the laws.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "quadform/control/inner_loop.hpp"
#include "quadform/control/outer_loop.hpp"
#include "quadform/control/tracking_params.hpp"
#include "quadform/detail/attitude_trig.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

/// What the gate made of one measurement.
template <typename Scalar>
struct GatedMeasurement {
  State12<Scalar> used{State12<Scalar>::Zero()};  ///< the state the controller uses this step
  std::uint16_t rejected{0};  ///< bit i: component i was replaced by its prediction
  bool reinitialise{false};   ///< a component was accepted after reinit_after rejections in a row
};

template <typename Scalar>
class MeasurementGate {
 public:
  /// Keeps the previous configuration and returns the error if `p`, `plant` or h is invalid.
  Validation configure(const GateParams<Scalar>& p, const QuadrotorParams<Scalar>& plant, Scalar h) {
    detail::Checker check;
    check.adopt(p.validate()).nested("plant", plant.validate()).positive("h", h);
    if (!check.ok()) return check.result();
    plant_ = plant;
    h_ = h;
    reinit_after_ = p.reinit_after;
    for (int a = 0; a < 3; ++a) {
      gate_(kX + a) = p.position;
      gate_(kU + a) = h * p.acceleration;
      gate_(kPhi + a) = deg_to_rad(p.angle_deg);
      gate_(kP + a) = h * deg_to_rad(p.angular_acceleration_deg);
    }
    return std::nullopt;
  }

  /// Starts at the initial state with the hover wrench applied and every count at 0.
  void reset(const State12<Scalar>& s0) noexcept {
    used_ = s0;
    trig_ = detail::AttitudeTrig<Scalar>(s0);
    applied_ << plant_.mass * plant_.gravity, Scalar(0), Scalar(0), Scalar(0);
    counts_.fill(0);
  }

  /// Step 0 for the finite measurement `s`.
  GatedMeasurement<Scalar> gate(const State12<Scalar>& s) noexcept {
    const State12<Scalar> pred = predict();
    GatedMeasurement<Scalar> g;
    g.used = s;
    for (int i = 0; i < kStateSize; ++i) {
      Scalar innovation = s(i) - pred(i);
      if (i == kPsi) innovation = wrap_angle(innovation);
      // A prediction that is not finite (a used state near overflow) gates nothing.
      if (!std::isfinite(pred(i)) || std::abs(innovation) <= gate_(i)) {
        counts_[i] = 0;
      } else if (counts_[i] >= reinit_after_) {
        counts_[i] = 0;
        g.reinitialise = true;
      } else {
        ++counts_[i];
        g.used(i) = pred(i);
        g.rejected = static_cast<std::uint16_t>(g.rejected | (1u << i));
      }
    }
    return g;
  }

  /// After a valid step: the state that was used (and its trigonometry) and the wrench that was applied.
  void commit(const State12<Scalar>& used, const detail::AttitudeTrig<Scalar>& trig,
              const Wrench<Scalar>& applied) noexcept {
    used_ = used;
    trig_ = trig;
    applied_ = applied;
  }

  /// The one-step prediction from the last used state and applied wrench (step 9's known inputs).
  State12<Scalar> predict() const noexcept {
    const Eigen::Matrix<Scalar, 2, 1> b_xy = OuterLoop<Scalar>::known_input(trig_, applied_(0), plant_.mass);
    const Wrench<Scalar> b = InnerLoop<Scalar>::known_inputs(used_, trig_, applied_, plant_);
    State12<Scalar> p;
    p.template segment<3>(kX) = used_.template segment<3>(kX) + h_ * used_.template segment<3>(kU);
    p(kU) = used_(kU) + h_ * b_xy(0);
    p(kV) = used_(kV) + h_ * b_xy(1);
    p(kW) = used_(kW) + h_ * b(0);
    p.template segment<3>(kPhi) = used_.template segment<3>(kPhi) + h_ * used_.template segment<3>(kP);
    p.template segment<3>(kP) = used_.template segment<3>(kP) + h_ * b.template tail<3>();
    return p;
  }

 private:
  QuadrotorParams<Scalar> plant_{};
  Scalar h_{Scalar(0.01)};
  int reinit_after_{20};
  State12<Scalar> gate_{State12<Scalar>::Constant(std::numeric_limits<Scalar>::infinity())};
  State12<Scalar> used_{State12<Scalar>::Zero()};
  detail::AttitudeTrig<Scalar> trig_{State12<Scalar>::Zero()};
  Wrench<Scalar> applied_{Wrench<Scalar>::Zero()};
  std::array<int, kStateSize> counts_{};
};

}  // namespace quadform
