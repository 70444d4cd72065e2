// Gains of the tracking controller of one vehicle (paper Table 1, Section IV). Defaults are Table 1.
#pragma once

#include <string>
#include <utility>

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

/// Linear ADRC (docs/algorithm.md section 7), section `control.ladrc`. Defaults: the choice of the tuning procedure
/// (python/quadform/baselines.py, `quadform study baselines`), as in the tuned presets.: controller and observer bandwidths [rad/s] of each loop, all (0, inf).
template <typename Scalar>
struct LadrcParams {
  Scalar omega_c_xy{Scalar(3)};   ///< [rad/s] x and y position channels, controller
  Scalar omega_o_xy{Scalar(9)};     ///< [rad/s] x and y position channels, observer
  Scalar omega_c_z{Scalar(8)};      ///< [rad/s] altitude, controller
  Scalar omega_o_z{Scalar(16)};     ///< [rad/s] altitude, observer
  Scalar omega_c_att{Scalar(16)};   ///< [rad/s] phi and theta, controller
  Scalar omega_o_att{Scalar(32)};   ///< [rad/s] phi and theta, observer
  Scalar omega_c_psi{Scalar(8)};    ///< [rad/s] psi, controller
  Scalar omega_o_psi{Scalar(16)};   ///< [rad/s] psi, observer

  /// The linear ESO of bandwidth `omega_o` at period h: section 1's Eso3 with fal the identity.
  static Eso3Params<Scalar> eso(Scalar omega_o, Scalar h) {
    return Eso3Params<Scalar>{Scalar(3) * omega_o, Scalar(3) * omega_o * omega_o, omega_o * omega_o * omega_o,
                              Scalar(1), Scalar(1), Scalar(1), h};
  }

  Validation validate(Scalar h) const {
    detail::Checker c;
    c.positive("omega_c_xy", omega_c_xy).positive("omega_o_xy", omega_o_xy);
    c.positive("omega_c_z", omega_c_z).positive("omega_o_z", omega_o_z);
    c.positive("omega_c_att", omega_c_att).positive("omega_o_att", omega_o_att);
    c.positive("omega_c_psi", omega_c_psi).positive("omega_o_psi", omega_o_psi);
    if (!c.ok()) return c.result();
    // Euler-discretised, the observer's error matrix I + h A_c has the triple eigenvalue 1 - h w_o: stable
    // exactly for h w_o < 2 (checked in closed form: a numerical spectral radius of this defective matrix is
    // off by ~1e-5 near the bound).
    const std::pair<const char*, Scalar> observers[] = {
        {"omega_o_xy", omega_o_xy}, {"omega_o_z", omega_o_z}, {"omega_o_att", omega_o_att},
        {"omega_o_psi", omega_o_psi}};
    for (const auto& [name, w] : observers) {
      c.require(h * w < Scalar(2), name, [&] {
        return "= " + detail::num(double(w)) + " is out of range: the linear observer is unstable at h = " +
               detail::num(double(h)) + " s; allowed (0, 2/h) = (0, " + detail::num(2.0 / double(h)) + ")";
      });
    }
    return c.result();
  }
};

/// The PX4-style cascade (docs/algorithm.md section 7), section `control.pid`. Defaults: the choice of the tuning
/// procedure (python/quadform/baselines.py), as in the tuned presets; z and yaw gains are PX4's defaults.. Units and ranges as documented per field; every gain is finite.
template <typename Scalar>
struct PidParams {
  Scalar kp_pos_xy{Scalar(2.5)};   ///< [1/s] position P, x and y, (0, inf)
  Scalar kp_pos_z{Scalar(1)};       ///< [1/s] position P, z, (0, inf)
  Scalar kp_vel_xy{Scalar(18)};    ///< [1/s] velocity P, x and y, (0, inf)
  Scalar kp_vel_z{Scalar(4)};       ///< [1/s] velocity P, z, (0, inf)
  Scalar ki_vel_xy{Scalar(4)};      ///< [1/s^2] velocity I, x and y, [0, inf)
  Scalar ki_vel_z{Scalar(2)};       ///< [1/s^2] velocity I, z, [0, inf)
  Scalar kd_vel_xy{Scalar(0.2)};    ///< [1] velocity D on the measured velocity, x and y, [0, inf)
  Scalar kd_vel_z{Scalar(0)};       ///< [1] velocity D, z, [0, inf)
  Scalar vel_int_max{Scalar(5)};    ///< [m/s^2] limit of each velocity integrator, [0, inf)
  Scalar kp_att{Scalar(10)};       ///< [1/s] attitude P, phi and theta, (0, inf)
  Scalar kp_yaw{Scalar(2.8)};       ///< [1/s] attitude P, psi, (0, inf)
  Scalar rate_max_deg{Scalar(220)}; ///< [deg/s] limit of the phi and theta rate setpoints, (0, inf]
  Scalar kp_rate_rp{Scalar(60)};    ///< [1/s] rate P, p and q, (0, inf)
  Scalar kp_rate_yaw{Scalar(10)};   ///< [1/s] rate P, r, (0, inf)
  Scalar ki_rate_rp{Scalar(60.0 * 0.2 / 0.15)};    ///< [1/s^2] rate I, p and q, [0, inf)
  Scalar ki_rate_yaw{Scalar(5)};    ///< [1/s^2] rate I, r, [0, inf)
  Scalar kd_rate_rp{Scalar(60.0 * 0.003 / 0.15)};   ///< [1] rate D on the measured rate, p and q, [0, inf)
  Scalar kd_rate_yaw{Scalar(0)};    ///< [1] rate D, r, [0, inf)
  Scalar rate_int_max{Scalar(30)};  ///< [rad/s^2] limit of each rate integrator, [0, inf)
  Scalar d_cutoff_hz{Scalar(20)};   ///< [Hz] cut-off of the low-pass of every D term, (0, inf)

