// The ground station's controller of one leader-follower pair (paper eq 8-12, Table 2).
#pragma once

#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "quadform/adrc/eso2.hpp"
#include "quadform/adrc/fal.hpp"
#include "quadform/adrc/tracking_differentiator.hpp"
#include "quadform/comm/link.hpp"
#include "quadform/detail/finite.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/formation/relative_motion.hpp"
#include "quadform/math.hpp"

namespace quadform {

/// The most ground-station steps per control period (formation.period = h / m): each is a step of every pair
/// controller, whose Smith store holds tau / period commands.
inline constexpr long kMaxStationSteps = 100;

/// Table 2: one pair controller (eq 8-12); channels ordered (x, y, z, psi). The psi betas, k, td_r and td_h0
/// are not in the paper.
template <typename Scalar>
struct PairControllerParams {
  Scalar alpha_ob{Scalar(0.65)};    ///< ESO fal exponent, (0, 1]
  Scalar delta_ob{Scalar(0.005)};   ///< ESO fal linear zone, (0, inf)
  Vector4<Scalar> beta_1{Vector4<Scalar>::Constant(Scalar(200))};  ///< ESO gains, (0, inf)
  Vector4<Scalar> beta_2{Vector4<Scalar>::Constant(Scalar(4))};    ///< ESO gains, (0, inf)
  Vector4<Scalar> alpha{Scalar(0.75), Scalar(0.75), Scalar(0.75), Scalar(0.85)};  ///< law fal exponents, (0, 1]
  Vector4<Scalar> delta{Scalar(0.2), Scalar(0.2), Scalar(0.2), Scalar(0.1)};     ///< law fal zones, (0, inf)
  Vector4<Scalar> k{Vector4<Scalar>::Ones()};  ///< [1/s] law gains of eq 9, (0, inf)
  Scalar td_r{Scalar(20)};                     ///< speed factor of the TD of eq 11 on U, (0, inf)
  Scalar td_h0{Scalar(0.05)};                  ///< [s] its filter factor, [h, inf)
  /// The delay compensation: "paper" (eq 10-12: u = x1 + tau x2), "none" (u = x1), or, not in the paper,
  /// "smith" (a Smith predictor: the ESO is fed the command that acts now, the one sent n = ceil(tau/h)
  /// samples ago, and law (9) acts on lambda predicted n samples ahead with the commands still in flight;
  /// u = x1; docs/algorithm.md section 5).
  std::string predictor{"paper"};
  /// Not in the paper (which sends velocities only): the acceleration fed forward with u.
  /// "derivative": d/dt of eq 12's u, x2 + tau a (the TD's second derivative, bang-bang under noise);
  /// "rate": x2, the TD's rate of U (the predictor's part left out); "none": zero.
  std::string acceleration_feedforward{"derivative"};

  Eso2Params<Scalar> eso(int c, Scalar h) const {
    return Eso2Params<Scalar>{beta_1(c), beta_2(c), alpha_ob, delta_ob, h};
  }

  /// The ESO's s1 closed with law (9): s1 <- s1 - h beta_1 (s1 - lambda) + h k fal(lambda_ref - s1), since s2
  /// cancels. Linearised, its multiplier is `1 - h beta_1 - h k delta^(alpha - 1)`; a magnitude >= 1 means the
  /// pair loop oscillates with growing amplitude (DESIGN.md item 8: Table 2's beta_1 = 200 at h = 0.01 s).
  Scalar internal_loop_multiplier(int c, Scalar h) const {
    return Scalar(1) - h * beta_1(c) - h * k(c) * std::pow(delta(c), alpha(c) - Scalar(1));
  }

