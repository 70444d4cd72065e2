// Bindings of the adrc/ layer: fal, fhan, the tracking differentiator and the ESOs.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>

#include "common.hpp"
#include "quadform/adrc/eso2.hpp"
#include "quadform/adrc/eso3.hpp"
#include "quadform/adrc/fal.hpp"
#include "quadform/adrc/fhan.hpp"
#include "quadform/adrc/tracking_differentiator.hpp"

namespace quadform {
namespace bindings {

namespace {
/// Refuses a parameter outside its range (ValueError naming it) instead of returning NaN or inf silently.
void require(bool ok, const char* function, const char* name, double value, const char* allowed) {
  if (!ok) {
    throw py::value_error(std::string(function) + ": " + name + " = " + detail::num(value) +
                          " is out of range: allowed " + allowed);
  }
}
}  // namespace

void bind_adrc(py::module_& m) {
  m.def("fal",
        py::vectorize([](double e, double alpha, double delta) {
          require(alpha > 0 && alpha <= 1, "fal", "alpha", alpha, "(0, 1]");
          require(delta > 0 && std::isfinite(delta), "fal", "delta", delta, "(0, inf)");
          return fal(e, alpha, delta);
        }),
        py::arg("e"), py::arg("alpha"), py::arg("delta"),
        R"doc(Han's fal (paper eq 8), element-wise.

Parameters
----------
e : float or array_like
    Error.
alpha : float or array_like
    Exponent, in (0, 1].
delta : float or array_like
    Half-width of the linear zone, > 0.

Returns
-------
float or numpy.ndarray
    ``|e|**alpha * sign(e)`` where ``|e| > delta``, else ``e / delta**(1 - alpha)`` (NaN where ``e`` is NaN).

Raises
------
ValueError
    ``alpha`` or ``delta`` outside its range (named).
)doc");
  m.def("fhan",
        py::vectorize([](double x1, double x2, double r, double h0) {
          require(r > 0 && std::isfinite(r), "fhan", "r", r, "(0, inf)");
          require(h0 > 0 && std::isfinite(h0), "fhan", "h0", h0, "(0, inf)");
          return fhan(x1, x2, r, h0);
        }),
        py::arg("x1"), py::arg("x2"), py::arg("r"), py::arg("h0"),
        R"doc(Han's time-optimal synthesis function (the paper's ``fst`` of eq 11), element-wise.

Parameters
----------
x1, x2 : float or array_like
    Position and rate error of the double integrator.
r : float or array_like
    Speed factor (acceleration bound), > 0.
h0 : float or array_like
    Filter factor, > 0.

Returns
-------
float or numpy.ndarray
    The acceleration in ``[-r, r]`` (NaN where ``x1`` or ``x2`` is NaN).

Raises
------
ValueError
    ``r`` or ``h0`` outside its range (named).
)doc");

  py::class_<TdParams<double>>(m, "TdParams", "Parameters of a tracking differentiator (eq 11).")
      .def(py::init<>())
      .def(py::init([](double r, double h0, double h) { return TdParams<double>{r, h0, h}; }), py::arg("r"),
           py::arg("h0"), py::arg("h"))
      .def_readwrite("r", &TdParams<double>::r, "Speed factor, (0, inf).")
      .def_readwrite("h0", &TdParams<double>::h0, "[s] filter factor, [h, inf).")
      .def_readwrite("h", &TdParams<double>::h, "[s] sample period, (0, inf).")
      .def("validate", [](const TdParams<double>& p) { return validation_to_python(p.validate()); },
           "None if valid, else (field, message).");

  py::class_<TrackingDifferentiator<double>>(m, "TrackingDifferentiator",
                                             R"doc(Tracking differentiator of eq 11.

Parameters
----------
params : TdParams
    Validated; a bad field raises ValueError naming it.
wrap_error : bool
    Wrap ``x1 - v`` to (-pi, pi] (for yaw).
)doc")
      .def(py::init([](const TdParams<double>& p, bool wrap) {
             TrackingDifferentiator<double> td;
             raise_if_invalid(td.configure(p, wrap));
             return td;
           }),
           py::arg("params"), py::arg("wrap_error") = false)
      .def("reset", &TrackingDifferentiator<double>::reset, py::arg("x1"), py::arg("x2") = 0.0)
      .def("step", &TrackingDifferentiator<double>::step, py::arg("v"),
           "One sample with input v; False (state unchanged) if v is not finite.")
      .def_property_readonly("x1", &TrackingDifferentiator<double>::x1)
      .def_property_readonly("x2", &TrackingDifferentiator<double>::x2)
      .def_property_readonly("acceleration", &TrackingDifferentiator<double>::acceleration);

  py::class_<Eso2Params<double>>(m, "Eso2Params", "Parameters of the 2nd-order ESO (eq 8, 23).")
      .def(py::init<>())
      .def(py::init([](double b1, double b2, double alpha, double delta, double h) {
             return Eso2Params<double>{b1, b2, alpha, delta, h};
           }),
           py::arg("beta1"), py::arg("beta2"), py::arg("alpha"), py::arg("delta"), py::arg("h"))
      .def_readwrite("beta1", &Eso2Params<double>::beta1)
      .def_readwrite("beta2", &Eso2Params<double>::beta2)
      .def_readwrite("alpha", &Eso2Params<double>::alpha)
      .def_readwrite("delta", &Eso2Params<double>::delta)
      .def_readwrite("h", &Eso2Params<double>::h)
      .def("linearised_error_matrix", &Eso2Params<double>::linearised_error_matrix)
      .def("spectral_radius", &Eso2Params<double>::spectral_radius,
           "Spectral radius of the linearised discrete error dynamics; < 1 is stable.")
      .def("validate", [](const Eso2Params<double>& p) { return validation_to_python(p.validate()); });

  py::class_<Eso2<double>>(m, "Eso2", "Second-order ESO (eq 8, 23 with erratum 2). Raises ValueError if unstable.")
      .def(py::init([](const Eso2Params<double>& p) {
             Eso2<double> e;
             raise_if_invalid(e.configure(p));
             return e;
           }),
           py::arg("params"))
      .def("reset", &Eso2<double>::reset, py::arg("z1"), py::arg("z2") = 0.0)
      .def("step", &Eso2<double>::step, py::arg("y"), py::arg("b"),
           "One sample: measurement y, known input term b. False (state unchanged) if not finite.")
      .def_property_readonly("z1", &Eso2<double>::z1)
      .def_property_readonly("z2", &Eso2<double>::z2);

  py::class_<Eso3Params<double>>(m, "Eso3Params", "Parameters of the 3rd-order ESO (eq 27).")
      .def(py::init<>())
      .def(py::init([](double b1, double b2, double b3, double a1, double a2, double delta, double h) {
             return Eso3Params<double>{b1, b2, b3, a1, a2, delta, h};
           }),
           py::arg("beta1"), py::arg("beta2"), py::arg("beta3"), py::arg("alpha1"), py::arg("alpha2"),
           py::arg("delta"), py::arg("h"))
      .def_readwrite("beta1", &Eso3Params<double>::beta1)
      .def_readwrite("beta2", &Eso3Params<double>::beta2)
      .def_readwrite("beta3", &Eso3Params<double>::beta3)
      .def_readwrite("alpha1", &Eso3Params<double>::alpha1)
      .def_readwrite("alpha2", &Eso3Params<double>::alpha2)
      .def_readwrite("delta", &Eso3Params<double>::delta)
      .def_readwrite("h", &Eso3Params<double>::h)
      .def("linearised_error_matrix", &Eso3Params<double>::linearised_error_matrix)
      .def("spectral_radius", &Eso3Params<double>::spectral_radius)
      .def("validate", [](const Eso3Params<double>& p) { return validation_to_python(p.validate()); });

  py::class_<Eso3<double>>(m, "Eso3", "Third-order ESO (eq 27). Raises ValueError if unstable.")
      .def(py::init([](const Eso3Params<double>& p) {
             Eso3<double> e;
             raise_if_invalid(e.configure(p));
             return e;
           }),
           py::arg("params"))
      .def("reset", &Eso3<double>::reset, py::arg("z1"), py::arg("z2") = 0.0, py::arg("z3") = 0.0)
      .def("step", &Eso3<double>::step, py::arg("y"), py::arg("b"))
      .def_property_readonly("z1", &Eso3<double>::z1)
      .def_property_readonly("z2", &Eso3<double>::z2)
      .def_property_readonly("z3", &Eso3<double>::z3);
}

}  // namespace bindings
}  // namespace quadform
