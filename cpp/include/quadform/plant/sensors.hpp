// A vehicle's onboard sensors (section `sensors`; docs/algorithm.md section 6): white, seeded noise on the
// 12 states the controller reads.
#pragma once

#include "quadform/detail/random.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

template <typename Scalar>
struct SensorParams {
  Scalar position_std{0};      ///< [m] [0, 100]
  Scalar velocity_std{0};      ///< [m/s] [0, 100]
  Scalar attitude_std_deg{0};  ///< [deg] on phi, theta, psi, [0, 100]
  Scalar rate_std_deg{0};      ///< [deg/s] on the angle rates, [0, 100]

  Validation validate() const {
    detail::Checker c;
    c.in_range("position_std", position_std, 0.0, 100.0, false, false);
    c.in_range("velocity_std", velocity_std, 0.0, 100.0, false, false);
    c.in_range("attitude_std_deg", attitude_std_deg, 0.0, 100.0, false, false);
    c.in_range("rate_std_deg", rate_std_deg, 0.0, 100.0, false, false);
    return c.result();
  }
  bool active() const noexcept {
    return position_std > Scalar(0) || velocity_std > Scalar(0) || attitude_std_deg > Scalar(0) ||
           rate_std_deg > Scalar(0);
  }
};

/// The measurement of one vehicle: its true 12-vector plus, when any std is nonzero, 12 normals per step in
/// the order of the columns.
template <typename Scalar>
class Sensors {
 public:
  /// Keeps the previous configuration and returns the error if `p` is invalid; `stream` is the vehicle's sensor
  /// stream.
  Validation configure(const SensorParams<Scalar>& p, detail::Stream stream) {
    if (auto err = p.validate()) return err;
    active_ = p.active();
    for (int a = 0; a < 3; ++a) {
      std_(kX + a) = p.position_std;
      std_(kU + a) = p.velocity_std;
      std_(kPhi + a) = deg_to_rad(p.attitude_std_deg);
      std_(kP + a) = deg_to_rad(p.rate_std_deg);
    }
    stream_ = stream;
    return std::nullopt;
  }
  void reset() noexcept { stream_.reset(); }

  State12<Scalar> measure(const State12<Scalar>& truth) noexcept {
    if (!active_) return truth;
    State12<Scalar> m = truth;
    for (int i = 0; i < kStateSize; ++i) m(i) += std_(i) * Scalar(stream_.normal());
    return m;
  }

 private:
  bool active_{false};
  State12<Scalar> std_{State12<Scalar>::Zero()};
  detail::Stream stream_{};
};

}  // namespace quadform
