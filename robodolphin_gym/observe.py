"""What the agent sees: what the firmware knows, never the plant's truth.

Each entry of an observation is declared once (``Field``: name, bounds, unit, meaning); the
``Box`` of an environment and the tables of docs/gym.md are built from these.
``FIRMWARE_VIEW`` is PathFollow-v0's and Gait-v0's; PathFollow-v1 sees the firmware's own
``firmware_py.learned.observation.LOOKAHEAD_VIEW``, the one its learned mode builds. Values are
clipped to their bounds, and a quantity the firmware does not have yet (the EKF's velocity
before its σ is small) is 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from firmware_py.angles import wrap_pi
from firmware_py.guidance.los import GuidanceOutput
from firmware_py.guidance.path import WaypointPath, course_ahead
from firmware_py.learned.observation import Field
from firmware_py.steering import speed_over_ground
from firmware_py.tick_types import TickReport

FloatArray = npt.NDArray[np.float64]
NEAR_M, FAR_M = 0.5, 1.5  # how far ahead the path's curvature is averaged [m]


def box(fields: Sequence[Field]) -> gym.spaces.Box:
    low = np.array([f.low for f in fields], dtype=np.float32)
    high = np.array([f.high for f in fields], dtype=np.float32)
    return gym.spaces.Box(low, high, dtype=np.float32)


def markdown(fields: Sequence[Field]) -> str:
    rows = [f"| {i} | `{f.name}` | {f.low:g} … {f.high:g} | {f.unit or '–'} | {f.meaning} |"
            for i, f in enumerate(fields)]  # fmt: skip
    return "\n".join(["| # | name | range | unit | meaning |", "|---|---|---|---|---|", *rows])


FIRMWARE_VIEW: tuple[Field, ...] = (
    Field("cross_track_m", -5.0, 5.0, "m",
          "cross-track error y_e of the estimate to the active segment, + to starboard of it"),
    Field("heading_error_rad", -math.pi, math.pi, "rad",
          "desired course χ_d minus the angle fed back (ψ or χ, `LOS_FEEDBACK`): eq. 14's input"),
    Field("speed_mps", 0.0, 2.0, "m/s",
          "speed over ground of the estimate (0 until the EKF reports a velocity)"),
    Field("beta_hat_rad", -math.pi / 2, math.pi / 2, "rad",
          "ALOS sideslip estimate β̂ (eq. 12; 0 for LOS)"),
    Field("yaw_rate_radps", -5.0, 5.0, "rad/s", "estimated yaw rate r, + to starboard"),
    Field("curvature_near_per_m", -10.0, 10.0, "1/m",
          f"the path's mean curvature over the next {NEAR_M:g} m: its course change / distance,"
          " + bending to starboard"),
    Field("curvature_far_per_m", -10.0, 10.0, "1/m", f"the same over the next {FAR_M:g} m"),
    Field("progress", 0.0, 1.0, "", "fraction of the mission's segments behind the vehicle"),
)  # fmt: skip


def curvature_ahead(path: WaypointPath, guidance: GuidanceOutput, distance_m: float) -> float:
    """Mean curvature [1/m] of ``path`` over ``distance_m`` ahead of the vehicle's
    along-track position: the change of the path's course there over the distance."""
    ahead = course_ahead(path, guidance.segment, guidance.along_track_m, distance_m)
    return wrap_pi(ahead - guidance.path_course_rad) / distance_m


def progress(path: WaypointPath, guidance: GuidanceOutput) -> float:
    """Segments done plus the fraction of the active one, over all of them [0, 1]."""
    if guidance.finished:
        return 1.0
    k = min(guidance.segment, path.n_segments - 1)
    part = min(max(guidance.along_track_m / float(path.length_m[k]), 0.0), 1.0)
    return (k + part) / path.n_segments


def firmware_view(
    report: TickReport, guidance: GuidanceOutput | None, path: WaypointPath
) -> FloatArray:
    """The ``FIRMWARE_VIEW`` entries [their units], unclipped, from the controller's last
    ``report`` (its estimate and heading error), guidance's last output while following
    (``guidance``: None before the first tick that followed) and the mission ``path``."""
    nav = report.nav
    speed = speed_over_ground(nav)
    speed = speed if math.isfinite(speed) else 0.0
    yaw_rate = nav.r_radps if math.isfinite(nav.r_radps) else 0.0
    if guidance is None:
        return np.array([0.0, 0.0, speed, 0.0, yaw_rate, 0.0, 0.0, 0.0])
    heading_error = report.heading_error_rad  # NaN on a tick that did not follow
    return np.array(
        [
            guidance.cross_track_m,
            heading_error if math.isfinite(heading_error) else 0.0,
            speed,
            guidance.beta_hat_rad,
            yaw_rate,
            curvature_ahead(path, guidance, NEAR_M),
            curvature_ahead(path, guidance, FAR_M),
            progress(path, guidance),
        ]
    )


def clip(values: FloatArray, fields: Sequence[Field]) -> npt.NDArray[np.float32]:
    """``values`` as float32 inside the fields' bounds (NaN → 0)."""
    low = np.array([f.low for f in fields])
    high = np.array([f.high for f in fields])
    return np.clip(np.nan_to_num(values, nan=0.0), low, high).astype(np.float32)
