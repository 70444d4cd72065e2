// The 12-state quadrotor model of paper eq 5, driven by rotor speeds through eq 6, and its RK4 integrator.
#pragma once

#include <cmath>

#include "quadform/detail/attitude_trig.hpp"
#include "quadform/detail/rk4.hpp"
#include "quadform/plant/mixer.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

template <typename Scalar>
class Quadrotor {
 public:
  Quadrotor() = default;
  /// Requires valid parameters (QuadrotorParams::validate()).
  explicit Quadrotor(const QuadrotorParams<Scalar>& p) : p_(p), mixer_(p) {}

  /// Eq 5 as printed (Euler-angle rates equal body rates: xi' = Omega), with an acceleration disturbance
  /// `d` = (Delta f_x, Delta f_y, Delta f_z) and the wrench u = (F, tau_phi, tau_theta, tau_psi). For N
  /// vehicles in Lanes<N> (simd/lanes.hpp), `d` is one disturbance for all or one per lane.
  template <typename Value, typename DisturbanceVector>
  State12<Value> derivative(const State12<Value>& s, const Wrench<Value>& u,
                            const DisturbanceVector& d) const noexcept {
    const detail::AttitudeTrig<Value> a(s);
    return derivative(s, a, u, d);
  }
  /// The same with the sines and cosines of `s`'s angles given (`a` = AttitudeTrig(s): a caller that needs them
  /// too, for the drag, computes them once).
  template <typename Value, typename DisturbanceVector>
  State12<Value> derivative(const State12<Value>& s, const detail::AttitudeTrig<Value>& a, const Wrench<Value>& u,
                            const DisturbanceVector& d) const noexcept {
    const Value sphi = a.sphi, cphi = a.cphi, sth = a.sth, cth = a.cth, spsi = a.spsi, cpsi = a.cpsi;
    const Value f_m = u(0) / p_.mass;
    const Scalar ix = p_.inertia_x, iy = p_.inertia_y, iz = p_.inertia_z;
    const Value p = s(kP), q = s(kQ), r = s(kR);
    State12<Value> ds;
    ds(kX) = s(kU);
    ds(kY) = s(kV);
    ds(kZ) = s(kW);
    ds(kU) = (spsi * sphi + cpsi * sth * cphi) * f_m + d(0);
    ds(kV) = (-cpsi * sphi + spsi * sth * cphi) * f_m + d(1);
    ds(kW) = (cth * cphi) * f_m - p_.gravity + d(2);
    ds(kPhi) = p;
    ds(kTheta) = q;
    ds(kPsi) = r;
    ds(kP) = (iy - iz) / ix * q * r + u(1) / ix;
    ds(kQ) = (iz - ix) / iy * p * r + u(2) / iy;
    ds(kR) = (ix - iy) / iz * p * q + u(3) / iz;
    return ds;
  }

  /// Advances `s` from time t over `period` with the rotor speeds held (zero-order hold), by `substeps`
  /// classical RK4 steps; `disturbance(t)` gives the acceleration disturbance at each stage time, a function of t
  /// alone (called three times a sub-step: stages 2 and 3 share their time, detail::rk4_with_input).
  template <typename Value, typename Disturbance>
  void integrate(State12<Value>& s, const RotorSpeeds<Value>& w, Scalar t, Scalar period, int substeps,
                 const Disturbance& disturbance) const noexcept {
    const Wrench<Value> u = mixer_.wrench(w);
    detail::rk4_with_input(
        s, t, period, substeps, disturbance,
        [&](const State12<Value>& x, const auto& d) { return derivative(x, u, d); }, [](State12<Value>&) {});
  }

  const QuadrotorParams<Scalar>& params() const noexcept { return p_; }
  const Mixer<Scalar>& mixer() const noexcept { return mixer_; }

 private:
  QuadrotorParams<Scalar> p_{};
  Mixer<Scalar> mixer_{};
};

using Quadrotord = Quadrotor<double>;
using Quadrotorf = Quadrotor<float>;

}  // namespace quadform
