"""What the control tick reports and is told: severities and failsafes, what steering
decided, a look-ahead command from outside, and the tick's report (``firmware_py.controller``
produces them; the process, telemetry and the learning environments read them)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from firmware_py import cpg
from firmware_py.depth import DepthReport
from firmware_py.guidance.los import GuidanceOutput
from firmware_py.messages import NavState
from firmware_py.modes import ModeId


class Severity(IntEnum):
    """MAVLink MAV_SEVERITY values."""

    EMERGENCY = 0
    ALERT = 1
    CRITICAL = 2
    ERROR = 3
    WARNING = 4
    NOTICE = 5
    INFO = 6
    DEBUG = 7


class FailsafeKind(IntEnum):
    SENSOR = 0  # no sensor frame for FS_SENSOR_TMO: servos neutral
    GCS = 1  # no ground-station heartbeat for FS_GCS_TMO: FS_GCS_ACT says what happens
    ESTIMATOR = 2  # the EKF diverged: servos neutral; cleared by disarming (filter reset)
    RESET = 3  # the sensor clock jumped back (plant restarted); cleared once nav is valid
    FENCE = 4  # about to leave the pool fence: HOLD; cleared once no longer heading out
    DEPTH = 5  # depth controlled but the depth sensor lost or rejected: FAILSAFE (surface)
    DEPTH_FENCE = 6  # deeper than FENCE_DPT_MAX: HOLD (surface); cleared once back above it


@dataclass(frozen=True)
class FailsafeEvent:
    """A failsafe raised: when, which, why (for the run's report)."""

    time_usec: int  # sensor-clock time of the last tick before it was raised [µs]
    kind: FailsafeKind
    reason: str


@dataclass(frozen=True, eq=False)
class Steering:
    """What steering decided this tick: the gait's targets and why."""

    guidance: GuidanceOutput | None  # None when not following
    heading_error_rad: float  # wrap(χ_d − ψ or χ) [rad]; NaN when the body is stilled
    command: cpg.CpgCommand  # the CPG's amplitude and offset targets, gait joints [rad]
    on_course: bool = False  # the course over ground, not the heading, was fed back
    mission_guidance: GuidanceOutput | None = None  # guidance's own output, before the fence

    @property
    def course_rad(self) -> float:
        """The desired course χ_d [rad]; NaN when not following (for the fence)."""
        return self.guidance.course_rad if self.guidance is not None else math.nan


@dataclass(frozen=True)
class LookaheadCommand:
    """A look-ahead from outside the configured law: Δ = base × ``scale``, where the base is
    ``lookahead_m`` [m] or, when None, the law of ``LOS_DELTA_MODE`` 0/1 (fixed or adaptive).
    A learned policy's decision, or a learning agent's (``Controller.command_lookahead``)."""

    scale: float = 1.0  # [-], > 0
    lookahead_m: float | None = None  # [m], > 0; None: the configured law's


@dataclass(frozen=True)
class TickReport:
    """What one tick saw and decided, for telemetry and tests."""

    time_usec: int
    mode: ModeId
    nav: NavState
    guidance: GuidanceOutput | None  # None when not following
    heading_error_rad: float  # wrap(χ_d − ψ or χ, LOS_FEEDBACK); NaN when not following
    joint_angles_rad: tuple[float, ...]  # commanded θ of every joint before servo limits
    pwm_us: tuple[int, ...]
    on_course: bool = False  # steered on the course over ground (LOS_FEEDBACK = course)
    depth: DepthReport | None = None  # the depth stages' (firmware_py/depth/)
