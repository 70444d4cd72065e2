"""ADRC primitives, written from the paper and docs/algorithm.md section 1.

Everything here is a plain function on floats or NumPy arrays (element-wise, ``sign(0) = 0``):

* :func:`fal` -- the nonlinear gain of eq 8 (erratum 5: Han's fal, the print is garbled);
* :func:`fhan` and :func:`fhan_fsg` -- Han's time-optimal synthesis function, the paper's ``fst`` of
  eq 11 (ref [11]), in the two published forms;
* :func:`td_step` -- one step of the tracking differentiator of eq 11;
* :func:`eso2_step` -- one step of the second-order ESO of eq 8 / eq 23 (erratum 2: gain times h);
* :func:`eso3_step` -- one step of the third-order ESO of eq 27;
* :func:`eso_error_matrix_2`, :func:`eso_error_matrix_3`, :func:`eso_spectral_radius_2`,
  :func:`eso_spectral_radius_3` -- the linearised discrete error dynamics of an observer.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from ._typing import FloatArray

__all__ = [
    "fal",
    "fhan",
    "fsg",
    "fhan_fsg",
    "wrap_angle",
    "td_step",
    "eso2_step",
    "eso3_step",
    "eso_error_matrix_2",
    "eso_error_matrix_3",
    "eso_spectral_radius_2",
    "eso_spectral_radius_3",
]


def _out(value: FloatArray, *inputs: ArrayLike) -> float | FloatArray:
    """Return a Python float when every input was a scalar, else the array."""
    if all(np.ndim(x) == 0 for x in inputs):
        return float(value)
    return value


# Fast paths on Python floats.  The controllers call these primitives on a few numbers at a time, where NumPy's
# per-call overhead is most of the cost.  On numbers, and on 1-D arrays of at most _SMALL elements (numbers
# broadcast), each primitive is evaluated element by element on Python floats with the same IEEE operations, in the
# same order, as its array form below, so that both give the same bits.  Two things keep it so: the power is
# NumPy's ``np.power`` (a SIMD routine that may differ from the C library's ``pow`` in the last bit), and an input
# that is not finite, or that would divide by zero or take the square root of a negative number, is left to the
# array form (its inf, NaN and warnings are NumPy's).

#: The longest 1-D array the element-wise fast path takes (longer ones: the array form).
_SMALL = 16
#: The (native) float64 dtype of the arrays the fast path takes.
_FLOAT64 = np.dtype(np.float64)


def _number(x: object) -> bool:
    """Whether ``x`` is a real Python or NumPy float, or a Python int (not a bool, not an array)."""
    return isinstance(x, (float, int)) and not isinstance(x, bool)


def _small_columns(values: tuple[ArrayLike, ...]) -> list[list[float]] | None:
    """``values`` as columns of Python floats, when each is a number or a 1-D float array, the arrays all of one
    length n (1 <= n <= _SMALL, at least one array; the numbers repeated n times).  None otherwise."""
    n = 0
    for value in values:
        if type(value) is np.ndarray:
            if value.dtype is not _FLOAT64 or value.ndim != 1:
                return None
            length = len(value)
            if not n:
                if not 0 < length <= _SMALL:
                    return None
                n = length
            elif length != n:
                return None
        elif type(value) is not float and not _number(value):
            return None
    if not n:
        return None
    columns: list[list[float]] = [
        value.tolist() if type(value) is np.ndarray else [float(value)] * n  # type: ignore[arg-type]
        for value in values
    ]
    return columns


def _sign(x: float) -> float:
    """``np.sign`` of a finite float: 1, -1, or 0 for both zeros."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@lru_cache(maxsize=256)
def _fal_inner_gain(alpha: float, delta: float) -> float:
    """``delta^(1 - alpha)``, the divisor of fal's linear branch (constant for an observer: computed once)."""
    return float(np.power(delta, 1.0 - alpha))


def _fal_float(e: float, alpha: float, delta: float) -> float:
    """:func:`fal` of three floats."""
    if math.isfinite(e) and math.isfinite(alpha) and math.isfinite(delta):
        abs_e = abs(e)
        if abs_e > delta:
            return float(np.power(abs_e, alpha)) * _sign(e)
        gain = _fal_inner_gain(alpha, delta)
        if gain != 0.0:
            return e / gain
    return float(_fal_array(e, alpha, delta))


