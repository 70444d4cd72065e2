"""Figures in the layout of the paper's (Fig 2: x, y, z, psi against time, with and without ESO)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never a window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

_AXES = (("x", 0, "m", 1.0), ("y", 1, "m", 1.0), ("z", 2, "m", 1.0), ("psi", 8, "deg", float(np.degrees(1.0))))


def figure_tracking(with_eso, without_eso, path: Path, title: str = "") -> Path:
    """Fig 2 of the paper: the four tracked channels with ESO, without ESO, and the reference."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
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
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
