// The classical fixed-step RK4 of the plants (docs/algorithm.md section 2): `substeps` steps of period/substeps,
// stage times t_j + {0, dt/2, dt/2, dt}.
#pragma once

namespace quadform {
namespace detail {

/// Advances `x` from t over `period`; `f(x, in)` is the derivative, where `in = input(tau)` is what depends on
/// the stage time tau alone (a gust, the rotors' wrench through their lag): `input` must be a function of tau
/// alone. It is taken three times a sub-step, not four: stages 2 and 3 share t_j + dt/2 (the same values as
/// taking it at every stage). `after_substep(x)` runs after each sub-step (e.g. to normalise a quaternion).
template <typename State, typename Scalar, typename Input, typename Derivative, typename After>
void rk4_with_input(State& x, Scalar t, Scalar period, int substeps, const Input& input, const Derivative& f,
                    const After& after_substep) noexcept {
  const Scalar dt = period / Scalar(substeps);
  const Scalar half = dt / Scalar(2);
  for (int j = 0; j < substeps; ++j) {
    const Scalar tj = t + Scalar(j) * dt;
    const State k1 = f(x, input(tj));
    const auto mid = input(tj + half);
    const State k2 = f(State(x + half * k1), mid);
    const State k3 = f(State(x + half * k2), mid);
    const State k4 = f(State(x + dt * k3), input(tj + dt));
    x += (dt / Scalar(6)) * (k1 + Scalar(2) * k2 + Scalar(2) * k3 + k4);
    after_substep(x);
  }
}

/// The same with `f(x, tau)` given the stage time itself.
template <typename State, typename Scalar, typename Derivative, typename After>
void rk4(State& x, Scalar t, Scalar period, int substeps, const Derivative& f, const After& after_substep) noexcept {
  rk4_with_input(x, t, period, substeps, [](Scalar tau) { return tau; }, f, after_substep);
}

template <typename State, typename Scalar, typename Derivative>
void rk4(State& x, Scalar t, Scalar period, int substeps, const Derivative& f) noexcept {
  rk4(x, t, period, substeps, f, [](State&) {});
}

}  // namespace detail
}  // namespace quadform
