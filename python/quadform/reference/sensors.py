"""Onboard sensors of one vehicle (docs/algorithm.md section 6, ``[sensors]``; not in the paper).

White noise on the 12 measured states: ``position_std`` [m] on x, y, z, ``velocity_std`` [m/s] on u, v, w,
``attitude_std_deg`` [deg] on phi, theta, psi, ``rate_std_deg`` [deg/s] on p, q, r (converted to rad).  When
any is nonzero, every row (every controller step) draws 12 normals from the vehicle's sensor stream, in the
order of the 12 state columns, and the measurement is ``true + std * n``; otherwise nothing is drawn and the
measurement is the true state.
"""

from __future__ import annotations

import math

import numpy as np

from ._typing import FloatArray, Params, Vector
from .rng import Stream

__all__ = ["SENSOR_FIELDS", "sensor_params", "sensor_std", "Sensors"]

SENSOR_FIELDS = ("position_std", "velocity_std", "attitude_std_deg", "rate_std_deg")


def sensor_params(sensors: Params | None) -> dict[str, float]:
    """The ``[sensors]`` section with its defaults (all 0), range-checked ([0, 100])."""
    sensors = dict(sensors or {})
    out = {name: float(sensors.get(name, 0.0)) for name in SENSOR_FIELDS}
    for name, value in out.items():
        if not 0.0 <= value <= 100.0:
            raise ValueError(f"sensors.{name} must be in [0, 100], got {value}")
    return out


def sensor_std(params: dict[str, float]) -> FloatArray:
    """The standard deviation of each of the 12 columns, SI units and radians."""
    std = np.empty(12)
    std[0:3] = params["position_std"]
    std[3:6] = params["velocity_std"]
    std[6:9] = math.radians(params["attitude_std_deg"])
    std[9:12] = math.radians(params["rate_std_deg"])
    return std


class Sensors:
    """The sensors of one vehicle: :meth:`measure` once per row."""

    def __init__(self, params: dict[str, float], stream: Stream | None = None) -> None:
        self.std = sensor_std(params)
        self.active = bool(np.any(self.std != 0.0))
        if self.active and stream is None:
            raise ValueError("sensor noise needs the vehicle's sensor stream")
        self.stream = stream

    def measure(self, state: Vector) -> FloatArray:
        """The measurement of the true 12-vector ``state`` (a copy of it without noise)."""
        s: FloatArray = np.asarray(state, dtype=float)
        if not self.active:
            return s.copy()
        assert self.stream is not None  # active sensors have their stream (checked in __init__)
        noise: FloatArray = np.array([self.stream.normal() for _ in range(12)])
        return s + self.std * noise
