// The classical fixed-step RK4 of the plants (docs/algorithm.md section 2): `substeps` steps of period/substeps,
// stage times t_j + {0, dt/2, dt/2, dt}.
#pragma once

namespace quadform {
namespace detail {

/// Advances `x` from t over `period`; `f(x, t)` is the derivative; `after_substep(x)` runs after each sub-step
/// (e.g. to normalise a quaternion).
template <typename State, typename Scalar, typename Derivative, typename After>
void rk4(State& x, Scalar t, Scalar period, int substeps, const Derivative& f, const After& after_substep) noexcept {
  const Scalar dt = period / Scalar(substeps);
  const Scalar half = dt / Scalar(2);
  for (int j = 0; j < substeps; ++j) {
    const Scalar tj = t + Scalar(j) * dt;
    const State k1 = f(x, tj);
    const State k2 = f(State(x + half * k1), tj + half);
    const State k3 = f(State(x + half * k2), tj + half);
    const State k4 = f(State(x + dt * k3), tj + dt);
    x += (dt / Scalar(6)) * (k1 + Scalar(2) * k2 + Scalar(2) * k3 + k4);
    after_substep(x);
  }
}

template <typename State, typename Scalar, typename Derivative>
void rk4(State& x, Scalar t, Scalar period, int substeps, const Derivative& f) noexcept {
  rk4(x, t, period, substeps, f, [](State&) {});
}

}  // namespace detail
}  // namespace quadform
