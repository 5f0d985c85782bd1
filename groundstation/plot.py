"""Figures of runs: trajectories over the desired path inside the pool, error over time.

The pool is the paper's 15 m × 2 m tank in NED about home: x north ∈ [0, 15] m, y east ∈
[0, 2] m. It is drawn along the page as a map seen from above, rotated so that north points
right: east then points *down* the page (the y axis is inverted), which keeps the picture
right-handed — a turn to starboard looks like one.

The functions draw on a given Matplotlib ``Axes`` so that other figures (the experiment's
Fig. 8) reuse them; ``plot_report`` makes the two-panel figure of ``dolphin-gcs plot``.
Matplotlib runs headless (Agg).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.patches import Rectangle

from groundstation.report import RunReport

POOL_X_M = (0.0, 15.0)  # north extent [m]
POOL_Y_M = (0.0, 2.0)  # east extent [m]

ArrayLike = npt.ArrayLike


def plot_pool(ax: Axes) -> None:
    """The pool's walls as a rectangle."""
    (x0, x1), (y0, y1) = POOL_X_M, POOL_Y_M
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=1.5, ec="0.3", label="pool"))


def plot_trajectories(
    ax: Axes,
    path_xy: ArrayLike,
    trajectories: Mapping[str, ArrayLike],
    pool: bool = True,
    waypoints: bool = True,
    title: str | None = None,
) -> None:
    """Desired path and trajectories, NED (north, east) [m] arrays of shape (n, 2).

    Horizontal axis north, vertical axis east pointing down (see the module docstring)."""
    if pool:
        plot_pool(ax)
    path = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(path):
        ax.plot(path[:, 0], path[:, 1], "k--", lw=1.2, label="desired path")
        if waypoints:
            ax.plot(path[:, 0], path[:, 1], "k.", ms=4)
    for label, xy in trajectories.items():
        arr = np.asarray(xy, dtype=float).reshape(-1, 2)
        if len(arr):
            ax.plot(arr[:, 0], arr[:, 1], lw=1.4, label=label)
    ax.set_aspect("equal", adjustable="datalim")
    if not ax.yaxis_inverted():
        ax.invert_yaxis()
    ax.set_xlabel("north x [m]")
    ax.set_ylabel("east y [m]")
    if pool:
        ax.set_xlim(POOL_X_M[0] - 0.5, POOL_X_M[1] + 0.5)
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper right", fontsize="small")
    if title:
        ax.set_title(title)


def plot_error(ax: Axes, t: ArrayLike, err: ArrayLike, label: str | None = None) -> None:
    """Tracking error [m] over time [s]."""
    ax.plot(np.asarray(t, dtype=float), np.asarray(err, dtype=float), lw=1.2, label=label)
    ax.set_xlabel("time since mission start [s]")
    ax.set_ylabel("tracking error [m]")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, lw=0.3)
    if label:
        ax.legend(fontsize="small")


def plot_report(report: RunReport, out: Path | str, dpi: int = 120) -> Path:
    """The ``dolphin-gcs plot`` figure: trajectory over path and pool, error over time."""
    fig: Any
    fig, (top, bottom) = plt.subplots(
        2, 1, figsize=(10, 6.5), gridspec_kw={"height_ratios": [1.3, 1]}
    )
    try:
        pool = report.home_source in ("HOME_POSITION", "given")
        traj = {"reported position (estimate)": report.all_xy}
        title = f"{Path(report.log).name}: RMSE {report.rmse_m:.3f} m, MAE {report.mae_m:.3f} m" + (
            "" if report.completed else " (not completed)"
        )
        plot_trajectories(top, report.path_xy, traj, pool=pool, title=title)
        plot_error(bottom, report.t_s, report.error_m, "distance to the path (estimate)")
        fig.tight_layout()
        path = Path(out)
        fig.savefig(path, dpi=dpi)
        return path
    finally:
        plt.close(fig)
