"""The portable random numbers of the truth world (docs/algorithm.md section 6, "Random numbers").

Both implementations draw the same numbers, so that runs with a drawn truth, Dryden wind, independent gust
phases or onboard sensor noise are compared bit for bit (to rounding of the libm functions):

* :func:`mix64` -- SplitMix64's finaliser on 64-bit unsigned integers (wrapping arithmetic)::

      z ^= z >> 30; z *= 0xBF58476D1CE4E5B9; z ^= z >> 27; z *= 0x94D049BB133111EB; z ^= z >> 31

* :func:`derive_seed` -- ``mix(seed + 0x9E3779B97F4A7C15 (id + 1))``;
* :class:`Stream` -- the stream with key ``s``: ``o_j = mix(s + 0x9E3779B97F4A7C15 (j + 1))``, j = 0, 1, ...
  (SplitMix64 started at state ``s``), uniforms ``u_j = (o_j >> 11) 2^-53`` in [0, 1) and normals from two
  consecutive uniforms, ``n = sqrt(-2 ln(1 - u_2m)) cos(2 pi u_2m+1)`` (Box-Muller, one normal per pair,
  nothing cached);
* :func:`vehicle_stream_key` -- vehicle i's four streams, keys
  ``derive_seed(sim.seed, 2^32 + 16 i + purpose)``: purpose 0 the truth draw (:data:`TRUTH`), 1 the gust
  phase (:data:`GUST`), 2 the wind (:data:`WIND`), 3 the sensors (:data:`SENSORS`).

Scalars are Python ints masked to 64 bits (exact); :func:`splitmix64_outputs` is the vectorised form on
``numpy.uint64`` arrays (which wrap on overflow), used for long realisations.
"""

from __future__ import annotations

import math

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


def splitmix64_outputs(key: int, start: int, count: int) -> NDArray[np.uint64]:
    """``o_j`` for ``j = start .. start + count - 1`` of the stream with ``key``, as a uint64 array."""
    j = np.arange(int(start) + 1, int(start) + 1 + int(count), dtype=np.uint64)
    with np.errstate(over="ignore"):
        z = np.uint64(int(key) & MASK64) + np.uint64(GAMMA) * j
    return mix64_array(z)


class Stream:
    """One SplitMix64 stream (section 6): key ``s``, counter ``j`` of the numbers drawn so far.

    :meth:`next_u64` is ``o_j``; :meth:`uniform` is ``(o_j >> 11) 2^-53``; :meth:`normal` consumes two
    uniforms, ``sqrt(-2 ln(1 - u_2m)) cos(2 pi u_2m+1)``.  :meth:`normals` and :meth:`uniforms` draw many
    at once, in the same order (vectorised).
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
        u0 = self.uniform()
        u1 = self.uniform()
        return math.sqrt(-2.0 * math.log(1.0 - u0)) * math.cos(2.0 * math.pi * u1)

    def uniforms(self, n: int) -> FloatArray:
        """The next ``n`` uniforms (float64 array), as ``n`` calls of :meth:`uniform`."""
        out = splitmix64_outputs(self.key, self.count, int(n))
        self.count += int(n)
        return (out >> np.uint64(11)).astype(np.float64) * _TWO_M53

    def normals(self, n: int) -> FloatArray:
        """The next ``n`` normals (float64 array), as ``n`` calls of :meth:`normal`.

        Computed with numpy's log and cos, which may differ from libm's (scalar) by an ulp; the simulations
        use :meth:`normal` for a few numbers per step, long statistical tests use this."""
        u = self.uniforms(2 * int(n))
        return np.sqrt(-2.0 * np.log(1.0 - u[0::2])) * np.cos(2.0 * np.pi * u[1::2])


def vehicle_stream_key(seed: int, vehicle: int, purpose: int) -> int:
    """Key of vehicle ``vehicle``'s (0-based) stream ``purpose``: ``derive_seed(seed, 2^32 + 16 i + purpose)``."""
    if not 0 <= int(purpose) < 16:
        raise ValueError(f"stream purpose must be in 0..15, got {purpose}")
    return derive_seed(seed, (1 << 32) + 16 * int(vehicle) + int(purpose))


def vehicle_stream(seed: int, vehicle: int, purpose: int) -> Stream:
    """A fresh :class:`Stream` with the key of :func:`vehicle_stream_key`."""
    return Stream(vehicle_stream_key(seed, vehicle, purpose))
