"""The portable random numbers of the truth world (docs/algorithm.md section 6, "Random numbers").

Both implementations draw the same numbers, so that runs with a drawn truth, Dryden wind, independent gust
phases or onboard sensor noise are compared bit for bit (to rounding of the libm functions; the normals use
only ``ln``, and only outside ``|p - 1/2| <= 0.425``):

* :func:`mix64` -- SplitMix64's finaliser on 64-bit unsigned integers (wrapping arithmetic)::

      z ^= z >> 30; z *= 0xBF58476D1CE4E5B9; z ^= z >> 27; z *= 0x94D049BB133111EB; z ^= z >> 31

* :func:`derive_seed` -- ``mix(seed + 0x9E3779B97F4A7C15 (id + 1))``;
* :class:`Stream` -- the stream with key ``s``: ``o_j = mix(s + 0x9E3779B97F4A7C15 (j + 1))``, j = 0, 1, ...
  (SplitMix64 started at state ``s``), uniforms ``u_j = (o_j >> 11) 2^-53`` in [0, 1) and normals, one output
  each, by inversion (no longer Box-Muller on two uniforms): ``p_j = (2 (o_j >> 12) + 1) 2^-53``, an odd
  multiple of 2^-53 in (0, 1) (exact, as is ``1 - p_j``), and ``n_j = Phi^-1(p_j)``;
* :func:`normal_quantile` -- ``Phi^-1(p)`` by Wichura's AS 241 (PPND16): ``q = p - 1/2``; if ``|q| <= 0.425``,
  ``r = 0.180625 - q q`` and ``n = q A(r) / B(r)``; otherwise ``r = sqrt(-ln(min(p, 1 - p)))``,
  ``n = C(r - 1.6) / D(r - 1.6)`` if ``r <= 5``, else ``E(r - 5) / F(r - 5)``, and ``n = -n`` when ``q < 0``;
  each polynomial by Horner's rule from its highest coefficient, ``(((c7 x + c6) x + c5) ...) x + c0``
  (:func:`normal_quantiles` is the same on an array);
* :func:`vehicle_stream_key` -- vehicle i's four streams, keys
  ``derive_seed(sim.seed, 2^32 + 16 i + purpose)``: purpose 0 the truth draw (:data:`TRUTH`), 1 the gust
  phase (:data:`GUST`), 2 the wind (:data:`WIND`), 3 the sensors (:data:`SENSORS`).

Scalars are Python ints masked to 64 bits (exact); :func:`splitmix64_outputs` is the vectorised form on
``numpy.uint64`` arrays (which wrap on overflow), used for long realisations.
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._typing import FloatArray

__all__ = [
    "MASK64",
    "GAMMA",
    "TRUTH",
    "GUST",
    "WIND",
    "SENSORS",
    "mix64",
    "mix64_array",
    "derive_seed",
    "splitmix64_outputs",
    "normal_quantile",
    "normal_quantiles",
    "Stream",
    "vehicle_stream_key",
    "vehicle_stream",
]

MASK64 = (1 << 64) - 1
#: The golden-ratio increment of SplitMix64.
GAMMA = 0x9E3779B97F4A7C15
_M1 = 0xBF58476D1CE4E5B9
_M2 = 0x94D049BB133111EB
#: 2^-53: a 53-bit integer times this is a double in [0, 1).
_TWO_M53 = 1.0 / (1 << 53)

#: Purposes of a vehicle's four streams (section 6).
TRUTH, GUST, WIND, SENSORS = 0, 1, 2, 3

# The coefficients c0 .. c7 of AS 241's polynomials (Wichura 1988; the table of section 6): A / B in the
# centre (|q| <= 0.425), C / D in the near tail (r <= 5), E / F in the far tail.
_A = (3.3871328727963666080e0, 1.3314166789178437745e2, 1.9715909503065514427e3, 1.3731693765509461125e4,
      4.5921953931549871457e4, 6.7265770927008700853e4, 3.3430575583588128105e4, 2.5090809287301226727e3)
_B = (1.0, 4.2313330701600911252e1, 6.8718700749205790830e2, 5.3941960214247511077e3,
      2.1213794301586595867e4, 3.9307895800092710610e4, 2.8729085735721942674e4, 5.2264952788528545610e3)
_C = (1.42343711074968357734e0, 4.63033784615654529590e0, 5.76949722146069140550e0, 3.64784832476320460504e0,
      1.27045825245236838258e0, 2.41780725177450611770e-1, 2.27238449892691845833e-2, 7.74545014278341407640e-4)
_D = (1.0, 2.05319162663775882187e0, 1.67638483018380384940e0, 6.89767334985100004550e-1,
      1.48103976427480074590e-1, 1.51986665636164571966e-2, 5.47593808499534494600e-4, 1.05075007164441684324e-9)
_E = (6.65790464350110377720e0, 5.46378491116411436990e0, 1.78482653991729133580e0, 2.96560571828504891230e-1,
      2.65321895265761230930e-2, 1.24266094738807843860e-3, 2.71155556874348757815e-5, 2.01033439929228813265e-7)
_F = (1.0, 5.99832206555887937690e-1, 1.36929880922735805310e-1, 1.48753612908506148525e-2,
      7.86869131145613259100e-4, 1.84631831751005468180e-5, 1.42151175831644588870e-7, 2.04426310338993978564e-15)


def mix64(z: int) -> int:
    """SplitMix64's output function on one 64-bit unsigned integer (wrapping multiplication)."""
    z &= MASK64
    z ^= z >> 30
    z = (z * _M1) & MASK64
    z ^= z >> 27
    z = (z * _M2) & MASK64
    z ^= z >> 31
    return z