  /// The observers are refused if unstable on their own at the pair's sample period h; the closed internal loop
  /// is reported, not refused (the paper preset must be able to run and show what it does).
  Validation validate(Scalar h) const {
    detail::Checker c;
    c.positive("h", h);
    if (!c.ok()) return c.result();
    c.in_range("alpha_ob", alpha_ob, 0.0, 1.0, true, false).positive("delta_ob", delta_ob);
    static const char* names[4] = {"x", "y", "z", "psi"};
    for (int i = 0; i < 4; ++i) {
      const std::string idx = std::string("[") + std::to_string(i) + "] (" + names[i] + ")";
      c.require(std::isfinite(double(beta_1(i))) && beta_1(i) > 0, "beta_1", [&] {
        return idx + " = " + detail::num(double(beta_1(i))) + " is out of range: allowed (0, inf)";
      });
      c.require(std::isfinite(double(beta_2(i))) && beta_2(i) > 0, "beta_2", [&] {
        return idx + " = " + detail::num(double(beta_2(i))) + " is out of range: allowed (0, inf)";
      });
      c.require(std::isfinite(double(alpha(i))) && alpha(i) > 0 && alpha(i) <= 1, "alpha", [&] {
        return idx + " = " + detail::num(double(alpha(i))) + " is out of range: allowed (0, 1]";
      });
      c.require(std::isfinite(double(delta(i))) && delta(i) > 0, "delta", [&] {
        return idx + " = " + detail::num(double(delta(i))) + " is out of range: allowed (0, inf)";
      });
      c.require(std::isfinite(double(k(i))) && k(i) > 0, "k", [&] {
        return idx + " = " + detail::num(double(k(i))) + " is out of range: allowed (0, inf)";
      });
    }
    c.positive("td_r", td_r).positive("td_h0", td_h0);
    c.require(predictor == "paper" || predictor == "none" || predictor == "smith", "predictor", [&] {
      return "= '" + predictor + "' is not one of: paper, none, smith (true: paper, false: none)";
    });
    c.require(acceleration_feedforward == "derivative" || acceleration_feedforward == "rate" ||
                  acceleration_feedforward == "none",
              "acceleration_feedforward", [&] {
      return "= '" + acceleration_feedforward + "' is not one of: derivative, rate, none";
    });
    c.require(td_h0 >= h, "td_h0", [&] {
      return "= " + detail::num(double(td_h0)) +
             " is out of range: allowed [h, inf) with the pair controllers' period h = " + detail::num(double(h)) +
             " s";
    });
    for (int i = 0; i < 4 && c.ok(); ++i) {
      const std::string b2 = std::string("beta_2[") + std::to_string(i) + "]";
      if (auto err = eso(i, h).validate({"beta_1", b2.c_str(), "alpha_ob", "delta_ob"})) {
        c.require(false, "beta_1", [&] {
          return std::string("[") + std::to_string(i) + "] (" + names[i] + ") " + err->message;
        });
      }
    }
    return c.result();
  }
};

/// Section `formation`: the ground station's pair controllers (PairControllerParams, Table 2) and what the
/// station itself does around them (not in the paper).
template <typename Scalar>
struct FormationParams : PairControllerParams<Scalar> {
  /// Not in the paper: the part of eq 7's f known from the leader's velocity and yaw rate is cancelled in the
  /// law and enters the ESO as a known input, so the ESO estimates only the rest (docs/algorithm.md section 5).
  /// "none": eq 8-9 as printed; "measured": the leader's measured velocity and yaw rate; "reference": those
  /// of the leader's reference (its mission trajectory, as sent to it).
  std::string leader_feedforward{"none"};
  Scalar reference_leash{std::numeric_limits<Scalar>::infinity()};  ///< [m] not in the paper: how far the
      ///< integrated position reference may run ahead of the measured follower, (0, inf]; inf: off
  /// [deg/s] not in the paper: how fast the ground station lets the leader's yaw reference (the formation's
  /// frame) turn, (0, inf]; inf: off. A mission yaw that steps (a leader starting off its path's heading)
  /// would swing every follower around the leader at once.
  Scalar leader_yaw_rate_max_deg{std::numeric_limits<Scalar>::infinity()};
  /// [s] not in the paper (Table 2 gives no sample period): the ground station's own period, a whole multiple
  /// of the vehicles' control period h or a whole divisor of it; 0: h. [0, inf)
  Scalar period{0};

  /// The ground station's period with the vehicles' control period h (`period`, or h when it is 0).
  Scalar station_period(Scalar h) const noexcept { return period > Scalar(0) ? period : h; }

  /// How the ground station's period relates to h (`period` valid): `vehicle_steps` control periods per
  /// station step (>= 1), `station_steps` station steps per control period (>= 1); one of them is 1.
  struct Rate {
    long vehicle_steps{1};
    long station_steps{1};
  };
  Rate rate(Scalar h) const noexcept {
    const double r = double(station_period(h)) / double(h);
    if (r >= 1.0) return Rate{std::lround(r), 1};
    return Rate{1, std::lround(1.0 / r)};
  }

