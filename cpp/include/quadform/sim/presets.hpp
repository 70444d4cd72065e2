// The shipped presets (python/quadform/presets/*.toml) for C++ users: the scenario structs' defaults are the
// paper presets, and these functions make the tuned and robust ones. The TOML files are the source of truth;
// tests/test_presets.py pins every field of each function here equal to its file, and the C++ tests and
// benchmarks take their scenarios from here.
#pragma once

#include <optional>
#include <string_view>

#include "quadform/sim/formation_sim.hpp"
#include "quadform/sim/tracking_sim.hpp"

namespace quadform::presets {

/// The names of the shipped presets, as the TOML files and the command line spell them.
inline constexpr std::string_view kPaper = "paper";
inline constexpr std::string_view kTuned = "tuned";
inline constexpr std::string_view kRobust = "robust";

/// [control] of tracking_tuned.toml and formation_tuned.toml (each departure from Table 1 is marked TUNED in
/// the file, with its reason and measured effect).
template <typename Scalar = double>
TrackingControllerParams<Scalar> tuned_control() {
  TrackingControllerParams<Scalar> c;
  c.tilt_max_deg = Scalar(20);
  c.td.r_xy = Scalar(0.5);
  c.td.r_xi = Scalar(10);
  c.td.r_omega = Scalar(20);
  c.outer.k_x1 = c.outer.k_y1 = Scalar(5);
  c.outer.k_x2 = c.outer.k_y2 = Scalar(6);
  c.outer.beta_01 = Scalar(180);
  c.outer.beta_02 = Scalar(6000);
  c.inner.k_phi1 = c.inner.k_phi2 = Scalar(10);
  return c;
}

/// [control] of tracking_robust.toml and formation_robust.toml (marked ROBUST in the files).
template <typename Scalar = double>
TrackingControllerParams<Scalar> robust_control() {
  TrackingControllerParams<Scalar> c = tuned_control<Scalar>();
  c.td.r_xi = Scalar(10.7);
  c.td.r_omega = Scalar(21.5);
  c.outer.beta_01 = Scalar(118);
  c.outer.beta_02 = Scalar(605);
  c.inner.k_phi1 = c.inner.k_phi2 = c.inner.k_theta1 = c.inner.k_theta2 = Scalar(22.5);
  c.ladrc.omega_c_xy = Scalar(2);
  c.ladrc.omega_o_xy = Scalar(4);
  c.ladrc.omega_c_z = Scalar(4);
  c.ladrc.omega_o_z = Scalar(20);
  c.ladrc.omega_c_att = Scalar(8);
  c.ladrc.omega_o_att = Scalar(40);
  c.ladrc.omega_c_psi = Scalar(4);
  c.ladrc.omega_o_psi = Scalar(20);
  c.pid.ki_vel_xy = Scalar(1.5);
  c.pid.kp_rate_rp = Scalar(90);
  c.pid.ki_rate_rp = Scalar(120);
  c.pid.kd_rate_rp = Scalar(1.8000000000000003);  // 90 x 0.003 / 0.15 (baselines.py), as the file has it
  return c;
}

/// Simulation 1 in each preset (tracking_<name>.toml); the defaults are the paper's.
template <typename Scalar = double>
TrackingScenario<Scalar> tracking_paper() {
  return TrackingScenario<Scalar>{};
}
template <typename Scalar = double>
TrackingScenario<Scalar> tracking_tuned() {
  TrackingScenario<Scalar> sc;
  sc.control = tuned_control<Scalar>();
  return sc;
}
template <typename Scalar = double>
TrackingScenario<Scalar> tracking_robust() {
  TrackingScenario<Scalar> sc;
  sc.control = robust_control<Scalar>();
  return sc;
}

/// Simulation 2 in each preset (formation_<name>.toml); the defaults are the paper's (Table 2).
template <typename Scalar = double>
FormationScenario<Scalar> formation_paper() {
  return FormationScenario<Scalar>{};
}
template <typename Scalar = double>
FormationScenario<Scalar> formation_tuned() {
  FormationScenario<Scalar> sc;
  sc.control = tuned_control<Scalar>();
  sc.formation.beta_1.setConstant(Scalar(30));
  sc.formation.k.setConstant(Scalar(0.8));
  sc.formation.predictor = "smith";
  sc.formation.reference_leash = Scalar(1);
  sc.formation.acceleration_feedforward = "rate";
  sc.formation.leader_feedforward = "reference";
  return sc;
}
template <typename Scalar = double>
FormationScenario<Scalar> formation_robust() {
  FormationScenario<Scalar> sc;
  sc.control = robust_control<Scalar>();
  sc.formation.beta_1.setConstant(Scalar(30));
  sc.formation.k.setConstant(Scalar(0.7));
  sc.formation.predictor = "none";
  sc.formation.reference_leash = Scalar(1);
  sc.formation.acceleration_feedforward = "rate";
  return sc;
}

/// A preset by name (kPaper, kTuned, kRobust); nullopt for any other name.
template <typename Scalar = double>
std::optional<TrackingScenario<Scalar>> tracking(std::string_view name) {
  if (name == kPaper) return tracking_paper<Scalar>();
  if (name == kTuned) return tracking_tuned<Scalar>();
  if (name == kRobust) return tracking_robust<Scalar>();
  return std::nullopt;
}
template <typename Scalar = double>
std::optional<FormationScenario<Scalar>> formation(std::string_view name) {
  if (name == kPaper) return formation_paper<Scalar>();
  if (name == kTuned) return formation_tuned<Scalar>();
  if (name == kRobust) return formation_robust<Scalar>();
  return std::nullopt;
}

}  // namespace quadform::presets
