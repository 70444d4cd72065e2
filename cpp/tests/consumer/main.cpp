// Hover for one second with the installed library's blocks (quadform::quadform: headers and Eigen only);
// exit 0 if the vehicle stays within 1 cm.
#include <cstdio>

#include <quadform/control/tracking_controller.hpp>
#include <quadform/plant/quadrotor.hpp>

int main() {
  quadform::QuadrotorParamsd plant;
  quadform::TrackingControllerParamsd params;
  quadform::TrackingControllerd ctrl;
  if (auto err = ctrl.configure(plant, params, 0.01)) {
    std::printf("configure failed: %s\n", err->what().c_str());
    return 1;
  }
  quadform::State12<double> s = quadform::State12<double>::Zero();
  s(quadform::kZ) = 1.0;
  ctrl.reset(s);
  quadform::TrackingSetpoint<double> sp;
  sp.position << 0.0, 0.0, 1.0;
  const quadform::Quadrotord quad(plant);
  const auto calm = [](double) { return quadform::Vector3<double>::Zero().eval(); };
  for (int k = 0; k < 100; ++k) {
    const auto out = ctrl.step(s, sp);
    quad.integrate(s, out.rotor_speed, 0.01 * k, 0.01, 1, calm);
  }
  const double err = (s.head<3>() - sp.position).norm();
  std::printf("hover error after 1 s: %.3g m\n", err);
  return err < 0.01 ? 0 : 1;
}
