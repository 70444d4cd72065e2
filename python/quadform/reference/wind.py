"""The wind a vehicle meets (docs/algorithm.md section 6, "Drag and wind", section ``[wind]``).

Not in the paper (its gusts are the accelerations of Section V).  ``model``:

* ``"none"``: ``w_air = 0``;
* ``"constant"``: ``w_air = mean``;
* ``"dryden"``: ``w_air = mean + u_g e_u + v_g e_v + w_g e_z``, the Dryden low-altitude turbulence of
  MIL-F-8785C / MIL-HDBK-1797 at ``altitude`` (lengths computed in feet, converted to metres), frozen field
  passing at ``V = max(|mean|, 1 m/s)``, discretised at the control period ``h`` as written in the contract
  (white noise held over each period with variance ``pi / h``), started in its stationary distribution.

The wind is held over each control period and acts only through the drag (:func:`truth.drag_acceleration`).
Draw order on the vehicle's wind stream: 5 normals at reset (u: n1; v: n1, n2; w: n1, n2), then 3 per control
period (n_u, n_v, n_w) after that period's wind has been taken (:meth:`Wind.advance`).
"""

from __future__ import annotations

import math
from typing import TypedDict

import numpy as np

from ._typing import FloatArray, Params, Vector
from .rng import Stream

__all__ = ["WIND_MODELS", "FEET", "WindParams", "DrydenParameters", "wind_params", "dryden_parameters",
           "dryden_stationary", "Wind"]

WIND_MODELS = ("none", "constant", "dryden")
#: One foot in metres.
FEET = 0.3048
_SQRT3 = math.sqrt(3.0)


class WindParams(TypedDict):
    """The checked ``[wind]`` section (:func:`wind_params`)."""

    model: str
    mean: FloatArray
    turbulence: float
    altitude: float


class DrydenParameters(TypedDict):
    """The Dryden channels' parameters (:func:`dryden_parameters`): arrays over (u, v, w), and ``V``."""

    sigma: FloatArray
    L: FloatArray
    T: FloatArray
    K: FloatArray
    V: float


def wind_params(wind: Params | None) -> WindParams:
    """The ``[wind]`` section with its defaults (model none, mean 0, turbulence 0, altitude 5 m), checked."""
    wind = dict(wind or {})
    out: WindParams = {
        "model": str(wind.get("model", "none")),
        "mean": np.asarray(wind.get("mean", [0.0, 0.0, 0.0]), dtype=float).copy(),
        "turbulence": float(wind.get("turbulence", 0.0)),
        "altitude": float(wind.get("altitude", 5.0)),
    }
    if out["model"] not in WIND_MODELS:
        raise ValueError(f"wind.model must be one of {', '.join(WIND_MODELS)}, got {out['model']!r}")
    if out["mean"].shape != (3,) or not np.all(np.isfinite(out["mean"])):
        raise ValueError(f"wind.mean must be 3 finite numbers [m/s], got {wind.get('mean')!r}")
    if not 0.0 <= out["turbulence"] <= 10.0:
        raise ValueError(f"wind.turbulence must be in [0, 10] m/s, got {out['turbulence']}")
    if not 3.048 <= out["altitude"] <= 304.8:
        raise ValueError(f"wind.altitude must be in [3.048, 304.8] m, got {out['altitude']}")
    return out


def dryden_parameters(mean: Vector, turbulence: float, altitude: float) -> DrydenParameters:
    """Scales, lengths, time constants and gains of the three Dryden channels (MIL-F-8785C, low altitude).

    ``h_ft = altitude / 0.3048``; ``L_w = h_ft``, ``L_u = L_v = h_ft / (0.177 + 0.000823 h_ft)^1.2`` [ft],
    converted to metres; ``sigma_w = turbulence``, ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823
    h_ft)^0.4``; ``V = max(|mean|, 1)``; ``T = L / V``; ``K_u = sigma_u sqrt(2 L_u / (pi V))``,
    ``K_v = sigma_v sqrt(L_v / (pi V))``, ``K_w = sigma_w sqrt(L_w / (pi V))``.
    Returns arrays over the channels (u, v, w): ``sigma``, ``L`` [m], ``T`` [s], ``K``, and ``V``.
    """
    mean = np.asarray(mean, dtype=float)
    h_ft = float(altitude) / FEET
    base = 0.177 + 0.000823 * h_ft
    l_uv = h_ft / base**1.2 * FEET
    l_w = h_ft * FEET
    sigma_w = float(turbulence)
    sigma_uv = sigma_w / base**0.4
    speed = max(float(np.linalg.norm(mean)), 1.0)
    sigma = np.array([sigma_uv, sigma_uv, sigma_w])
    length = np.array([l_uv, l_uv, l_w])
    gain = np.array(
        [
            sigma_uv * math.sqrt(2.0 * l_uv / (math.pi * speed)),
            sigma_uv * math.sqrt(l_uv / (math.pi * speed)),
            sigma_w * math.sqrt(l_w / (math.pi * speed)),
        ]
    )
    return {"sigma": sigma, "L": length, "T": length / speed, "K": gain, "V": speed}


