// The ground station's controller of one leader-follower pair (paper eq 8-12, Table 2).
#pragma once

#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "quadform/adrc/eso2.hpp"
#include "quadform/adrc/fal.hpp"
#include "quadform/adrc/tracking_differentiator.hpp"
#include "quadform/detail/math.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/formation/relative_motion.hpp"

namespace quadform {

/// Table 2; channels ordered (x, y, z, psi). The psi betas, k, td_r and td_h0 are not in the paper.
template <typename Scalar>
struct FormationParams {
  Scalar alpha_ob{Scalar(0.65)};    ///< ESO fal exponent, (0, 1]
  Scalar delta_ob{Scalar(0.005)};   ///< ESO fal linear zone, (0, inf)
  Vector4<Scalar> beta_1{Vector4<Scalar>::Constant(Scalar(200))};  ///< ESO gains, (0, inf)
  Vector4<Scalar> beta_2{Vector4<Scalar>::Constant(Scalar(4))};    ///< ESO gains, (0, inf)
  Vector4<Scalar> alpha{Scalar(0.75), Scalar(0.75), Scalar(0.75), Scalar(0.85)};  ///< law fal exponents, (0, 1]
  Vector4<Scalar> delta{Scalar(0.2), Scalar(0.2), Scalar(0.2), Scalar(0.1)};     ///< law fal zones, (0, inf)
  Vector4<Scalar> k{Vector4<Scalar>::Ones()};  ///< [1/s] law gains of eq 9, (0, inf)
  Scalar td_r{Scalar(20)};                     ///< speed factor of the TD of eq 11 on U, (0, inf)
  Scalar td_h0{Scalar(0.05)};                  ///< [s] its filter factor, [h, inf)
  bool predictor{true};                        ///< eq 10-12: u = x1 + tau x2 (else u = x1)
  Scalar reference_leash{std::numeric_limits<Scalar>::infinity()};  ///< [m] not in the paper: how far the
      ///< integrated position reference may run ahead of the measured follower, (0, inf]; inf: off

  Eso2Params<Scalar> eso(int c, Scalar h) const {
    return Eso2Params<Scalar>{beta_1(c), beta_2(c), alpha_ob, delta_ob, h};
  }

  /// The ESO's s1 closed with law (9): s1 <- s1 - h beta_1 (s1 - lambda) + h k fal(lambda_ref - s1), since s2
  /// cancels. Linearised, its multiplier is `1 - h beta_1 - h k delta^(alpha - 1)`; a magnitude >= 1 means the
  /// pair loop oscillates with growing amplitude (DESIGN.md item 8: Table 2's beta_1 = 200 at h = 0.01 s).
  Scalar internal_loop_multiplier(int c, Scalar h) const {
    return Scalar(1) - h * beta_1(c) - h * k(c) * std::pow(delta(c), alpha(c) - Scalar(1));
  }

  /// The observers are refused if unstable on their own; the closed internal loop is reported, not refused
  /// (the paper preset must be able to run and show what it does).
  Validation validate(Scalar h) const {
    detail::Checker c;
    c.in_range("alpha_ob", alpha_ob, 0.0, 1.0, true, false).positive("delta_ob", delta_ob);
    static const char* names[4] = {"x", "y", "z", "psi"};
    for (int i = 0; i < 4; ++i) {
      const std::string idx = std::string("[") + std::to_string(i) + "] (" + names[i] + ")";
      c.require(std::isfinite(double(beta_1(i))) && beta_1(i) > 0, "beta_1",
                idx + " = " + detail::num(double(beta_1(i))) + " is out of range: allowed (0, inf)");
      c.require(std::isfinite(double(beta_2(i))) && beta_2(i) > 0, "beta_2",
                idx + " = " + detail::num(double(beta_2(i))) + " is out of range: allowed (0, inf)");
      c.require(std::isfinite(double(alpha(i))) && alpha(i) > 0 && alpha(i) <= 1, "alpha",
                idx + " = " + detail::num(double(alpha(i))) + " is out of range: allowed (0, 1]");
      c.require(std::isfinite(double(delta(i))) && delta(i) > 0, "delta",
                idx + " = " + detail::num(double(delta(i))) + " is out of range: allowed (0, inf)");
      c.require(std::isfinite(double(k(i))) && k(i) > 0, "k",
                idx + " = " + detail::num(double(k(i))) + " is out of range: allowed (0, inf)");
    }
    c.positive("td_r", td_r).positive("td_h0", td_h0);
    c.positive_or_off("reference_leash", reference_leash);
    c.require(td_h0 >= h, "td_h0",
              "= " + detail::num(double(td_h0)) + " is out of range: allowed [h, inf) with the control period h = " +
                  detail::num(double(h)) + " s");
    for (int i = 0; i < 4 && c.ok(); ++i) {
      const std::string b2 = std::string("beta_2[") + std::to_string(i) + "]";
      if (auto err = eso(i, h).validate({"beta_1", b2.c_str(), "alpha_ob", "delta_ob"})) {
        c.require(false, "beta_1", std::string("[") + std::to_string(i) + "] (" + names[i] + ") " + err->message);
      }
    }
    return c.result();
  }
};

/// Output of one pair step: the follower's command in the leader's frame and what produced it.
template <typename Scalar>
struct PairCommand {
  Vector4<Scalar> u{Vector4<Scalar>::Zero()};           ///< eq 12: (u_x, u_y, u_z, u_psi), velocities
  Vector4<Scalar> u_rate{Vector4<Scalar>::Zero()};      ///< its derivative (feed-forward accelerations)
  Vector4<Scalar> virtual_control{Vector4<Scalar>::Zero()};  ///< U of eq 9
  bool valid{true};  ///< false: a non-finite input; the command is the last valid one
};

template <typename Scalar>
class PairController {
 public:
  /// Requires `p.validate(h)` to pass and 0 <= tau.
  void configure(const FormationParams<Scalar>& p, Scalar h, Scalar tau) {
    p_ = p;
    tau_ = tau;
    for (int c = 0; c < 4; ++c) {
      eso_[c] = Eso2<Scalar>(p.eso(c, h), /*wrap_error=*/c == 3);
      td_[c] = TrackingDifferentiator<Scalar>(TdParams<Scalar>{p.td_r, p.td_h0, h});
      law_[c] = Fal<Scalar>(p.alpha(c), p.delta(c));
    }
  }