def mix64_array(z: ArrayLike) -> NDArray[np.uint64]:
    """:func:`mix64` element-wise on a ``numpy.uint64`` array (numpy's unsigned arithmetic wraps)."""
    z = np.asarray(z, dtype=np.uint64).copy()
    z ^= z >> np.uint64(30)
    z *= np.uint64(_M1)
    z ^= z >> np.uint64(27)
    z *= np.uint64(_M2)
    z ^= z >> np.uint64(31)
    return z


def derive_seed(seed: int, stream_id: int) -> int:
    """``mix(seed + 0x9E3779B97F4A7C15 (id + 1))`` (64-bit wrapping; the function that seeds the links)."""
    return mix64((int(seed) + GAMMA * (int(stream_id) + 1)) & MASK64)


@overload
def _horner(c: tuple[float, ...], x: float) -> float: ...
@overload
def _horner(c: tuple[float, ...], x: FloatArray) -> FloatArray: ...
def _horner(c: tuple[float, ...], x: float | FloatArray) -> float | FloatArray:
    """``(((c7 x + c6) x + c5) ...) x + c0``: Horner's rule from the highest coefficient (floats or arrays)."""
    y: float | FloatArray = c[-1] * x + c[-2]
    for ci in c[-3::-1]:
        y = y * x + ci
    return y


def normal_quantile(p: float) -> float:
    """``Phi^-1(p)``, p in (0, 1), by AS 241 (PPND16) with the branch rule and operation order of section 6.

    Exactly antisymmetric, ``normal_quantile(1 - p) == -normal_quantile(p)``, whenever ``1 - p`` is exact (as
    for every drawn ``p``: then ``q``, ``r`` and the polynomials are those of ``p`` and only the sign flips)."""
    p = float(p)  # a numpy float32 would compute in float32
    if not 0.0 < p < 1.0:
        raise ValueError(f"normal_quantile needs p in (0, 1), got {p}")
    q = p - 0.5
    if abs(q) <= 0.425:
        r = 0.180625 - q * q
        return q * _horner(_A, r) / _horner(_B, r)
    r = math.sqrt(-math.log(min(p, 1.0 - p)))
    if r <= 5.0:
        n = _horner(_C, r - 1.6) / _horner(_D, r - 1.6)
    else:
        n = _horner(_E, r - 5.0) / _horner(_F, r - 5.0)
    return -n if q < 0.0 else n


