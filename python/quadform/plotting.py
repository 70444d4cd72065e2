"""Figures in the layout of the paper's: Fig 2 (tracking with / without ESO), Fig 3 (formation errors), Fig 4
(formation flight, with the 3D view)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def agg_figure(**kwargs) -> Figure:
    """A figure drawn by its own Agg canvas, for files only: no pyplot, so neither a window nor a change of the
    user's matplotlib backend (importing or calling quadform leaves ``matplotlib.get_backend()`` alone)."""
    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


_AXES = (("x", 0, "m", 1.0), ("y", 1, "m", 1.0), ("z", 2, "m", 1.0), ("psi", 8, "deg", float(np.degrees(1.0))))


def figure_tracking(with_eso, without_eso, path: Path, title: str = "") -> Path:
    """Fig 2 of the paper: the four tracked channels with ESO, without ESO, and the reference."""
    fig = agg_figure(figsize=(11, 7))
    axes = fig.subplots(2, 2, sharex=True)
    for ax, (name, col, unit, scale) in zip(axes.flat, _AXES):
        ax.plot(with_eso.t, with_eso.reference[:, col] * scale, "k--", lw=1.0, label="reference")
        ax.plot(with_eso.t, with_eso.state[:, col] * scale, lw=1.4, label="with ESO")
        ax.plot(without_eso.t, without_eso.state[:, col] * scale, lw=1.2, label="without ESO")
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(loc="lower right")
    fig.suptitle(title or "Trajectory tracking with / without ESO (Simulation 1)")
    return _save(fig, path)


def figure_formation_errors(result, path: Path, title: str = "") -> Path:
    """Fig 3 of the paper: formation errors lambda - lambda_ref of every pair in x, y (and z, psi)."""
    fig = agg_figure(figsize=(11, 7))
    axes = fig.subplots(2, 2, sharex=True)
    err = result.lam - result.lam_ref
    units = (("x", "m", 1.0), ("y", "m", 1.0), ("z", "m", 1.0), ("psi", "deg", float(np.degrees(1.0))))
    for c, (ax, (name, unit, scale)) in enumerate(zip(axes.flat, units)):
        for i in range(err.shape[1]):
            if np.isfinite(err[:, i, c]).any():
                ax.plot(result.t, err[:, i, c] * scale, lw=1.2, label=f"vehicle {i + 1}")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel(f"{name} error [{unit}]")
        ax.grid(True, alpha=0.3)
        _mark_switches(ax, result)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(loc="upper right")
    fig.suptitle(title or "Formation errors (Simulation 2)")
    return _save(fig, path)


def figure_formation_paths(result, path: Path, title: str = "") -> Path:
    """Fig 4 of the paper: x, y, z of every vehicle against time, and the 3D view with formation triangles."""
    fig = agg_figure(figsize=(13, 8))
    n = result.state.shape[1]
    for c, name in enumerate("xyz"):
        ax = fig.add_subplot(3, 2, 2 * c + 1)
        for i in range(n):
            ax.plot(result.t, result.state[:, i, c], lw=1.2, label=f"vehicle {i + 1}")
        ax.set_ylabel(f"{name} [m]")
        ax.grid(True, alpha=0.3)
        _mark_switches(ax, result)
        if c == 0:
            ax.legend(loc="upper left", fontsize=8)
    ax.set_xlabel("t [s]")
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    for i in range(n):
        ax3.plot(result.state[:, i, 0], result.state[:, i, 1], result.state[:, i, 2], lw=1.0)
    for t_mark in _snapshot_times(result):
        k = int(np.searchsorted(result.t, t_mark))
        k = min(k, result.t.size - 1)
        pts = result.state[k, :, :3]
        ring = np.vstack([pts, pts[:1]])
        ax3.plot(ring[:, 0], ring[:, 1], ring[:, 2], "k--", lw=0.8)
        ax3.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=12, c="k")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    fig.suptitle(title or "Formation flight (Simulation 2)")
    return _save(fig, path)


def _snapshot_times(result) -> list[float]:
    starts = [iv["t0"] for iv in result.scenario["schedule"]] + [float(result.t[-1])]
    return [starts[j] + 0.8 * (starts[j + 1] - starts[j]) for j in range(len(starts) - 1)]


def _mark_switches(ax, result) -> None:
    for iv in result.scenario["schedule"][1:]:
        ax.axvline(iv["t0"], color="0.6", lw=0.6, ls=":")
    if result.metrics.get("failed_at") is not None:
        ax.axvline(result.metrics["failed_at"], color="r", lw=0.8, ls="--")


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path
