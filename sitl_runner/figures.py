"""Figures of simulated runs: one run (``dolphin-sitl run --plot``) and the paper's Fig. 8."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from groundstation.metrics import distance_to_polyline
from groundstation.plot import plot_error, plot_trajectories  # also selects the Agg backend
from sitl_runner.comparisons import PairedDifference
from sitl_runner.run import RunResult

CONTROL_PERIOD_S = 0.02  # one truth sample per control tick


def plot_run(result: RunResult, out: Path, dpi: int = 120) -> Path:
    """Track over path and pool, and the tracking error over the mission."""
    fig: Any
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(11, 6.5), height_ratios=(1.3, 1))
    plot_trajectories(
        top, result.path_xy, {"true track": result.track_xy}, title=result.spec.label()
    )
    error = distance_to_polyline(result.path_xy, result.track_xy)
    plot_error(bottom, np.arange(len(error)) * CONTROL_PERIOD_S, error)
    bottom.set_title(f"RMSE {result.rmse_m:.4f} m, MAE {result.mae_m:.4f} m", fontsize="medium")
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return Path(out)


def label(result: RunResult) -> str:
    amp = "amplitude control" if result.spec.amp_control else "maximum amplitude"
    return f"{result.spec.guidance.upper()}, {amp} (RMSE {result.rmse_m:.3f} m)"


def plot_fig8(results: Sequence[RunResult], lookahead_L: float, out: Path, dpi: int = 120) -> Path:
    """The paper's Fig. 8 for one look-ahead: the four configurations over the desired path
    in the pool. ``results`` are the runs of that look-ahead (one seed each)."""
    fig: Any
    fig, ax = plt.subplots(figsize=(12, 3.6))
    path = results[0].path_xy
    plot_trajectories(
        ax,
        path,
        {label(r): r.track_xy for r in results},
        title=f"Fig. 8: path following with look-ahead Δ = {lookahead_L:g} L "
        f"({results[0].spec.plant_model} plant model, {results[0].spec.feedback} feedback, "
        f"seed {results[0].spec.seed})",
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return Path(out)


def plot_errors(
    results: Sequence[RunResult], lookahead_L: float, out: Path, dpi: int = 120
) -> Path:
    """Tracking error over the mission of each configuration of one look-ahead."""
    fig: Any
    fig, ax = plt.subplots(figsize=(11, 3.6))
    for r in results:
        error = distance_to_polyline(r.path_xy, r.track_xy)
        plot_error(ax, np.arange(len(error)) * CONTROL_PERIOD_S, error, label=label(r))
    ax.set_title(
        f"Tracking error, look-ahead Δ = {lookahead_L:g} L ({results[0].spec.plant_model} plant "
        "model)",
        fontsize="medium",
    )
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return Path(out)


def plot_forest(differences: Sequence[PairedDifference], out: Path, dpi: int = 120) -> Path:
    """Forest plot: each paired comparison's mean relative difference and its 95 % interval;
    filled where the interval excludes 0."""
    fig: Any
    height = 1.0 + 0.28 * max(len(differences), 1)
    fig, ax = plt.subplots(figsize=(10, height))
    for i, d in enumerate(reversed(differences)):
        colour = "C0" if d.excludes_zero else "0.6"
        ax.plot([100 * d.low_rel, 100 * d.high_rel], [i, i], color=colour, lw=2)
        ax.plot(100 * d.mean_rel, i, "o", color=colour, mfc=colour if d.excludes_zero else "white")
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_yticks(range(len(differences)))
    ax.set_yticklabels([d.label for d in reversed(differences)], fontsize="x-small")
    ax.set_xlabel("paired difference of RMSE, a vs b: (a − b)/b [%] (95 % bootstrap interval)")
    ax.set_title("The paper's claims at Δ = 1.75 L, tested over paired seeds", fontsize="medium")
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return Path(out)