def _fhan_float(x1: float, x2: float, r: float, h0: float) -> float:
    """:func:`fhan` of four floats."""
    d = r * h0
    if math.isfinite(x1) and math.isfinite(x2) and math.isfinite(r) and math.isfinite(h0) and d != 0.0:
        d0 = h0 * d
        y = x1 + h0 * x2
        radicand = d * d + 8.0 * r * abs(y)
        if radicand >= 0.0 and math.isfinite(radicand):
            a0 = math.sqrt(radicand)
            a = x2 + 0.5 * (a0 - d) * _sign(y) if abs(y) > d0 else x2 + y / h0
            if math.isfinite(a):
                return -r * _sign(a) if abs(a) > d else -r * a / d
    return float(_fhan_array(x1, x2, r, h0))


def _wrap_float(angle: float) -> float:
    """:func:`wrap_angle` of a float (Python's ``%`` on floats is NumPy's ``np.mod``: the divisor's sign)."""
    if math.isfinite(angle):
        return math.pi - (math.pi - angle) % (2.0 * math.pi)
    return float(_wrap_array(angle))


@overload
def fal(e: float, alpha: float, delta: float) -> float: ...
@overload
def fal(e: ArrayLike, alpha: ArrayLike, delta: ArrayLike) -> float | FloatArray: ...
def fal(e: ArrayLike, alpha: ArrayLike, delta: ArrayLike) -> float | FloatArray:
    """Han's fal function (eq 8, erratum 5).

    ``fal(e) = |e|^alpha sign(e)`` for ``|e| > delta`` and ``e / delta^(1 - alpha)`` otherwise.
    Odd, and continuous at ``|e| = delta`` where both branches give ``delta^alpha``.
    Requires ``delta > 0`` and ``alpha`` in (0, 1].
    """
    if type(e) is float and type(alpha) is float and type(delta) is float:  # (the common case: no conversion)
        return _fal_float(e, alpha, delta)
    if _number(e) and _number(alpha) and _number(delta):
        return _fal_float(float(e), float(alpha), float(delta))  # type: ignore[arg-type]
    columns = _small_columns((e, alpha, delta))
    if columns is not None:
        return np.array([_fal_float(*args) for args in zip(*columns)])
    return _fal_array(e, alpha, delta)


def _fal_array(e: ArrayLike, alpha: ArrayLike, delta: ArrayLike) -> float | FloatArray:
    """:func:`fal`, the array form."""
    e_arr = np.asarray(e, dtype=float)
    alpha_arr = np.asarray(alpha, dtype=float)
    delta_arr = np.asarray(delta, dtype=float)
    abs_e = np.abs(e_arr)
    outer = np.power(abs_e, alpha_arr) * np.sign(e_arr)
    inner = e_arr / np.power(delta_arr, 1.0 - alpha_arr)
    return _out(np.where(abs_e > delta_arr, outer, inner), e, alpha, delta)


@overload
def fhan(x1: float, x2: float, r: float, h0: float) -> float: ...
@overload
def fhan(x1: ArrayLike, x2: ArrayLike, r: ArrayLike, h0: ArrayLike) -> float | FloatArray: ...
def fhan(x1: ArrayLike, x2: ArrayLike, r: ArrayLike, h0: ArrayLike) -> float | FloatArray:
    """Han's time-optimal synthesis function ``fhan`` (the paper's ``fst``, eq 11 / ref [11]).

    The form of docs/algorithm.md section 1::

        d  = r h0,  d0 = h0 d,  y = x1 + h0 x2,  a0 = sqrt(d^2 + 8 r |y|)
        a  = x2 + (a0 - d)/2 sign(y)   if |y| > d0,   x2 + y/h0   otherwise
        fhan = -r sign(a)              if |a| > d,    -r a/d      otherwise

    ``r > 0`` is the speed factor (the bound on the returned value), ``h0 > 0`` the filter factor.
    """
    if type(x1) is float and type(x2) is float and type(r) is float and type(h0) is float:
        return _fhan_float(x1, x2, r, h0)
    if _number(x1) and _number(x2) and _number(r) and _number(h0):
        return _fhan_float(float(x1), float(x2), float(r), float(h0))  # type: ignore[arg-type]
    columns = _small_columns((x1, x2, r, h0))
    if columns is not None:
        return np.array([_fhan_float(*args) for args in zip(*columns)])
    return _fhan_array(x1, x2, r, h0)