def normal_quantiles(p: ArrayLike) -> FloatArray:
    """:func:`normal_quantile` element-wise on an array (float64), bit for bit.

    The same operations in the same order on each element (numpy's ``+ - * /`` and ``sqrt`` are IEEE, as
    Python's); the logarithm of the tails is ``math.log`` (libm's, the C++ side's) element by element, not
    numpy's own ``log``, which need not round as libm does."""
    p = np.asarray(p, dtype=np.float64)
    if not np.all((p > 0.0) & (p < 1.0)):
        raise ValueError("normal_quantiles needs every p in (0, 1)")
    q = p - 0.5
    n = np.empty_like(p)
    centre = np.abs(q) <= 0.425
    qc = q[centre]
    r = 0.180625 - qc * qc
    n[centre] = qc * _horner(_A, r) / _horner(_B, r)
    tail = ~centre
    pt = p[tail]
    log = np.array([math.log(x) for x in np.minimum(pt, 1.0 - pt).tolist()], dtype=np.float64)
    r = np.sqrt(-log)
    near = r <= 5.0
    nt = np.empty_like(r)
    nt[near] = _horner(_C, r[near] - 1.6) / _horner(_D, r[near] - 1.6)
    nt[~near] = _horner(_E, r[~near] - 5.0) / _horner(_F, r[~near] - 5.0)
    n[tail] = np.where(q[tail] < 0.0, -nt, nt)
    return n


def splitmix64_outputs(key: int, start: int, count: int) -> NDArray[np.uint64]:
    """``o_j`` for ``j = start .. start + count - 1`` of the stream with ``key``, as a uint64 array."""
    j = np.arange(int(start) + 1, int(start) + 1 + int(count), dtype=np.uint64)
    with np.errstate(over="ignore"):
        z = np.uint64(int(key) & MASK64) + np.uint64(GAMMA) * j
    return mix64_array(z)


class Stream:
    """One SplitMix64 stream (section 6): key ``s``, counter ``j`` of the numbers drawn so far.

    :meth:`next_u64` is ``o_j``; :meth:`uniform` is ``(o_j >> 11) 2^-53``; :meth:`normal` is
    ``Phi^-1((2 (o_j >> 12) + 1) 2^-53)`` (:func:`normal_quantile`).  Each draw consumes one output.
    :meth:`normals` and :meth:`uniforms` draw many at once, the same numbers in the same order (vectorised).
    """

    def __init__(self, key: int) -> None:
        self.key = int(key) & MASK64
        self.count = 0  # j of the next output

    def next_u64(self) -> int:
        self.count += 1
        return mix64((self.key + GAMMA * self.count) & MASK64)

    def uniform(self) -> float:
        return (self.next_u64() >> 11) * _TWO_M53

    def normal(self) -> float:
        return normal_quantile((2 * (self.next_u64() >> 12) + 1) * _TWO_M53)

    def uniforms(self, n: int) -> FloatArray:
        """The next ``n`` uniforms (float64 array), as ``n`` calls of :meth:`uniform`."""
        out = splitmix64_outputs(self.key, self.count, int(n))
        self.count += int(n)
        return (out >> np.uint64(11)).astype(np.float64) * _TWO_M53

    def normals(self, n: int) -> FloatArray:
        """The next ``n`` normals (float64 array), as ``n`` calls of :meth:`normal`, bit for bit
        (:func:`normal_quantiles`); the simulations use :meth:`normal` for a few numbers per step, long
        statistical tests use this."""
        out = splitmix64_outputs(self.key, self.count, int(n))
        self.count += int(n)
        odd = (out >> np.uint64(12)) * np.uint64(2) + np.uint64(1)  # < 2^53: exact as a double
        return normal_quantiles(odd.astype(np.float64) * _TWO_M53)


def vehicle_stream_key(seed: int, vehicle: int, purpose: int) -> int:
    """Key of vehicle ``vehicle``'s (0-based) stream ``purpose``: ``derive_seed(seed, 2^32 + 16 i + purpose)``."""
    if not 0 <= int(purpose) < 16:
        raise ValueError(f"stream purpose must be in 0..15, got {purpose}")
    return derive_seed(seed, (1 << 32) + 16 * int(vehicle) + int(purpose))


def vehicle_stream(seed: int, vehicle: int, purpose: int) -> Stream:
    """A fresh :class:`Stream` with the key of :func:`vehicle_stream_key`."""
    return Stream(vehicle_stream_key(seed, vehicle, purpose))
