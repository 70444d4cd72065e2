"""Figures in the layout of the paper's: Fig 2 (tracking with / without ESO), Fig 3 (formation errors), Fig 4
(formation flight, with the 3D view)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import NDArray

from .scenarios import ScenarioError

if TYPE_CHECKING:
    from .api import FormationResult, TrackingResult


def agg_figure(**kwargs: Any) -> Figure:
    """A figure drawn by its own Agg canvas, for files only.

    No pyplot, so neither a window nor a change of the user's matplotlib backend (importing or calling quadform
    leaves ``matplotlib.get_backend()`` alone).

    Parameters
    ----------
    **kwargs : Any
        Passed to :class:`matplotlib.figure.Figure` (e.g. ``figsize``).

    Returns
    -------
    matplotlib.figure.Figure
        The figure, with its Agg canvas attached.
    """
    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


_AXES = (("x", 0, "m", 1.0), ("y", 1, "m", 1.0), ("z", 2, "m", 1.0), ("psi", 8, "deg", float(np.degrees(1.0))))


#: [s] Where Fig 2's error panels start: the metrics' steady-state window (``p2p_ss``; kSteadyStart in
#: cpp/include/quadform/sim/tracking_metrics.hpp); a shorter run shows all of it.
STEADY_START = 15.0


def figure_tracking(with_eso: TrackingResult, without_eso: TrackingResult, path: str | Path, title: str = "") -> Path:
    """Fig 2 of the paper: the four tracked channels with ESO, without ESO, and the reference; below them the
    x, y, z errors of both runs in mm over the steady-state window (t >= `STEADY_START`), where the ESO's
    benefit (a few centimetres against a 3 m step) can be seen.

    Parameters
    ----------
    with_eso, without_eso : TrackingResult
        The two runs (Simulation 1, case 1 and case 2), with their arrays.
    path : str or Path
        The image file to write (its suffix picks the format, e.g. ``.png``); its folder is created.
    title : str
        The figure's title ("": the default one).

    Returns
    -------
    Path
        `path`.

    Raises
    ------
    ScenarioError
        A result without its time series (a batch run with ``keep_arrays=False``).
    """
    fig = agg_figure(figsize=(12, 10))
    grid = fig.add_gridspec(3, 6, height_ratios=(1.0, 1.0, 0.9))
    channels = [fig.add_subplot(grid[row, col:col + 3]) for row in (0, 1) for col in (0, 3)]
    t_with, t_without = _array(with_eso.t), _array(without_eso.t)
    reference, state_with, state_without = _array(with_eso.reference), _array(with_eso.state), _array(without_eso.state)
    reference_without = _array(without_eso.reference)
    for ax, (name, col, unit, scale) in zip(channels, _AXES):
        ax.plot(t_with, reference[:, col] * scale, "k--", lw=1.0, label="reference")
        ax.plot(t_with, state_with[:, col] * scale, lw=1.4, label="with ESO")
        ax.plot(t_without, state_without[:, col] * scale, lw=1.2, label="without ESO")
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.3)
    for ax in channels[2:]:
        ax.set_xlabel("t [s]")
    channels[0].legend(loc="lower right")
    start = STEADY_START if t_with[-1] > STEADY_START else float(t_with[0])
    for i, (name, col, _, _) in enumerate(_AXES[:3]):
        ax = fig.add_subplot(grid[2, 2 * i:2 * i + 2])
        for t, state, ref, label in ((t_with, state_with, reference, "with ESO"),
                                     (t_without, state_without, reference_without, "without ESO")):
            window = t >= start
            ax.plot(t[window], (state[window, col] - ref[window, col]) * 1e3, lw=1.2, label=label)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{name} error [mm]")
        ax.set_title(f"{name} - {name}_ref, t >= {start:g} s", fontsize=10)
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or "Trajectory tracking with / without ESO (Simulation 1)")
    return _save(fig, path)


def figure_formation_errors(result: FormationResult, path: str | Path, title: str = "") -> Path:
    """Fig 3 of the paper: formation errors lambda - lambda_ref of every pair in x, y (and z, psi).

    Parameters
    ----------
    result : FormationResult
        A Simulation-2 run with its arrays.
    path : str or Path
        The image file to write; its folder is created.
    title : str
        The figure's title ("": the default one).

    Returns
    -------
    Path
        `path`.

    Raises
    ------
    ScenarioError
        A result without its time series (``keep_arrays=False``).
    """
    fig = agg_figure(figsize=(11, 7))
    axes = fig.subplots(2, 2, sharex=True)
    t = _array(result.t)
    err = _array(result.lam) - _array(result.lam_ref)
    units = (("x", "m", 1.0), ("y", "m", 1.0), ("z", "m", 1.0), ("psi", "deg", float(np.degrees(1.0))))
    for c, (ax, (name, unit, scale)) in enumerate(zip(axes.flat, units)):
        for i in range(err.shape[1]):
            if np.isfinite(err[:, i, c]).any():
                ax.plot(t, err[:, i, c] * scale, lw=1.2, label=f"vehicle {i + 1}")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel(f"{name} error [{unit}]")
        ax.grid(True, alpha=0.3)
        _mark_switches(ax, result)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(loc="upper right")
    fig.suptitle(title or "Formation errors (Simulation 2)")
    return _save(fig, path)


def figure_formation_paths(result: FormationResult, path: str | Path, title: str = "") -> Path:
    """Fig 4 of the paper: x, y, z of every vehicle against time, and the 3D view with formation triangles.

    Parameters
    ----------
    result : FormationResult
        A Simulation-2 run with its arrays.
    path : str or Path
        The image file to write; its folder is created.
    title : str
        The figure's title ("": the default one).

    Returns
    -------
    Path
        `path`.

    Raises
    ------
    ScenarioError
        A result without its time series (``keep_arrays=False``).
    """
    fig = agg_figure(figsize=(13, 8))
    t, state = _array(result.t), _array(result.state)
    n = state.shape[1]
    for c, name in enumerate("xyz"):
        ax = fig.add_subplot(3, 2, 2 * c + 1)
        for i in range(n):
            ax.plot(t, state[:, i, c], lw=1.2, label=f"vehicle {i + 1}")
        ax.set_ylabel(f"{name} [m]")
        ax.grid(True, alpha=0.3)
        _mark_switches(ax, result)
        if c == 0:
            ax.legend(loc="upper left", fontsize=8)
    ax.set_xlabel("t [s]")
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    for i in range(n):
        ax3.plot(state[:, i, 0], state[:, i, 1], state[:, i, 2], lw=1.0)
    for t_mark in _snapshot_times(result):
        k = int(np.searchsorted(t, t_mark))
        k = min(k, t.size - 1)
        pts = state[k, :, :3]
        ring = np.vstack([pts, pts[:1]])
        ax3.plot(ring[:, 0], ring[:, 1], ring[:, 2], "k--", lw=0.8)
        ax3.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=12, c="k")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    fig.suptitle(title or "Formation flight (Simulation 2)")
    return _save(fig, path)


def _array(values: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """`values`, which a figure needs: a result without its arrays is a ScenarioError."""
    if values is None:
        raise ScenarioError("the result has no time series (a batch run with keep_arrays=False): nothing to plot")
    return values


def _snapshot_times(result: FormationResult) -> list[float]:
    starts = [iv["t0"] for iv in result.scenario["schedule"]] + [float(_array(result.t)[-1])]
    return [starts[j] + 0.8 * (starts[j + 1] - starts[j]) for j in range(len(starts) - 1)]


def _mark_switches(ax: Axes, result: FormationResult) -> None:
    for iv in result.scenario["schedule"][1:]:
        ax.axvline(iv["t0"], color="0.6", lw=0.6, ls=":")
    failed_at = result.metrics.get("failed_at")
    if failed_at is not None:
        ax.axvline(failed_at, color="r", lw=0.8, ls="--")


def _save(fig: Figure, path: str | Path) -> Path:
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path
