// Simulation 1 of the tuned preset with the installed library's simulations (quadform::sim, the umbrella
// header); exit 0 if it settles within 1 cm of the reference.
#include <cstdio>

#include <quadform/quadform.hpp>

int main() {
  const auto sc = quadform::presets::tracking_tuned();
  if (auto err = sc.validate()) {
    std::printf("invalid preset: %s\n", err->what().c_str());
    return 1;
  }
  const auto rec = quadform::simulate_tracking(sc);
  const long last = rec.rows - 1;
  const double err = (rec.state.row(last).head<3>().transpose() - sc.reference.position).norm();
  std::printf("Simulation 1 (tuned) error at %g s: %.3g m\n", rec.t(last), err);
  return !rec.diverged && err < 0.01 ? 0 : 1;
}
