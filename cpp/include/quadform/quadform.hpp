// quadform: cooperative multi-quadrotor control after Du, Pu, Yi (ADRC formation + DI/back-stepping tracking).
// Umbrella header: includes every public header of the library.
#pragma once

#include "quadform/adrc/eso2.hpp"
#include "quadform/adrc/eso3.hpp"
#include "quadform/adrc/fal.hpp"
#include "quadform/adrc/fhan.hpp"
#include "quadform/adrc/tracking_differentiator.hpp"
#include "quadform/control/desired_attitude.hpp"
#include "quadform/control/inner_loop.hpp"
#include "quadform/control/outer_loop.hpp"
#include "quadform/control/reference_arranger.hpp"
#include "quadform/control/tracking_controller.hpp"
#include "quadform/control/tracking_params.hpp"
#include "quadform/plant/gust.hpp"
#include "quadform/plant/mixer.hpp"
#include "quadform/plant/quadrotor.hpp"
#include "quadform/plant/quadrotor_params.hpp"
#include "quadform/plant/types.hpp"
#include "quadform/sim/tracking_sim.hpp"
