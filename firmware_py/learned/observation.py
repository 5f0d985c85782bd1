"""What a look-ahead policy sees: the one definition, for the firmware and for learning.

The firmware builds this observation in its tick when ``LOS_DELTA_MODE`` = 2 (learned), and
``robodolphin_gym``'s ``PathFollow-v1`` imports the same function, so that a policy trained
there sees in flight exactly what it saw in training. Everything is what the firmware knows
(its estimate, guidance's last output, the uploaded mission), never the plant's truth, and
lengths are in body lengths L (``VEH_LENGTH``), so that a look-ahead learnt on one body can be
read on another.

Each entry is declared once (``Field``: name, bounds, unit, meaning); docs/gym.md's table is
built from ``LOOKAHEAD_VIEW``. Values are clipped to the bounds and cast to float32 (the
dtype of the environment's Box); a quantity the firmware does not have yet (the EKF's
velocity before its σ is small, guidance before the first tick that followed) is 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from firmware_py.angles import wrap_pi
from firmware_py.guidance.los import GuidanceOutput
from firmware_py.guidance.path import WaypointPath, course_ahead
from firmware_py.messages import NavState
from firmware_py.steering import speed_over_ground

FloatArray = npt.NDArray[np.float64]
Float32Array = npt.NDArray[np.float32]

# The windows ahead over which the path's mean curvature is seen [L]: the next body length,
# the one after it, and the two after those (a look-ahead of 0.5–4 L reaches into all three).
CURVATURE_WINDOWS_L: tuple[tuple[float, float], ...] = ((0.0, 1.0), (1.0, 2.0), (2.0, 4.0))


@dataclass(frozen=True)
class Field:
    """One entry of an observation or action vector: its bounds, unit and meaning."""

    name: str
    low: float
    high: float
    unit: str
    meaning: str


def _window_field(start_L: float, end_L: float) -> Field:
    return Field(
        f"curvature_{start_L:g}_{end_L:g}L",
        -10.0,
        10.0,
        "1/L",
        f"the path's mean curvature from {start_L:g} to {end_L:g} L ahead of the vehicle's "
        "along-track position (its course change over the window / the window's length, "
        "× L), + bending to starboard",
    )


LOOKAHEAD_VIEW: tuple[Field, ...] = (
    Field("cross_track_L", -5.0, 5.0, "L",
          "cross-track error y_e of the estimate to the active segment / L, + to starboard"),
    Field("heading_error_rad", -math.pi, math.pi, "rad",
          "desired course χ_d minus the angle fed back (ψ or χ, `LOS_FEEDBACK`): eq. 14's input"),
    Field("speed_Lps", 0.0, 3.0, "L/s",
          "speed over ground of the estimate / L (0 until the EKF reports a velocity)"),
    Field("yaw_rate_radps", -5.0, 5.0, "rad/s", "estimated yaw rate r, + to starboard"),
    Field("beta_hat_rad", -math.pi / 2, math.pi / 2, "rad",
          "ALOS sideslip estimate β̂ (eq. 12; 0 for LOS)"),
    *(_window_field(a, b) for a, b in CURVATURE_WINDOWS_L),
)  # fmt: skip

_LOW = np.array([f.low for f in LOOKAHEAD_VIEW])
_HIGH = np.array([f.high for f in LOOKAHEAD_VIEW])


def curvature_between(
    path: WaypointPath, guidance: GuidanceOutput, start_m: float, end_m: float
) -> float:
    """Mean curvature [1/m] of ``path`` between ``start_m`` and ``end_m`` (> start) ahead of
    the vehicle's along-track position: the change of the path's course over the window
    divided by its length."""
    first = course_ahead(path, guidance.segment, guidance.along_track_m, start_m)
    last = course_ahead(path, guidance.segment, guidance.along_track_m, end_m)
    return wrap_pi(last - first) / (end_m - start_m)


def lookahead_observation(
    nav: NavState,
    heading_error_rad: float,
    guidance: GuidanceOutput | None,
    path: WaypointPath,
    body_length_m: float,
) -> Float32Array:
    """``LOOKAHEAD_VIEW`` [their units], clipped, float32: from the estimate ``nav``, the
    tick's heading error (NaN when it did not follow), guidance's last output while
    following (None before the first) and the mission ``path``; L = ``body_length_m``."""
    length = body_length_m
    speed = speed_over_ground(nav)
    speed_L = speed / length if math.isfinite(speed) else 0.0
    yaw_rate = nav.r_radps if math.isfinite(nav.r_radps) else 0.0
    values = np.zeros(len(LOOKAHEAD_VIEW))
    values[2], values[3] = speed_L, yaw_rate
    if guidance is not None:
        values[0] = guidance.cross_track_m / length
        values[1] = heading_error_rad if math.isfinite(heading_error_rad) else 0.0
        values[4] = guidance.beta_hat_rad
        for i, (a, b) in enumerate(CURVATURE_WINDOWS_L):
            values[5 + i] = curvature_between(path, guidance, a * length, b * length) * length
    return clip_view(values)


def clip_view(values: FloatArray) -> Float32Array:
    """``values`` inside ``LOOKAHEAD_VIEW``'s bounds (NaN → 0), as float32."""
    return np.clip(np.nan_to_num(values, nan=0.0), _LOW, _HIGH).astype(np.float32)


def field_names(fields: Sequence[Field]) -> tuple[str, ...]:
    return tuple(f.name for f in fields)
