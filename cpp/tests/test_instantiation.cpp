// Every template instantiated for float and double, so that every member compiles in both (embedded code
// uses float).
#include <gtest/gtest.h>

#include "quadform/quadform.hpp"

namespace quadform {
#define QUADFORM_INSTANTIATE(S)                \
  template class Fal<S>;                       \
  template struct FhanConstants<S>;            \
  template TrackingMetrics<S> tracking_metrics(const TrackingRecord<S>&, S, S); \
  template class TrackingDifferentiator<S>;    \
  template class Eso2<S>;                      \
  template class Eso3<S>;                      \
  template struct Eso2Params<S>;               \
  template struct Eso3Params<S>;               \
  template class Mixer<S>;                     \
  template class Quadrotor<S>;                 \
  template struct QuadrotorParams<S>;          \
  template struct GustParams<S>;               \
  template class OuterLoop<S>;                 \
  template class InnerLoop<S>;                 \
  template class PositionArranger<S>;          \
  template class AttitudeArranger<S>;          \
  template struct LadrcParams<S>;              \
  template class LinearAdrc<S>;                \
  template struct PidParams<S>;                \
  template class PidCascade<S>;                \
  template struct GateParams<S>;               \
  template class MeasurementGate<S>;           \
  template struct TrackingControllerParams<S>; \
  template class TrackingController<S>;        \
  template struct TrackingScenario<S>;         \
  template struct TrackingRecord<S>;           \
  template TrackingRecord<S> simulate_tracking(const TrackingScenario<S>&, const std::atomic<bool>*);  \
  template struct FormationParams<S>;                                       \
  template class PairController<S>;                                         \
  template class Link<S>;                                                   \
  template struct LeaderTrajectory<S>;                                      \
  template struct FormationScenario<S>;                                     \
  template struct FormationRecord<S>;                                       \
  template class FormationSimulation<S>;                                    \
  template class ClosestPair<S>;                                            \
  template FormationScenario<S> grid_formation(FormationScenario<S>, std::size_t, S, std::size_t); \
  template FormationRecord<S> simulate_formation(const FormationScenario<S>&, const std::atomic<bool>*, unsigned);
QUADFORM_INSTANTIATE(float)
QUADFORM_INSTANTIATE(double)
#undef QUADFORM_INSTANTIATE
}  // namespace quadform

TEST(Instantiation, FloatControllerHoldsHover) {
  quadform::TrackingScenario<float> sc;
  sc.sim.duration = 5.0f;
  sc.disturbance.gust_x = sc.disturbance.gust_y = sc.disturbance.gust_z = 0.0f;
  sc.reference.position << 0.0f, 0.0f, 0.0f;
  sc.reference.psi_deg = 0.0f;
  ASSERT_FALSE(sc.validate());
  const auto rec = quadform::simulate_tracking(sc);
  EXPECT_FALSE(rec.diverged);
  EXPECT_LT(rec.state.row(rec.rows - 1).head<3>().norm(), 1e-3f);
  for (const char* kind : {"ladrc", "pid"}) {  // the baselines fly in float too
    sc.control.kind = kind;
    sc.control.td.r_xi = 10.0f;  // the tuned attitude TDs, as the baselines' gains assume
    sc.control.td.r_omega = 20.0f;
    sc.sim.duration = 15.0f;
    sc.reference.position << 0.5f, 0.0f, 0.5f;
    const auto r = quadform::simulate_tracking(sc);
    EXPECT_FALSE(r.diverged) << kind;
    EXPECT_LT((r.state.row(r.rows - 1).head<3>().transpose() - sc.reference.position).norm(), 0.05f) << kind;
  }
}