def _fhan_array(x1: ArrayLike, x2: ArrayLike, r: ArrayLike, h0: ArrayLike) -> float | FloatArray:
    """:func:`fhan`, the array form."""
    x1_arr = np.asarray(x1, dtype=float)
    x2_arr = np.asarray(x2, dtype=float)
    r_arr = np.asarray(r, dtype=float)
    h0_arr = np.asarray(h0, dtype=float)
    d = r_arr * h0_arr
    d0 = h0_arr * d
    y = x1_arr + h0_arr * x2_arr
    a0 = np.sqrt(d * d + 8.0 * r_arr * np.abs(y))
    a = np.where(np.abs(y) > d0, x2_arr + 0.5 * (a0 - d) * np.sign(y), x2_arr + y / h0_arr)
    value = np.where(np.abs(a) > d, -r_arr * np.sign(a), -r_arr * a / d)
    return _out(value, x1, x2, r, h0)


def fsg(x: ArrayLike, d: ArrayLike) -> FloatArray:
    """``fsg(x, d) = (sign(x + d) - sign(x - d)) / 2``: 1 inside (-d, d), 0 outside, 1/2 on the edge."""
    x_arr = np.asarray(x, dtype=float)
    return 0.5 * (np.sign(x_arr + d) - np.sign(x_arr - d))


@overload
def fhan_fsg(x1: float, x2: float, r: float, h0: float) -> float: ...
@overload
def fhan_fsg(x1: ArrayLike, x2: ArrayLike, r: ArrayLike, h0: ArrayLike) -> float | FloatArray: ...
def fhan_fsg(x1: ArrayLike, x2: ArrayLike, r: ArrayLike, h0: ArrayLike) -> float | FloatArray:
    """The other published form of ``fhan``, written with :func:`fsg` (docs/algorithm.md section 1).

    Han's book form, with ``d = r h0^2`` (all intermediate values are ``h0`` times those of
    :func:`fhan`)::

        a0 = h0 x2,  y = x1 + a0,  a1 = sqrt(d (d + 8 |y|)),  a2 = a0 + sign(y) (a1 - d)/2
        a  = (a0 + y) fsg(y, d) + a2 (1 - fsg(y, d))
        fhan = -r (a/d) fsg(a, d) - r sign(a) (1 - fsg(a, d))

    It equals :func:`fhan` everywhere except exactly on the branch boundaries, where ``fsg = 1/2``.
    """
    x1_arr = np.asarray(x1, dtype=float)
    x2_arr = np.asarray(x2, dtype=float)
    r_arr = np.asarray(r, dtype=float)
    h0_arr = np.asarray(h0, dtype=float)
    d = r_arr * h0_arr * h0_arr
    a0 = h0_arr * x2_arr
    y = x1_arr + a0
    a1 = np.sqrt(d * (d + 8.0 * np.abs(y)))
    a2 = a0 + np.sign(y) * (a1 - d) / 2.0
    s_y = fsg(y, d)
    a = (a0 + y) * s_y + a2 * (1.0 - s_y)
    s_a = fsg(a, d)
    value = -r_arr * (a / d) * s_a - r_arr * np.sign(a) * (1.0 - s_a)
    return _out(value, x1, x2, r, h0)


@overload
def wrap_angle(angle: float) -> float: ...
@overload
def wrap_angle(angle: ArrayLike) -> float | FloatArray: ...
def wrap_angle(angle: ArrayLike) -> float | FloatArray:
    """Wrap an angle (rad) to (-pi, pi]."""
    if type(angle) is float:
        return _wrap_float(angle)
    if _number(angle):
        return _wrap_float(float(angle))  # type: ignore[arg-type]
    columns = _small_columns((angle,))
    if columns is not None:
        return np.array([_wrap_float(a) for a in columns[0]])
    return _wrap_array(angle)


