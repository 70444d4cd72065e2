// quadform._core: the compiled library, one binding file per layer.
#include "common.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "quadform's compiled core: ADRC blocks, plant, tracking controller and simulations (double precision).";
  m.attr("__version__") = QUADFORM_VERSION;
  // A run of a batch that failed (e.g. its memory): RuntimeError subclass with `run` (0-based index in the
  // batch) and `reason`; raised after every worker has stopped, the interpreter usable.
  pybind11::exception<quadform::RunError>(m, "RunError", PyExc_RuntimeError);  // sets m.RunError
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const quadform::RunError& e) {
      const pybind11::object type = pybind11::module_::import("quadform._core").attr("RunError");
      pybind11::object error = type(e.what());
      error.attr("run") = e.run();
      error.attr("reason") = e.reason();
      PyErr_SetObject(type.ptr(), error.ptr());
    }
  });
  quadform::bindings::bind_adrc(m);
  quadform::bindings::bind_plant(m);
  quadform::bindings::bind_control(m);
  quadform::bindings::bind_sim(m);
  quadform::bindings::bind_formation(m);
}