def dryden_stationary(a: float, b: float, gain: float, h: float) -> tuple[float, float, float]:
    """``(p11, p12, p22)``, the stationary covariance of one channel's discrete filter.

    ``s = (b K)^2 pi / h``, ``p11 = s / (1 - a^2)``, ``p12 = a b p11 / (1 - a^2)``,
    ``p22 = (b^2 p11 + 2 a b p12) / (1 - a^2)``: of ``x`` (first order; only ``p11``) or of ``(y1, y2)``
    with ``y1 <- a y1 + b K n``, ``y2 <- a y2 + b y1``.
    """
    s = (b * gain) ** 2 * math.pi / h
    one = 1.0 - a * a
    p11 = s / one
    p12 = a * b * p11 / one
    p22 = (b * b * p11 + 2.0 * a * b * p12) / one
    return p11, p12, p22


class Wind:
    """The wind of one vehicle: :meth:`air_velocity` for the current period, :meth:`advance` to the next.

    ``stream`` is the vehicle's wind stream (section 6); it is drawn from only with ``model = "dryden"``.
    The filter states are plain floats: ``x_u`` (u channel), ``y1[c]``, ``y2[c]`` (c = 0: v, 1: w).
    """

    def __init__(self, params: WindParams, h: float, stream: Stream | None = None) -> None:
        self.model = params["model"]
        self.mean = np.asarray(params["mean"], dtype=float).copy()
        self.h = float(h)
        self.stream = stream
        if self.model != "dryden":
            return
        if stream is None:
            raise ValueError("Dryden wind needs the vehicle's wind stream")
        dp = dryden_parameters(self.mean, params["turbulence"], params["altitude"])
        self.dryden = dp
        self.a = [math.exp(-self.h / float(T)) for T in dp["T"]]  # per channel u, v, w
        self.b = [1.0 - a for a in self.a]
        self.gain = [float(K) for K in dp["K"]]
        self.noise_scale = math.sqrt(math.pi / self.h)  # n = sqrt(pi / h) N(0, 1), held over the period
        # Axes: e_u along the horizontal mean (earth x without one), e_v = e_z x e_u, e_z up.
        horizontal = math.hypot(self.mean[0], self.mean[1])
        if horizontal > 0.0:
            self.e_u = np.array([self.mean[0] / horizontal, self.mean[1] / horizontal, 0.0])
        else:
            self.e_u = np.array([1.0, 0.0, 0.0])
        self.e_v = np.array([-self.e_u[1], self.e_u[0], 0.0])
        self.e_z = np.array([0.0, 0.0, 1.0])
        # Stationary initial state, 5 normals in the order u: n1; v: n1, n2; w: n1, n2.
        self.y1 = [0.0, 0.0]
        self.y2 = [0.0, 0.0]
        n_u1 = stream.normal()
        p11, _, _ = dryden_stationary(self.a[0], self.b[0], self.gain[0], self.h)
        self.x_u = math.sqrt(p11) * n_u1
        for c in (0, 1):  # v, then w (channels 1, 2)
            n1 = stream.normal()
            n2 = stream.normal()
            p11, p12, p22 = dryden_stationary(self.a[c + 1], self.b[c + 1], self.gain[c + 1], self.h)
            if p11 > 0.0:  # turbulence 0: K = 0, every state stays 0
                self.y1[c] = math.sqrt(p11) * n1
                self.y2[c] = p12 / math.sqrt(p11) * n1 + math.sqrt(max(p22 - p12 * p12 / p11, 0.0)) * n2

    def gusts(self) -> np.ndarray:
        """``(u_g, v_g, w_g)`` of the current state: ``u_g = x``, ``v_g = sqrt(3) y1 + (1 - sqrt(3)) y2``."""
        if self.model != "dryden":
            return np.zeros(3)
        v_g = _SQRT3 * self.y1[0] + (1.0 - _SQRT3) * self.y2[0]
        w_g = _SQRT3 * self.y1[1] + (1.0 - _SQRT3) * self.y2[1]
        return np.array([self.x_u, v_g, w_g])

    def air_velocity(self) -> np.ndarray:
        """The wind velocity ``w_air`` (earth frame, m/s) of the current control period."""
        if self.model == "none":
            return np.zeros(3)
        if self.model == "constant":
            return self.mean.copy()
        u_g, v_g, w_g = self.gusts()
        w_air: FloatArray = self.mean + u_g * self.e_u + v_g * self.e_v + w_g * self.e_z
        return w_air

    def advance(self) -> None:
        """One control period of the Dryden filters, 3 normals (n_u, n_v, n_w); nothing for the other models.

        ``x <- a x + b K_u n_u``; ``y1 <- a y1 + b K n``, ``y2 <- a y2 + b y1`` (the old ``y1``)."""
        if self.model != "dryden":
            return
        assert self.stream is not None  # Dryden wind has its stream (checked in __init__)
        n_u = self.noise_scale * self.stream.normal()
        n_v = self.noise_scale * self.stream.normal()
        n_w = self.noise_scale * self.stream.normal()
        a, b, k = self.a, self.b, self.gain
        self.x_u = a[0] * self.x_u + b[0] * k[0] * n_u
        for c, n in ((0, n_v), (1, n_w)):
            y1_old = self.y1[c]
            self.y1[c] = a[c + 1] * y1_old + b[c + 1] * k[c + 1] * n
            self.y2[c] = a[c + 1] * self.y2[c] + b[c + 1] * y1_old
