"""Steering: from guidance's desired course to the errors the mapping functions take.

Two choices the paper makes one way and this body asks for another, each one parameter
away from the paper (docs/tuning.md):

* **Feedback** (``LOS_FEEDBACK``). LOS (eq. 8, 11) produces a desired *course* χ_d; the
  paper compares it with the head's heading ψ (``HEADING``). This body slips sideways in a
  bend — docs/validation.md measures drift angles of tens of degrees in a turn — so
  ``COURSE`` compares χ_d with the course over ground χ = atan2(v_E, v_N) estimated from
  the velocity, as Fossen's (2021, §12.4) course autopilots do, and falls back to ψ below
  a speed where the velocity's direction says nothing — and when the estimator has no
  velocity at all (``EST_TYPE`` = 0, direct feedback: only the EKF estimates one).
* **Amplitude** (``MAP_AMP_MODE``). Eq. 15 slows the fluke from the heading error *now*
  (``PAPER``): the body's speed answers with a time constant of seconds (≈ 6 s from rest,
  docs/validation.md) while a bend lasts a few, so it slows in the bend, too late.
  ``PREVIEW`` feeds eq. 15 the bend *ahead* instead — the change of the path's course over
  the distance the vehicle covers in one surge time constant — so it slows before it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from firmware_py.angles import wrap_pi
from firmware_py.guidance.los import GuidanceOutput
from firmware_py.guidance.path import WaypointPath, course_ahead
from firmware_py.messages import NavState


class Feedback(IntEnum):
    """What the desired course is compared with (``LOS_FEEDBACK``)."""

    HEADING = 0  # the paper: the head's heading ψ
    COURSE = 1  # the course over ground χ from the estimated velocity


class AmplitudeMode(IntEnum):
    """What drives eq. 15's amplitude Gaussian (``MAP_AMP_MODE``)."""

    PAPER = 0  # the heading error now (eq. 15 as the paper writes it)
    PREVIEW = 1  # the path's course change over the preview distance ahead


@dataclass(frozen=True)
class SteeringConfig:
    """Steering choices, SI units.

    feedback : what χ_d is compared with.
    course_min_speed_mps : below this speed over ground [m/s] the course is not defined
        well enough and the heading is used instead (chosen: a quarter of the cruise speed;
        the estimated velocity's own error is of the order of 0.01 m/s).
    amplitude_mode : what eq. 15 takes.
    preview_tau_s : surge time constant [s]; the preview distance is speed × this.
    preview_min_m : the preview distance when the speed is not known or slower [m].
    """

    feedback: Feedback = Feedback.HEADING
    course_min_speed_mps: float = 0.05
    amplitude_mode: AmplitudeMode = AmplitudeMode.PAPER
    preview_tau_s: float = 5.8
    preview_min_m: float = 0.2

    def __post_init__(self) -> None:
        for name in ("course_min_speed_mps", "preview_tau_s", "preview_min_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be ≥ 0 and finite, got {value}")


def speed_over_ground(nav: NavState) -> float:
    """|v| from the estimate [m/s]; NaN when the estimator gives no velocity."""
    return math.hypot(nav.vn_mps, nav.ve_mps)


def feedback_angle(nav: NavState, cfg: SteeringConfig) -> tuple[float, bool]:
    """The angle χ_d is compared with [rad], and whether it is the course (else ψ)."""
    if cfg.feedback is Feedback.COURSE:
        speed = speed_over_ground(nav)
        if math.isfinite(speed) and speed >= max(cfg.course_min_speed_mps, 1e-9):
            return math.atan2(nav.ve_mps, nav.vn_mps), True
    return nav.psi_rad, False


def preview_distance(nav: NavState, cfg: SteeringConfig) -> float:
    """How far ahead the amplitude looks [m]: speed × surge time constant, ≥ the minimum."""
    speed = speed_over_ground(nav)
    if not math.isfinite(speed):
        return cfg.preview_min_m
    return max(speed * cfg.preview_tau_s, cfg.preview_min_m)


@dataclass(frozen=True)
class SteeringErrors:
    """The inputs of the mapping functions for one tick."""

    heading_error_rad: float  # wrap(χ_d − ψ or χ) [rad]: eq. 14's input
    amplitude_error_rad: float  # eq. 15's input [rad]: the same, or the bend ahead
    on_course: bool  # the course (not the heading) was fed back


def steering_errors(
    guidance: GuidanceOutput, path: WaypointPath, nav: NavState, cfg: SteeringConfig
) -> SteeringErrors:
    """Heading error for eq. 14 and the amplitude input for eq. 15 (module docstring)."""
    angle, on_course = feedback_angle(nav, cfg)
    heading_error = wrap_pi(guidance.course_rad - angle)
    if cfg.amplitude_mode is AmplitudeMode.PREVIEW:
        ahead = course_ahead(
            path, guidance.segment, guidance.along_track_m, preview_distance(nav, cfg)
        )
        amplitude_error = wrap_pi(ahead - guidance.path_course_rad)
    else:
        amplitude_error = heading_error
    return SteeringErrors(heading_error, amplitude_error, on_course)
