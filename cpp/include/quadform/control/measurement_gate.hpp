// The tracking controller's measurement gate (docs/algorithm.md section 3, step 0; not in the paper): a
// measured component whose innovation against a one-step model prediction is beyond its gate is replaced by
// the prediction, so that one wild sample cannot poison the observers or the laws.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "quadform/control/inner_loop.hpp"
#include "quadform/control/outer_loop.hpp"
#include "quadform/control/tracking_params.hpp"
#include "quadform/detail/attitude_trig.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"
#include "quadform/simd/lanes.hpp"

namespace quadform {

/// What the gate made of one measurement.
template <typename Value>
struct GatedMeasurement {
  State12<Value> used{State12<Value>::Zero()};  ///< the state the controller uses this step
  simd::Bits<Value> rejected{};  ///< bit i: component i was replaced by its prediction
  simd::Mask<Value> reinitialise{false};  ///< a component was accepted after reinit_after rejections in a row
};

/// `Value` is the state's type: Scalar, or Lanes<N> for N vehicles with the same gates (simd/lanes.hpp).
template <typename Scalar, typename Value = Scalar>
class MeasurementGate {
  // A lane's count of rejections in a row: an int, or a double per lane (exact to 2^53).
  using Count = std::conditional_t<simd::kIsLanes<Value>, Value, int>;

 public:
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
  void reset(const State12<Value>& s0) noexcept {
    used_ = s0;
    trig_ = detail::AttitudeTrig<Value>(s0);
    applied_ << Value(plant_.mass * plant_.gravity), Value(Scalar(0)), Value(Scalar(0)), Value(Scalar(0));
    counts_.fill(Count(0));
  }

  /// Step 0 for the finite measurement `s`.
  GatedMeasurement<Value> gate(const State12<Value>& s) noexcept {
    const State12<Value> pred = predict();
    GatedMeasurement<Value> g;
    g.used = s;
    for (int i = 0; i < kStateSize; ++i) {
      Value innovation = s(i) - pred(i);
      if (i == kPsi) innovation = simd::wrap_angle(innovation);
      // A prediction that is not finite (a used state near overflow) gates nothing; one accepted after
      // reinit_after rejections in a row asks for re-initialisation; any other is replaced by the prediction.
      const simd::Mask<Value> accept = (!simd::isfinite(pred(i))) | (simd::abs(innovation) <= Value(gate_(i)));
      if (simd::all(accept)) {  // the common case: nothing replaced, no re-initialisation, the count back to 0
        counts_[i] = Count(0);
        continue;
      }
      const simd::Mask<Value> again = (!accept) & (counts_[i] >= Count(reinit_after_));
      const simd::Mask<Value> reject = (!accept) & (!again);
      counts_[i] = simd::select(reject, Count(counts_[i] + 1), Count(0));
      simd::assign_where(reject, g.used(i), pred(i));
      simd::set_bit(g.rejected, reject, i);
      g.reinitialise |= again;
    }
    return g;
  }

  /// After a valid step: the state that was used (and its trigonometry) and the wrench that was applied.
  void commit(const State12<Value>& used, const detail::AttitudeTrig<Value>& trig,
              const Wrench<Value>& applied) noexcept {
    used_ = used;
    trig_ = trig;
    applied_ = applied;
  }

  /// Where `m`, the state of `other` (a gate with the same parameters).
  void keep_where(const simd::Mask<Value>& m, const MeasurementGate& other) noexcept {
    simd::assign_where(m, used_, other.used_);
    simd::assign_where(m, trig_.sphi, other.trig_.sphi);
    simd::assign_where(m, trig_.cphi, other.trig_.cphi);
    simd::assign_where(m, trig_.sth, other.trig_.sth);
    simd::assign_where(m, trig_.cth, other.trig_.cth);
    simd::assign_where(m, trig_.spsi, other.trig_.spsi);
    simd::assign_where(m, trig_.cpsi, other.trig_.cpsi);
    simd::assign_where(m, applied_, other.applied_);
    for (int i = 0; i < kStateSize; ++i) simd::assign_where(m, counts_[i], other.counts_[i]);
  }

  /// The state used at the last valid step.
  const State12<Value>& last_used() const noexcept { return used_; }

  /// The one-step prediction from the last used state and applied wrench (step 9's known inputs).
  State12<Value> predict() const noexcept {
    const Eigen::Matrix<Value, 2, 1> b_xy =
        OuterLoop<Scalar, Value>::known_input(trig_, applied_(0), plant_.mass);
    const Wrench<Value> b = InnerLoop<Scalar, Value>::known_inputs(used_, trig_, applied_, plant_);
    State12<Value> p;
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
  State12<Value> used_{State12<Value>::Zero()};
  detail::AttitudeTrig<Value> trig_{State12<Value>::Zero()};
  Wrench<Value> applied_{Wrench<Value>::Zero()};
  std::array<Count, kStateSize> counts_{};
};

}  // namespace quadform
