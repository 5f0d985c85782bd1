"""Tracking error of a run, as DESIGN.md defines it.

The tracking error at a control tick is the distance from the true (plant) position to the
nearest point of the desired path polyline. A run's RMSE and MAE are over every tick from
mission start until the last waypoint is reached — or until the run timed out, which is
reported as ``completed = False``. The estimated position's error against the truth is
reported beside it, never instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


def distance_to_polyline(path_xy: FloatArray, points_xy: FloatArray) -> FloatArray:
    """Distance [m] of each point (m, 2) to the nearest point of the polyline (n, 2)."""
    start = path_xy[:-1]  # (s, 2)
    delta = path_xy[1:] - start
    length2 = np.maximum(np.einsum("ij,ij->i", delta, delta), 1e-18)
    rel = points_xy[:, None, :] - start[None, :, :]  # (m, s, 2)
    t = np.clip(np.einsum("msk,sk->ms", rel, delta) / length2, 0.0, 1.0)
    nearest = start[None, :, :] + t[..., None] * delta[None, :, :]
    return np.asarray(np.min(np.linalg.norm(points_xy[:, None, :] - nearest, axis=2), axis=1))


@dataclass(frozen=True)
class TrackingFigures:
    rmse_m: float
    mae_m: float
    max_m: float
    samples: int
    est_rmse_m: float  # estimated vs true position over the same ticks; NaN if unknown


def tracking_figures(
    path_xy: FloatArray,
    truth_t_usec: npt.NDArray[np.int64],
    truth_xy: FloatArray,
    start_usec: int,
    end_usec: int | None,
    est_t_usec: npt.NDArray[np.int64] | None = None,
    est_xy: FloatArray | None = None,
) -> TrackingFigures:
    """Figures over the ticks with start ≤ t ≤ end (end None: to the last sample)."""
    stop = truth_t_usec[-1] if end_usec is None else end_usec
    window = (truth_t_usec >= start_usec) & (truth_t_usec <= stop)
    err = distance_to_polyline(path_xy, truth_xy[window])
    if err.size == 0:
        return TrackingFigures(math.nan, math.nan, math.nan, 0, math.nan)
    est_rmse = math.nan
    if est_t_usec is not None and est_xy is not None:
        truth_at = {int(t): i for i, t in enumerate(truth_t_usec[window])}
        rows = [(truth_at[int(t)], j) for j, t in enumerate(est_t_usec) if int(t) in truth_at]
        if rows:
            ti, ej = (np.array(r) for r in zip(*rows, strict=True))
            diff = truth_xy[window][ti] - est_xy[ej]
            est_rmse = float(np.sqrt(np.mean(np.sum(diff**2, axis=1))))
    return TrackingFigures(
        rmse_m=float(np.sqrt(np.mean(err**2))),
        mae_m=float(np.mean(err)),
        max_m=float(np.max(err)),
        samples=int(err.size),
        est_rmse_m=est_rmse,
    )
