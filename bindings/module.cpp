// quadform._core: the compiled library, one binding file per layer.
#include "common.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "quadform's compiled core: ADRC blocks, plant, tracking controller and simulations (double precision).";
  m.attr("__version__") = QUADFORM_VERSION;
  quadform::bindings::bind_adrc(m);
  quadform::bindings::bind_plant(m);
  quadform::bindings::bind_control(m);
  quadform::bindings::bind_sim(m);
  quadform::bindings::bind_formation(m);
}
