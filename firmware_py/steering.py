"""Steering: from guidance's desired course to the errors the mapping functions take.

Two choices the paper makes one way and this body asks for another, each one parameter
away from the paper (docs/tuning.md):

* **Feedback** (``LOS_FEEDBACK``). LOS (eq. 8, 11) produces a desired *course* χ_d; the
  paper compares it with the head's heading ψ (``HEADING``). This body slips sideways in a
  bend — docs/validation.md measures drift angles of tens of degrees in a turn — so
  ``COURSE`` compares χ_d with the course over ground, as Fossen's (2021, §12.4) course
  autopilots do: χ = ψ + β̄, where β̄ is the drift angle atan2(v_E, v_N) − ψ of the
  estimated velocity, low-passed over ``course_tau_s``. The filter is there because the head
  of an articulated swimmer sways with its tail's recoil (docs/plant.md): the raw course of
  the head swings by tens of degrees within a tail beat, while the drift that matters for
  steering changes over a bend. Below a speed where the velocity's direction says nothing,
  and when the estimator has no velocity at all (``EST_TYPE`` = 0: only the EKF estimates
  one), the drift relaxes to 0, i.e. to the heading.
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
        well enough and the drift relaxes to 0 (chosen: a quarter of the cruise speed;
        the estimated velocity's own error is of the order of 0.01 m/s).
    course_tau_s : time constant of the drift angle's low-pass [s] (chosen: one tail beat
        at the paper's 0.6 Hz, 1.7 s).
    amplitude_mode : what eq. 15 takes.
    preview_tau_s : surge time constant [s]; the preview distance is speed × this.
    preview_min_m : the preview distance when the speed is not known or slower [m].
    """

    feedback: Feedback = Feedback.HEADING
    course_min_speed_mps: float = 0.05
    course_tau_s: float = 1.7
    amplitude_mode: AmplitudeMode = AmplitudeMode.PAPER
    preview_tau_s: float = 5.8
    preview_min_m: float = 0.2

    def __post_init__(self) -> None:
        for name in ("course_min_speed_mps", "course_tau_s", "preview_tau_s", "preview_min_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be ≥ 0 and finite, got {value}")


def speed_over_ground(nav: NavState) -> float:
    """|v| from the estimate [m/s]; NaN when the estimator gives no velocity."""
    return math.hypot(nav.vn_mps, nav.ve_mps)


@dataclass(frozen=True)
class SteeringState:
    """What steering remembers between ticks."""

    drift_rad: float = 0.0  # β̄: the low-passed drift angle χ − ψ [rad]


def drift_step(
    state: SteeringState, nav: NavState, dt_s: float, cfg: SteeringConfig
) -> SteeringState:
    """One step of the drift angle's first-order low-pass (forward Euler, exact for dt ≪ τ):
    towards atan2(v_E, v_N) − ψ while the vehicle is fast enough, towards 0 otherwise."""
    speed = speed_over_ground(nav)
    target = 0.0
    if math.isfinite(speed) and speed >= max(cfg.course_min_speed_mps, 1e-9):
        target = wrap_pi(math.atan2(nav.ve_mps, nav.vn_mps) - nav.psi_rad)
    if cfg.course_tau_s <= 0.0:
        return SteeringState(target)
    gain = min(1.0, dt_s / cfg.course_tau_s)
    return SteeringState(wrap_pi(state.drift_rad + gain * wrap_pi(target - state.drift_rad)))


def feedback_angle(nav: NavState, state: SteeringState, cfg: SteeringConfig) -> tuple[float, bool]:
    """The angle χ_d is compared with [rad], and whether it is the course (else ψ)."""
    if cfg.feedback is Feedback.COURSE:
        return wrap_pi(nav.psi_rad + state.drift_rad), True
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


def steer_step(
    state: SteeringState,
    guidance: GuidanceOutput,
    path: WaypointPath,
    nav: NavState,
    dt_s: float,
    cfg: SteeringConfig,
) -> tuple[SteeringState, SteeringErrors]:
    """Heading error for eq. 14 and the amplitude input for eq. 15 (module docstring), after
    one step of the drift filter over ``dt_s`` [s]."""
    if cfg.feedback is Feedback.COURSE:
        state = drift_step(state, nav, dt_s, cfg)
    angle, on_course = feedback_angle(nav, state, cfg)
    heading_error = wrap_pi(guidance.course_rad - angle)
    if cfg.amplitude_mode is AmplitudeMode.PREVIEW:
        ahead = course_ahead(
            path, guidance.segment, guidance.along_track_m, preview_distance(nav, cfg)
        )
        amplitude_error = wrap_pi(ahead - guidance.path_course_rad)
    else:
        amplitude_error = heading_error
    return state, SteeringErrors(heading_error, amplitude_error, on_course)


@dataclass(frozen=True)
class BeatMeanVelocity:
    """The estimated velocity low-passed over about a tail beat: where the vehicle is going,
    without the sway the head's recoil adds within a beat. NaN while there is no velocity."""

    vn_mps: float = math.nan  # north [m/s]
    ve_mps: float = math.nan  # east [m/s]


def beat_mean_step(
    mean: BeatMeanVelocity, nav: NavState, dt_s: float, tau_s: float
) -> BeatMeanVelocity:
    """One step of the first-order low-pass of the velocity (time constant ``tau_s`` [s],
    LOS_CRS_TAU); it restarts from the estimate whenever the estimate had no velocity."""
    if not (math.isfinite(nav.vn_mps) and math.isfinite(nav.ve_mps)):
        return BeatMeanVelocity()
    if not math.isfinite(mean.vn_mps) or tau_s <= 0.0:
        return BeatMeanVelocity(nav.vn_mps, nav.ve_mps)
    gain = min(1.0, dt_s / tau_s)
    return BeatMeanVelocity(
        mean.vn_mps + gain * (nav.vn_mps - mean.vn_mps),
        mean.ve_mps + gain * (nav.ve_mps - mean.ve_mps),
    )
