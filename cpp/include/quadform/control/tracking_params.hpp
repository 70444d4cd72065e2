// Gains of the tracking controller of one vehicle (paper Table 1, Section IV). Defaults are Table 1.
#pragma once

#include "quadform/adrc/eso2.hpp"
#include "quadform/adrc/eso3.hpp"
#include "quadform/adrc/tracking_differentiator.hpp"
#include "quadform/detail/validate.hpp"

namespace quadform {

/// The tracking differentiators of Table 1 and where each sits (docs/algorithm.md section 3).
template <typename Scalar>
struct TdSetParams {
  Scalar r_xy{Scalar(0.1)};    ///< [m/s^2] x and y position references, (0, inf)
  Scalar r_z{Scalar(0.5)};     ///< [m/s^2] z position reference, (0, inf)
  Scalar r_xi{Scalar(1.0)};    ///< [rad/s^2] attitude-angle references phi_d, theta_d (eq 25), psi, (0, inf)
  Scalar r_omega{Scalar(2.0)}; ///< [rad/s^3] attitude-rate references (give the angular-acceleration refs), (0, inf)
  Scalar h0{Scalar(0.05)};     ///< [s] filter factor of every TD, [control period, inf)

  Validation validate() const {
    detail::Checker c;
    c.positive("r_xy", r_xy).positive("r_z", r_z).positive("r_xi", r_xi).positive("r_omega", r_omega);
    c.positive("h0", h0);
    return c.result();
  }
  TdParams<Scalar> td(Scalar r, Scalar h) const { return TdParams<Scalar>{r, h0, h}; }
};

/// Outer DI position loop (eq 23-24) and its ESOs.
template <typename Scalar>
struct OuterLoopParams {
  Scalar k_x1{Scalar(3)};        ///< [1/s] velocity gain, x, (0, inf)
  Scalar k_x2{Scalar(1.5)};      ///< [1/s^2] position gain, x, (0, inf)
  Scalar k_y1{Scalar(3)};        ///< [1/s] velocity gain, y, (0, inf)
  Scalar k_y2{Scalar(1.5)};      ///< [1/s^2] position gain, y, (0, inf)
  Scalar alpha{Scalar(0.5)};     ///< fal exponent of the ESOs, (0, 1]
  Scalar delta{Scalar(0.5)};     ///< fal linear zone of the ESOs, (0, inf)
  Scalar beta_01{Scalar(100)};   ///< ESO gain beta01, (0, inf)
  Scalar beta_02{Scalar(300)};   ///< ESO gain beta02, (0, inf)

  Eso2Params<Scalar> eso(Scalar h) const { return Eso2Params<Scalar>{beta_01, beta_02, alpha, delta, h}; }

  Validation validate(Scalar h) const {
    detail::Checker c;
    c.positive("k_x1", k_x1).positive("k_x2", k_x2).positive("k_y1", k_y1).positive("k_y2", k_y2);
    c.in_range("alpha", alpha, 0.0, 1.0, true, false).positive("delta", delta);
    c.positive("beta_01", beta_01).positive("beta_02", beta_02);
    if (c.ok()) c.adopt(eso(h).validate({"beta_01", "beta_02", "alpha", "delta"}));
    return c.result();
  }
};

/// Inner back-stepping loop (eq 27-31) and its ESOs (the same betas for z, phi, theta, psi, as in Table 1).
template <typename Scalar>
struct InnerLoopParams {
  Scalar k_z1{Scalar(10)};      ///< (0, inf)
  Scalar k_z2{Scalar(10)};      ///< (0, inf)
  Scalar k_phi1{Scalar(3)};     ///< (0, inf)
  Scalar k_phi2{Scalar(3)};     ///< (0, inf)
  Scalar k_theta1{Scalar(10)};  ///< (0, inf)
  Scalar k_theta2{Scalar(10)};  ///< (0, inf)
  Scalar k_psi1{Scalar(10)};    ///< (0, inf)
  Scalar k_psi2{Scalar(10)};    ///< (0, inf)
  Scalar alpha_1{Scalar(0.5)};  ///< fal exponent of the z2 update, (0, 1]
  Scalar alpha_2{Scalar(0.25)}; ///< fal exponent of the z3 update, (0, 1]
  Scalar delta{Scalar(0.5)};    ///< fal linear zone, (0, inf)
  Scalar beta_1{Scalar(200)};   ///< (0, inf)
  Scalar beta_2{Scalar(600)};   ///< (0, inf)
  Scalar beta_3{Scalar(2000)};  ///< (0, inf)

  Eso3Params<Scalar> eso(Scalar h) const {
    return Eso3Params<Scalar>{beta_1, beta_2, beta_3, alpha_1, alpha_2, delta, h};
  }

  Validation validate(Scalar h) const {
    detail::Checker c;
    c.positive("k_z1", k_z1).positive("k_z2", k_z2).positive("k_phi1", k_phi1).positive("k_phi2", k_phi2);
    c.positive("k_theta1", k_theta1).positive("k_theta2", k_theta2);
    c.positive("k_psi1", k_psi1).positive("k_psi2", k_psi2);
    c.in_range("alpha_1", alpha_1, 0.0, 1.0, true, false).in_range("alpha_2", alpha_2, 0.0, 1.0, true, false);
    c.positive("delta", delta).positive("beta_1", beta_1).positive("beta_2", beta_2).positive("beta_3", beta_3);
    if (c.ok()) c.adopt(eso(h).validate({"beta_1", "beta_2", "beta_3", "alpha_1", "alpha_2", "delta"}));
    return c.result();
  }
};

template <typename Scalar>
struct TrackingControllerParams {
  bool eso{true};                   ///< use the ESO estimates (the paper's "with ESO" / "without ESO")
  Scalar tilt_max_deg{Scalar(30)};  ///< [deg] limit on the commanded tilt, (0, 90); not in the paper
  Scalar yaw_rate_max_deg{Scalar(200)};  ///< [deg/s] limit on the yaw-rate reference r_d, (0, inf]; not in the paper
  TdSetParams<Scalar> td{};
  OuterLoopParams<Scalar> outer{};
  InnerLoopParams<Scalar> inner{};

  /// `h` is the control period [s], (0, inf); the TD filter factor must be at least h.
  Validation validate(Scalar h) const {
    detail::Checker c;
    c.in_range("tilt_max_deg", tilt_max_deg, 0.0, 90.0, true, true);
    c.require(yaw_rate_max_deg > Scalar(0), "yaw_rate_max_deg",
              "= " + detail::num(double(yaw_rate_max_deg)) + " is out of range: allowed (0, inf]");
    c.nested("td", td.validate());
    c.require(!(td.h0 < h), "td.h0",
              "= " + detail::num(double(td.h0)) + " is out of range: allowed [h, inf) with the control period h = " +
                  detail::num(double(h)) + " s (a filter factor below the sample period chatters)");
    c.nested("outer", outer.validate(h)).nested("inner", inner.validate(h));
    return c.result();
  }
};

using TrackingControllerParamsd = TrackingControllerParams<double>;
using TrackingControllerParamsf = TrackingControllerParams<float>;

}  // namespace quadform