  /// The pair controllers judged at the station's period (their observers' stability, td_h0), then the
  /// station's own fields.
  Validation validate(Scalar h) const {
    detail::Checker c;
    validate_period(c, h);
    if (!c.ok()) return c.result();
    c.adopt(PairControllerParams<Scalar>::validate(station_period(h)));
    c.positive_or_off("reference_leash", reference_leash);
    c.positive_or_off("leader_yaw_rate_max_deg", leader_yaw_rate_max_deg);
    c.require(leader_feedforward == "none" || leader_feedforward == "measured" || leader_feedforward == "reference",
              "leader_feedforward", [&] {
      return "= '" + leader_feedforward + "' is not one of: none, measured, reference";
    });
    return c.result();
  }

 private:
  /// `period`: 0, or within 1e-9 (relative) of m h (m up to 1e6) or h / m (m up to kMaxStationSteps).
  void validate_period(detail::Checker& c, Scalar h) const {
    const std::string allowed = " is out of range: allowed 0 (the control period) or a whole multiple or divisor of "
                                "the control period h = " + detail::num(double(h)) + " s (h / m for m up to " +
                                std::to_string(kMaxStationSteps) + ")";
    if (!(std::isfinite(double(period)) && period >= Scalar(0))) {
      c.require(false, "period", [&] {
        return "= " + detail::num(double(period)) + allowed;
      });
      return;
    }
    if (period == Scalar(0)) return;
    const double r = double(period) / double(h);
    const double m = r >= 1.0 ? r : 1.0 / r;
    const double most = r >= 1.0 ? 1e6 : double(kMaxStationSteps);
    c.require(std::isfinite(m) && m <= most && std::abs(m - std::round(m)) <= 1e-9 * m, "period", [&] {
      return "= " + detail::num(double(period)) + allowed;
    });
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
  /// Keeps the previous configuration and returns the error if `p` is invalid at the sample period h or tau is
  /// not a delay (finite, >= 0).
  Validation configure(const PairControllerParams<Scalar>& p, Scalar h, Scalar tau) {
    detail::Checker check;
    check.adopt(p.validate(h)).non_negative("tau", tau);
    if (!check.ok()) return check.result();
    p_ = p;
    tau_ = tau;
    smith_ = p.predictor == "smith";
    lead_ = p.predictor == "paper" ? tau : Scalar(0);
    const long n = delay_steps(tau, h);  // the link's rounding
    in_flight_.assign(static_cast<std::size_t>(smith_ && n > 0 ? n : 0), Vector4<Scalar>::Zero());
    h_ = h;
    acceleration_ = p.acceleration_feedforward == "rate"   ? Feedforward::kRate
                    : p.acceleration_feedforward == "none" ? Feedforward::kNone
                                                           : Feedforward::kDerivative;
    for (int c = 0; c < 4; ++c) {
      eso_[c] = Eso2<Scalar>(p.eso(c, h), /*wrap_error=*/c == 3);
      td_[c] = TrackingDifferentiator<Scalar>(TdParams<Scalar>{p.td_r, p.td_h0, h});
      law_[c] = Fal<Scalar>(p.alpha(c), p.delta(c));
    }
    return std::nullopt;
  }

  /// ESO at the measured lambda with no disturbance estimate; TD at `command` (the follower's current
  /// command in the leader frame, zero at the start) with zero rate. A non-finite lambda or command resets
  /// nothing (returns false): the controller goes on from where it was.
  bool reset(const Vector4<Scalar>& lambda, const Vector4<Scalar>& command = Vector4<Scalar>::Zero()) noexcept {
    if (!detail::all_finite(lambda) || !detail::all_finite(command)) return false;
    for (int c = 0; c < 4; ++c) {
      eso_[c].reset(lambda(c));
      td_[c].reset(command(c));
    }
    for (auto& u : in_flight_) u = command;
    oldest_ = 0;
    last_ = PairCommand<Scalar>{};
    last_.u = command;
    return true;
  }

  /// One sample (docs/algorithm.md section 5): law (9) on the ESO state (with "smith", on lambda predicted
  /// n samples ahead), TD (11) on U, predictor (12) with "paper", then the ESO (8) fed the measurement and U
  /// (with "smith", the command sent n samples ago). `known` is the part of eq 7's f known to the station
  /// (zero: the paper; formation.leader_feedforward: formation_f at lambda_ref): the law cancels it and the
  /// ESO takes it as an input, so z2 estimates the rest of f + Delta.
  /// A non-finite lambda, lambda_ref or known leaves the state unchanged and repeats the last command, with
  /// `valid = false` (the documented safe output: the follower keeps doing what it was doing).
  PairCommand<Scalar> step(const Vector4<Scalar>& lambda, const Vector4<Scalar>& lambda_ref,
                           const Vector4<Scalar>& known = Vector4<Scalar>::Zero()) noexcept {
    return step(lambda, lambda_ref, known, known);
  }

  /// The same, with the known part of f when this command will act (`known_then`, in the law) apart from
  /// the one now (`known`, in the ESO): "smith" with leader_feedforward = "reference" looks tau ahead.
  PairCommand<Scalar> step(const Vector4<Scalar>& lambda, const Vector4<Scalar>& lambda_ref,
                           const Vector4<Scalar>& known, const Vector4<Scalar>& known_then) noexcept {
    if (!detail::all_finite(lambda) || !detail::all_finite(lambda_ref) || !detail::all_finite(known) ||
        !detail::all_finite(known_then)) {
      return held();
    }
    PairCommand<Scalar> out;
    const Scalar pred = lead_;
    // "smith": the commands sent and not yet acting (n of them), and the one acting now (the oldest).
    Vector4<Scalar> flying = Vector4<Scalar>::Zero();
    for (const auto& u : in_flight_) flying += u;
    const Scalar ahead = h_ * Scalar(in_flight_.size());
    for (int c = 0; c < 4; ++c) {
      // "smith": lambda n samples ahead, by the ESO's model lambda' = s2 + g + u(k - n).
      const Scalar lam = smith_ ? eso_[c].z1() + ahead * (eso_[c].z2() + known(c)) + h_ * flying(c) : eso_[c].z1();
      Scalar e = lambda_ref(c) - lam;
      if (c == 3) e = wrap_angle(e);
      const Scalar u_virtual = p_.k(c) * law_[c](e) - eso_[c].z2() - known_then(c);  // eq 9
      td_[c].step(u_virtual);                                                    // eq 11
      out.u(c) = td_[c].x1() + pred * td_[c].x2();                               // eq 12
      out.u_rate(c) = acceleration_ == Feedforward::kDerivative ? td_[c].x2() + pred * td_[c].acceleration()
                      : acceleration_ == Feedforward::kRate     ? td_[c].x2()
                                                                : Scalar(0);
      out.virtual_control(c) = u_virtual;
      const Scalar acting = !smith_ ? u_virtual : in_flight_.empty() ? out.u(c) : in_flight_[oldest_](c);
      eso_[c].step(lambda(c), acting + known(c));                                // eq 8
    }
    out.valid = detail::all_finite(out.u) && detail::all_finite(out.u_rate);
    if (!out.valid) return held();  // cannot happen with finite inputs and valid parameters; a guard
    if (!in_flight_.empty()) {  // the newest command replaces the one that has now acted
      in_flight_[oldest_] = out.u;
      oldest_ = (oldest_ + 1) % in_flight_.size();
    }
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

  enum class Feedforward { kDerivative, kRate, kNone };

  PairControllerParams<Scalar> p_{};
  Scalar tau_{0};
  Feedforward acceleration_{Feedforward::kDerivative};
  bool smith_{false};
  Scalar lead_{0};  // eq 12's tau ("paper"), else 0
  Scalar h_{Scalar(0.01)};
  std::vector<Vector4<Scalar>> in_flight_{};  // "smith": the last n commands, a ring; oldest_ is u(k - n)
  std::size_t oldest_{0};
  Eso2<Scalar> eso_[4]{};
  TrackingDifferentiator<Scalar> td_[4]{};
  Fal<Scalar> law_[4]{};
  PairCommand<Scalar> last_{};
};

}  // namespace quadform
