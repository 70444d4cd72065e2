// The wind each vehicle meets (section `wind`; docs/algorithm.md section 6): none, constant, or the Dryden
// low-altitude turbulence of MIL-F-8785C / MIL-HDBK-1797 on a mean wind. It acts through the drag.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "quadform/detail/random.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

enum class WindModel { kNone, kConstant, kDryden };

namespace detail {
constexpr double kPi = 3.14159265358979323846;
}  // namespace detail

template <typename Scalar>
struct WindParams {
  std::string model{"none"};                      ///< "none" | "constant" | "dryden"
  Vector3<Scalar> mean{Vector3<Scalar>::Zero()};  ///< [m/s] earth frame, each finite, |.| <= 100
  Scalar turbulence{0};  ///< [m/s] sigma_w = 0.1 W_20 (light 0.77, moderate 1.54, severe 2.31), [0, 10]
  Scalar altitude{Scalar(5)};  ///< [m] where the Dryden scales are taken, [3.048, 304.8] (10-1000 ft)

  Validation validate() const {
    detail::Checker c;
    c.require(model == "none" || model == "constant" || model == "dryden", "model", [&] {
      return "= \"" + model + "\" is not one of: \"none\", \"constant\", \"dryden\"";
    });
    static const char* names[3] = {"mean[0]", "mean[1]", "mean[2]"};
    for (int a = 0; a < 3; ++a) c.in_range(names[a], mean(a), -100.0, 100.0, false, false);
    c.in_range("turbulence", turbulence, 0.0, 10.0, false, false);
    c.in_range("altitude", altitude, 3.048, 304.8, false, false);
    return c.result();
  }

  WindModel kind() const noexcept {
    return model == "dryden" ? WindModel::kDryden : model == "constant" ? WindModel::kConstant : WindModel::kNone;
  }
};

/// One vehicle's wind: the mean plus its own realisation of the Dryden filters, advanced once per period.
template <typename Scalar>
class Wind {
 public:
  /// Keeps the previous configuration and returns the error if `p` or h is invalid; `stream` is the vehicle's
  /// wind stream; `h` the control period.
  Validation configure(const WindParams<Scalar>& p, detail::Stream stream, Scalar h) {
    detail::Checker check;
    check.adopt(p.validate()).positive("h", h);
    if (!check.ok()) return check.result();
    kind_ = p.kind();
    mean_ = p.mean;
    stream_ = stream;
    const double hd = double(h);
    // Axes of the filters: u along the horizontal mean wind (earth x without one), v to its left, w up.
    const double mx = double(p.mean(0)), my = double(p.mean(1));
    const double horizontal = std::hypot(mx, my);
    eu_ = horizontal > 0.0 ? Vector3<Scalar>(Scalar(mx / horizontal), Scalar(my / horizontal), Scalar(0))
                           : Vector3<Scalar>(Scalar(1), Scalar(0), Scalar(0));
    ev_ = Vector3<Scalar>(-eu_(1), eu_(0), Scalar(0));
    // MIL-F-8785C low altitude, lengths in feet.
    const double h_ft = double(p.altitude) / 0.3048;
    const double base = 0.177 + 0.000823 * h_ft;
    const double l_w = h_ft * 0.3048;
    const double l_uv = h_ft / std::pow(base, 1.2) * 0.3048;
    const double sigma_w = double(p.turbulence);
    const double sigma_uv = sigma_w / std::pow(base, 0.4);
    const double v = std::max(double(p.mean.norm()), 1.0);  // Taylor's frozen field passes at V
    channel(u_, sigma_uv * std::sqrt(2.0 * l_uv / (detail::kPi * v)), l_uv / v, hd);
    channel(v_, sigma_uv * std::sqrt(l_uv / (detail::kPi * v)), l_uv / v, hd);
    channel(w_, sigma_w * std::sqrt(l_w / (detail::kPi * v)), l_w / v, hd);
    noise_scale_ = std::sqrt(detail::kPi / hd);
    reset();
    return std::nullopt;
  }

  /// The stationary initial state (5 normals: u; v; w).
  void reset() noexcept {
    stream_.reset();
    if (kind_ != WindModel::kDryden) return;
    u_.y1 = std::sqrt(u_.p11) * stream_.normal();
    u_.y2 = 0.0;
    for (Channel* c : {&v_, &w_}) {
      const double n1 = stream_.normal(), n2 = stream_.normal();
      const double s11 = std::sqrt(c->p11);
      c->y1 = s11 * n1;
      c->y2 = s11 > 0.0 ? c->p12 / s11 * n1 + std::sqrt(std::max(c->p22 - c->p12 * c->p12 / c->p11, 0.0)) * n2 : 0.0;
    }
  }

  /// The wind velocity [m/s, earth frame] for this period.
  Vector3<Scalar> velocity() const noexcept {
    if (kind_ == WindModel::kNone) return Vector3<Scalar>::Zero();
    if (kind_ == WindModel::kConstant) return mean_;
    const double k3 = std::sqrt(3.0);
    const double ug = u_.y1;
    const double vg = k3 * v_.y1 + (1.0 - k3) * v_.y2;
    const double wg = k3 * w_.y1 + (1.0 - k3) * w_.y2;
    return mean_ + Scalar(ug) * eu_ + Scalar(vg) * ev_ + Vector3<Scalar>(Scalar(0), Scalar(0), Scalar(wg));
  }

  /// Advances the filters over one period (3 normals: n_u, n_v, n_w).
  void advance() noexcept {
    if (kind_ != WindModel::kDryden) return;
    const double nu = noise_scale_ * stream_.normal();
    const double nv = noise_scale_ * stream_.normal();
    const double nw = noise_scale_ * stream_.normal();
    u_.y1 = u_.a * u_.y1 + u_.b * u_.gain * nu;
    for (auto cn : {std::pair<Channel*, double>{&v_, nv}, std::pair<Channel*, double>{&w_, nw}}) {
      Channel& c = *cn.first;
      const double y1 = c.y1;
      c.y1 = c.a * y1 + c.b * c.gain * cn.second;
      c.y2 = c.a * c.y2 + c.b * y1;
    }
  }

  WindModel kind() const noexcept { return kind_; }

 private:
  struct Channel {
    double gain{0}, a{0}, b{0};  // K, exp(-h/T), 1 - a
    double p11{0}, p12{0}, p22{0};  // stationary covariance of (y1, y2)
    double y1{0}, y2{0};
  };
  static void channel(Channel& c, double gain, double time_constant, double h) noexcept {
    c.gain = gain;
    c.a = std::exp(-h / time_constant);
    c.b = 1.0 - c.a;
    const double s = (c.b * gain) * (c.b * gain) * detail::kPi / h;
    const double one = 1.0 - c.a * c.a;
    c.p11 = s / one;
    c.p12 = c.a * c.b * c.p11 / one;
    c.p22 = (c.b * c.b * c.p11 + 2.0 * c.a * c.b * c.p12) / one;
  }

  WindModel kind_{WindModel::kNone};
  Vector3<Scalar> mean_{Vector3<Scalar>::Zero()};
  Vector3<Scalar> eu_{Vector3<Scalar>::UnitX()}, ev_{Vector3<Scalar>::UnitY()};
  detail::Stream stream_{};
  double noise_scale_{0};
  Channel u_{}, v_{}, w_{};
};

}  // namespace quadform