  Validation validate() const {
    detail::Checker c;
    c.positive("kp_pos_xy", kp_pos_xy).positive("kp_pos_z", kp_pos_z);
    c.positive("kp_vel_xy", kp_vel_xy).positive("kp_vel_z", kp_vel_z);
    c.non_negative("ki_vel_xy", ki_vel_xy).non_negative("ki_vel_z", ki_vel_z);
    c.non_negative("kd_vel_xy", kd_vel_xy).non_negative("kd_vel_z", kd_vel_z);
    c.non_negative("vel_int_max", vel_int_max);
    c.positive("kp_att", kp_att).positive("kp_yaw", kp_yaw);
    c.positive_or_off("rate_max_deg", rate_max_deg);
    c.positive("kp_rate_rp", kp_rate_rp).positive("kp_rate_yaw", kp_rate_yaw);
    c.non_negative("ki_rate_rp", ki_rate_rp).non_negative("ki_rate_yaw", ki_rate_yaw);
    c.non_negative("kd_rate_rp", kd_rate_rp).non_negative("kd_rate_yaw", kd_rate_yaw);
    c.non_negative("rate_int_max", rate_int_max).positive("d_cutoff_hz", d_cutoff_hz);
    return c.result();
  }
};

/// The measurement gate (docs/algorithm.md section 3, step 0; not in the paper). Each gate (0, inf], inf: off.
template <typename Scalar>
struct GateParams {
  Scalar position{Scalar(1)};                       ///< [m] innovation gate of x, y, z, (0, inf]
  Scalar angle_deg{Scalar(20)};                     ///< [deg] of phi, theta, psi, (0, inf]
  Scalar acceleration{Scalar(200)};                 ///< [m/s^2] u, v, w: gate h * acceleration, (0, inf]
  Scalar angular_acceleration_deg{Scalar(50000)};   ///< [deg/s^2] p, q, r: gate h * this, (0, inf]
  int reinit_after{20};  ///< [steps] rejections in a row after which the measurement is accepted, [1, 1000000]

  Validation validate() const {
    detail::Checker c;
    c.positive_or_off("position", position).positive_or_off("angle_deg", angle_deg);
    c.positive_or_off("acceleration", acceleration);
    c.positive_or_off("angular_acceleration_deg", angular_acceleration_deg);
    c.in_range("reinit_after", reinit_after, 1, 1000000, false, false);
    return c.result();
  }
};

/// The tracking controller a vehicle flies (docs/algorithm.md section 7).
enum class ControlKind { kAdrc, kLadrc, kPid };

template <typename Scalar>
struct TrackingControllerParams {
  /// "adrc" (the paper's, section 3), "ladrc" (linear ADRC, section `ladrc`) or "pid" (PX4-style, section `pid`)
  std::string kind{"adrc"};
  bool eso{true};                   ///< use the ESO estimates (the paper's "with ESO" / "without ESO"); not pid
  Scalar tilt_max_deg{Scalar(30)};  ///< [deg] limit on the commanded tilt, (0, 90); not in the paper
  Scalar yaw_rate_max_deg{Scalar(200)};  ///< [deg/s] limit on the yaw-rate reference r_d, (0, inf]; not in the paper
  TdSetParams<Scalar> td{};
  OuterLoopParams<Scalar> outer{};
  InnerLoopParams<Scalar> inner{};
  LadrcParams<Scalar> ladrc{};
  PidParams<Scalar> pid{};
  GateParams<Scalar> gate{};

  /// `kind` as the enum; anything else is refused by validate().
  ControlKind control_kind() const noexcept {
    return kind == "ladrc" ? ControlKind::kLadrc : kind == "pid" ? ControlKind::kPid : ControlKind::kAdrc;
  }

  /// `h` is the control period [s], (0, inf); the TD filter factor must be at least h.
  Validation validate(Scalar h) const {
    detail::Checker c;
    c.require(kind == "adrc" || kind == "ladrc" || kind == "pid", "kind", [&] {
      return "= \"" + kind + "\" is not a controller: allowed \"adrc\", \"ladrc\", \"pid\"";
    });
    c.in_range("tilt_max_deg", tilt_max_deg, 0.0, 90.0, true, true);
    c.positive_or_off("yaw_rate_max_deg", yaw_rate_max_deg);
    c.nested("td", td.validate());
    c.require(!(td.h0 < h), "td.h0", [&] {
      return "= " + detail::num(double(td.h0)) + " is out of range: allowed [h, inf) with the control period h = " +
             detail::num(double(h)) + " s (a filter factor below the sample period chatters)";
    });
    c.nested("outer", outer.validate(h)).nested("inner", inner.validate(h));
    c.nested("ladrc", ladrc.validate(h)).nested("pid", pid.validate()).nested("gate", gate.validate());
    return c.result();
  }
};

using TrackingControllerParamsd = TrackingControllerParams<double>;
using TrackingControllerParamsf = TrackingControllerParams<float>;

}  // namespace quadform