def _wrap_array(angle: ArrayLike) -> float | FloatArray:
    """:func:`wrap_angle`, the array form."""
    a = np.asarray(angle, dtype=float)
    wrapped = np.pi - np.mod(np.pi - a, 2.0 * np.pi)
    return _out(wrapped, angle)


def td_step(x1: ArrayLike, x2: ArrayLike, v: ArrayLike, r: ArrayLike, h0: ArrayLike, h: float,
            wrap: ArrayLike = False) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One step of the tracking differentiator (eq 11, with ``fst = fhan``).

    ::

        a  = fhan(x1 - v, x2, r, h0)
        x1 <- x1 + h x2
        x2 <- x2 + h a

    Both updates use the values before the step.  ``wrap`` (bool or boolean array, element-wise)
    wraps the difference ``x1 - v`` to (-pi, pi] (yaw).  Returns ``(x1_new, x2_new, a)``: the
    arranged signal, its derivative and its second derivative (the value used in this step).
    """
    columns = _small_columns((x1, x2, v, r, h0))
    flags = np.asarray(wrap, dtype=bool)
    if columns is not None and flags.shape in ((), (len(columns[0]),)):
        # element by element on floats (the same operations as the array form below)
        wraps = [bool(flags)] * len(columns[0]) if flags.ndim == 0 else flags.tolist()
        x1_new, x2_new, acc = [], [], []
        for x1_i, x2_i, v_i, r_i, h0_i, wrap_i in zip(*columns, wraps):
            diff = x1_i - v_i
            a_i = _fhan_float(_wrap_float(diff) if wrap_i else diff, x2_i, r_i, h0_i)
            x1_new.append(x1_i + h * x2_i)
            x2_new.append(x2_i + h * a_i)
            acc.append(a_i)
        return np.array(x1_new), np.array(x2_new), np.array(acc)
    x1 = np.asarray(x1, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    diff = x1 - np.asarray(v, dtype=float)
    diff = np.where(wrap, wrap_angle(diff), diff)
    a = np.asarray(fhan(diff, x2, r, h0), dtype=float)
    return x1 + h * x2, x2 + h * a, a


def eso2_step(z1: FloatArray, z2: FloatArray, y: float | FloatArray, b: float | FloatArray,
              beta1: float | FloatArray, beta2: float | FloatArray, alpha: ArrayLike, delta: ArrayLike,
              h: float) -> tuple[FloatArray, FloatArray]:
    """One step of the second-order nonlinear ESO (eq 8 and eq 23 with erratum 2).

    Plant ``y' = b + d`` with ``b`` the known (modelled) input term and ``d`` unknown::

        e  = z1 - y
        z1 <- z1 + h (-beta1 e + b + z2)
        z2 <- z2 - h beta2 fal(e, alpha, delta)

    Erratum 2: eq 23 prints ``z1 - beta01 e + h(...)``; the gain is multiplied by ``h`` as in eq 8.
    Returns ``(z1_new, z2_new)``; ``z2`` estimates ``d``.
    """
    columns = _small_columns((z1, z2, y, b, beta1, beta2, alpha, delta))
    if columns is not None:  # element by element on floats (the same operations as the array form below)
        z1_next, z2_next = [], []
        for z1_i, z2_i, y_i, b_i, beta1_i, beta2_i, alpha_i, delta_i in zip(*columns):
            e_i = z1_i - y_i
            z1_next.append(z1_i + h * (-beta1_i * e_i + b_i + z2_i))
            z2_next.append(z2_i - h * beta2_i * _fal_float(e_i, alpha_i, delta_i))
        return np.array(z1_next), np.array(z2_next)
    e = np.asarray(z1, dtype=float) - y
    z1_new = z1 + h * (-beta1 * e + b + z2)
    z2_new = z2 - h * beta2 * np.asarray(fal(e, alpha, delta))
    return z1_new, z2_new


def eso3_step(z1: FloatArray, z2: FloatArray, z3: FloatArray, y: float | FloatArray, b: float | FloatArray,
              beta1: float | FloatArray, beta2: float | FloatArray, beta3: float | FloatArray, alpha1: ArrayLike,
              alpha2: ArrayLike, delta: ArrayLike, h: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One step of the third-order nonlinear ESO (eq 27, erratum 3 for ``b``).

    Plant ``y'' = b + d`` with ``b`` the known (modelled) input term and ``d`` unknown::

        e  = z1 - y
        z1 <- z1 + h (-beta1 e + z2)
        z2 <- z2 + h (-beta2 fal(e, alpha1, delta) + b + z3)
        z3 <- z3 - h beta3 fal(e, alpha2, delta)

    All updates use the values before the step.  Returns ``(z1, z2, z3)``; ``z2`` estimates ``y'``
    and ``z3`` estimates ``d``.
    """
    columns = _small_columns((z1, z2, z3, y, b, beta1, beta2, beta3, alpha1, alpha2, delta))
    if columns is not None:  # element by element on floats (the same operations as the array form below)
        z1_next, z2_next, z3_next = [], [], []
        for z1_i, z2_i, z3_i, y_i, b_i, beta1_i, beta2_i, beta3_i, alpha1_i, alpha2_i, delta_i in zip(*columns):
            e_i = z1_i - y_i
            z1_next.append(z1_i + h * (-beta1_i * e_i + z2_i))
            z2_next.append(z2_i + h * (-beta2_i * _fal_float(e_i, alpha1_i, delta_i) + b_i + z3_i))
            z3_next.append(z3_i - h * beta3_i * _fal_float(e_i, alpha2_i, delta_i))
        return np.array(z1_next), np.array(z2_next), np.array(z3_next)
    e = np.asarray(z1, dtype=float) - y
    z1_new = z1 + h * (-beta1 * e + z2)
    z2_new = z2 + h * (-beta2 * np.asarray(fal(e, alpha1, delta)) + b + z3)
    z3_new = z3 - h * beta3 * np.asarray(fal(e, alpha2, delta))
    return z1_new, z2_new, z3_new


