// Linear ADRC (Gao 2003), the field's standard baseline (docs/algorithm.md section 7): one linear third-order
// ESO per channel with the bandwidth parameterisation beta = (3 w_o, 3 w_o^2, w_o^3), and a PD law with
// kp = w_c^2, kd = 2 w_c on the ESO's estimates, in the outer/inner structure of the paper's controller.
// Not in the paper.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "quadform/adrc/eso3.hpp"
#include "quadform/control/inner_loop.hpp"
#include "quadform/control/outer_loop.hpp"
#include "quadform/control/tracking_params.hpp"
#include "quadform/detail/attitude_trig.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

/// The six channels of the linear ADRC: x, y (outer), z, phi, theta, psi (inner).
template <typename Scalar>
class LinearAdrc {
 public:
  using Vector2 = Eigen::Matrix<Scalar, 2, 1>;
  enum Channel : int { kChX = 0, kChY, kChZ, kChPhi, kChTheta, kChPsi, kChannels };

  /// Keeps the previous configuration and returns the error if `p` (at control period h) or `plant` is invalid.
  Validation configure(const LadrcParams<Scalar>& p, const QuadrotorParams<Scalar>& plant, Scalar h) {
    detail::Checker check;
    check.adopt(p.validate(h)).nested("plant", plant.validate());
    if (!check.ok()) return check.result();
    plant_ = plant;
    const Scalar wc[kChannels] = {p.omega_c_xy, p.omega_c_xy, p.omega_c_z, p.omega_c_att, p.omega_c_att,
                                  p.omega_c_psi};
    const Scalar wo[kChannels] = {p.omega_o_xy, p.omega_o_xy, p.omega_o_z, p.omega_o_att, p.omega_o_att,
                                  p.omega_o_psi};
    for (int ch = 0; ch < kChannels; ++ch) {
      kp_[ch] = wc[ch] * wc[ch];
      kd_[ch] = Scalar(2) * wc[ch];
      eso_[ch] = Eso3<Scalar>(LadrcParams<Scalar>::eso(wo[ch], h));
    }
    return std::nullopt;
  }

  /// Each ESO at its measured output and rate, zero disturbance.
  void reset(const State12<Scalar>& s) noexcept {
    for (int ch = 0; ch < kChannels; ++ch) eso_[ch].reset(s(kOutput[ch]), s(kRate[ch]));
  }

  /// Section 7, step 2: (U1, U2) = G1(psi)^T (nu_x, nu_y).
  Vector2 virtual_control(const State12<Scalar>& s, const detail::AttitudeTrig<Scalar>& trig,
                          const HorizontalReference<Scalar>& ref, bool use_eso) const noexcept {
    Vector2 nu;
    for (int i = 0; i < 2; ++i) {
      nu(i) = law(s, i, ChannelReference<Scalar>{ref.position(i), ref.velocity(i), ref.acceleration(i)}, use_eso);
    }
    return OuterLoop<Scalar>::g1(trig.spsi, trig.cpsi).transpose() * nu;
  }

  /// Section 7, step 3: the vertical specific force [m/s^2].
  Scalar vertical_acceleration(const State12<Scalar>& s, const ChannelReference<Scalar>& z,
                               bool use_eso) const noexcept {
    return plant_.gravity + law(s, kChZ, z, use_eso);
  }

  /// Section 7, step 6: the torques, cancelling the modelled gyroscopic terms of the observers' input.
  Vector3<Scalar> torques(const State12<Scalar>& s, const ChannelReference<Scalar>& phi,
                          const ChannelReference<Scalar>& theta, const ChannelReference<Scalar>& psi,
                          bool use_eso) const noexcept {
    const Scalar ix = plant_.inertia_x, iy = plant_.inertia_y, iz = plant_.inertia_z;
    const Scalar p = s(kP), q = s(kQ), r = s(kR);
    Vector3<Scalar> tau;
    tau(0) = ix * (law(s, kChPhi, phi, use_eso) - (iy - iz) / ix * q * r);
    tau(1) = iy * (law(s, kChTheta, theta, use_eso) - (iz - ix) / iy * p * r);
    tau(2) = iz * (law(s, kChPsi, psi, use_eso) - (ix - iy) / iz * p * q);
    return tau;
  }

  /// Section 7, step 9: each ESO steps on its output and the known input of the applied wrench.
  void update_observers(const State12<Scalar>& s, const detail::AttitudeTrig<Scalar>& trig,
                        const Wrench<Scalar>& applied) noexcept {
    const Vector2 bxy = OuterLoop<Scalar>::known_input(trig, applied(0), plant_.mass);
    const Wrench<Scalar> b = InnerLoop<Scalar>::known_inputs(s, trig, applied, plant_);
    eso_[kChX].step(s(kX), bxy(0));
    eso_[kChY].step(s(kY), bxy(1));
    for (int i = 0; i < 4; ++i) eso_[kChZ + i].step(s(kOutput[kChZ + i]), b(i));
  }

  const Eso3<Scalar>& eso(Channel ch) const noexcept { return eso_[ch]; }

 private:
  static constexpr int kOutput[kChannels] = {kX, kY, kZ, kPhi, kTheta, kPsi};
  static constexpr int kRate[kChannels] = {kU, kV, kW, kP, kQ, kR};

  /// ref'' + kp (ref - z1) + kd (ref' - z2) - z3; the measurement and no disturbance without ESO; the psi
  /// error wrapped to (-pi, pi].
  Scalar law(const State12<Scalar>& s, int ch, const ChannelReference<Scalar>& ref, bool use_eso) const noexcept {
    const Eso3<Scalar>& e = eso_[ch];
    const Scalar y = use_eso ? e.z1() : s(kOutput[ch]);
    const Scalar rate = use_eso ? e.z2() : s(kRate[ch]);
    const Scalar error = ch == kChPsi ? wrap_angle(ref.value - y) : ref.value - y;
    return ref.acceleration + kp_[ch] * error + kd_[ch] * (ref.rate - rate) - (use_eso ? e.z3() : Scalar(0));
  }

  QuadrotorParams<Scalar> plant_{};
  Scalar kp_[kChannels]{}, kd_[kChannels]{};
  Eso3<Scalar> eso_[kChannels]{};
};

}  // namespace quadform