  /// ESO at the measured lambda with no disturbance estimate; TD at `command` (the follower's current
  /// command in the leader frame, zero at the start) with zero rate. A non-finite lambda or command resets
  /// nothing (returns false): the controller goes on from where it was.
  bool reset(const Vector4<Scalar>& lambda, const Vector4<Scalar>& command = Vector4<Scalar>::Zero()) noexcept {
    if (!lambda.allFinite() || !command.allFinite()) return false;
    for (int c = 0; c < 4; ++c) {
      eso_[c].reset(lambda(c));
      td_[c].reset(command(c));
    }
    last_ = PairCommand<Scalar>{};
    last_.u = command;
    return true;
  }

  /// One sample (docs/algorithm.md section 5): law (9) on the ESO state, TD (11) on U, predictor (12), then
  /// the ESO (8) fed the measurement and U.
  /// A non-finite lambda or lambda_ref leaves the state unchanged and repeats the last command, with
  /// `valid = false` (the documented safe output: the follower keeps doing what it was doing).
  PairCommand<Scalar> step(const Vector4<Scalar>& lambda, const Vector4<Scalar>& lambda_ref) noexcept {
    if (!lambda.allFinite() || !lambda_ref.allFinite()) return held();
    PairCommand<Scalar> out;
    for (int c = 0; c < 4; ++c) {
      Scalar e = lambda_ref(c) - eso_[c].z1();
      if (c == 3) e = wrap_angle(e);
      const Scalar u_virtual = p_.k(c) * law_[c](e) - eso_[c].z2();  // eq 9
      td_[c].step(u_virtual);                                        // eq 11
      const Scalar pred = p_.predictor ? tau_ : Scalar(0);
      out.u(c) = td_[c].x1() + pred * td_[c].x2();                   // eq 12
      out.u_rate(c) = td_[c].x2() + pred * td_[c].acceleration();
      out.virtual_control(c) = u_virtual;
      eso_[c].step(lambda(c), u_virtual);                            // eq 8
    }
    out.valid = out.u.allFinite() && out.u_rate.allFinite();
    if (!out.valid) return held();  // cannot happen with finite inputs and valid parameters; a guard
    last_ = out;
    return out;
  }

  const Eso2<Scalar>& eso(int c) const noexcept { return eso_[c]; }
  /// The ESOs' estimates of f + Delta of eq 7, per channel.
  Vector4<Scalar> disturbance_estimate() const noexcept {
    return Vector4<Scalar>(eso_[0].z2(), eso_[1].z2(), eso_[2].z2(), eso_[3].z2());
  }
  Scalar tau() const noexcept { return tau_; }

 private:
  PairCommand<Scalar> held() const noexcept {
    PairCommand<Scalar> h = last_;
    h.valid = false;
    return h;
  }

  FormationParams<Scalar> p_{};
  Scalar tau_{0};
  Eso2<Scalar> eso_[4]{};
  TrackingDifferentiator<Scalar> td_[4]{};
  Fal<Scalar> law_[4]{};
  PairCommand<Scalar> last_{};
};

}  // namespace quadform
