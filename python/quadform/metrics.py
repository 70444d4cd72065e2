"""Metrics of a run, with the definitions of the design notes (so that figures and numbers are comparable).

Tracking (Simulation 1), per axis x, y, z (m) and psi (deg), error = state - setpoint:
settling time into a 2 % band of the step (last exit; ``None`` if never settled or no step), peak-to-peak and
max |error| over t >= 15 s, RMS over t >= 10 s; plus max tilt, thrust range and rotor-limit hits.
"""

from __future__ import annotations

import math

import numpy as np

SS_START = 15.0   #: [s] steady-state window start (peak-to-peak, max |error|)
RMS_START = 10.0  #: [s] RMS window start
AXES = {"x": 0, "y": 1, "z": 2, "psi": 8}


def _none_if_nan(x: float) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def settling_time(t: np.ndarray, error: np.ndarray, band: float) -> float | None:
    """Time after which |error| stays within `band` (last exit); ``None`` if it ends outside or band <= 0."""
    if band <= 0.0 or t.size == 0:
        return None
    outside = np.flatnonzero(np.abs(error) > band)
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return float(t[last + 1]) if last + 1 < t.size else None


def window_stats(t: np.ndarray, error: np.ndarray, t0: float, stat: str) -> float | None:
    sel = error[t >= t0]
    if sel.size == 0:
        return None
    if stat == "p2p":
        return float(sel.max() - sel.min())
    if stat == "max_abs":
        return float(np.abs(sel).max())
    return float(np.sqrt(np.mean(sel**2)))


def tilt_deg(state: np.ndarray) -> np.ndarray:
    """Tilt of the thrust axis from vertical, acos(cos phi cos theta), in degrees."""
    c = np.clip(np.cos(state[..., 6]) * np.cos(state[..., 7]), -1.0, 1.0)
    return np.degrees(np.arccos(c))


def tracking_metrics(
    t: np.ndarray,
    state: np.ndarray,
    reference: np.ndarray,
    control: np.ndarray,
    rotor_speed: np.ndarray,
    rotor_limits: tuple[float, float],
    diverged_at: float | None,
) -> dict:
    """The metrics dict of a tracking run (see the module docstring and the README)."""
    axes = {}
    for name, col in AXES.items():
        scale = math.degrees(1.0) if name == "psi" else 1.0
        error = (state[:, col] - reference[:, col]) * scale
        step = (reference[-1, col] - state[0, col]) * scale if t.size else 0.0
        axes[name] = {
            "settling_time_2pct": settling_time(t, error, 0.02 * abs(step)),
            "p2p_ss": window_stats(t, error, SS_START, "p2p"),
            "max_abs_ss": window_stats(t, error, SS_START, "max_abs"),
            "rms": window_stats(t, error, RMS_START, "rms"),
        }
    w_min, w_max = rotor_limits
    tol = 1e-9 * max(1.0, w_max)
    at_limit = (rotor_speed >= w_max - tol) | (rotor_speed <= w_min + tol)
    return {
        "diverged": diverged_at is not None,
        "diverged_at": _none_if_nan(diverged_at) if diverged_at is not None else None,
        "axes": axes,
        "max_tilt_deg": float(np.nanmax(tilt_deg(state))) if t.size else None,
        "thrust_min": float(np.nanmin(control[:, 0])) if t.size else None,
        "thrust_max": float(np.nanmax(control[:, 0])) if t.size else None,
        "rotor_limit_hits": int(np.count_nonzero(at_limit.any(axis=1))),
    }