def eso_error_matrix_2(beta1: float, beta2: float, alpha: float, delta: float, h: float) -> FloatArray:
    """Linearised error matrix of the 2nd-order ESO (docs/algorithm.md section 1).

    About ``e = 0`` the fal is ``e / delta^(1 - alpha)``, so with ``l1 = beta1``,
    ``l2 = beta2 / delta^(1 - alpha)``: ``A = [[1 - h l1, h], [-h l2, 1]]``.
    """
    l1 = beta1
    l2 = beta2 / delta ** (1.0 - alpha)
    return np.array([[1.0 - h * l1, h], [-h * l2, 1.0]])


def eso_error_matrix_3(beta1: float, beta2: float, beta3: float, alpha1: float, alpha2: float, delta: float,
                       h: float) -> FloatArray:
    """Linearised error matrix of the 3rd-order ESO (docs/algorithm.md section 1).

    ``l1 = beta1``, ``l2 = beta2 / delta^(1 - alpha1)``, ``l3 = beta3 / delta^(1 - alpha2)``::

        A = [[1 - h l1, h, 0], [-h l2, 1, h], [-h l3, 0, 1]]
    """
    l1 = beta1
    l2 = beta2 / delta ** (1.0 - alpha1)
    l3 = beta3 / delta ** (1.0 - alpha2)
    return np.array([[1.0 - h * l1, h, 0.0], [-h * l2, 1.0, h], [-h * l3, 0.0, 1.0]])


def eso_spectral_radius_2(beta1: float, beta2: float, alpha: float, delta: float, h: float) -> float:
    """Spectral radius of :func:`eso_error_matrix_2`; the observer is stable iff it is < 1."""
    return float(np.max(np.abs(np.linalg.eigvals(eso_error_matrix_2(beta1, beta2, alpha, delta, h)))))


def eso_spectral_radius_3(beta1: float, beta2: float, beta3: float, alpha1: float, alpha2: float, delta: float,
                          h: float) -> float:
    """Spectral radius of :func:`eso_error_matrix_3`; the observer is stable iff it is < 1."""
    matrix = eso_error_matrix_3(beta1, beta2, beta3, alpha1, alpha2, delta, h)
    return float(np.max(np.abs(np.linalg.eigvals(matrix))))
