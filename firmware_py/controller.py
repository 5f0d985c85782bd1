"""The control tick: sensor frame in, servo frame out.

    estimation → guidance (LOS/ALOS) → mapping (eq. 14–15) → CPG (eq. 13) → servo mapping

``Controller`` owns the stages' state, the mode machine and the mission. It does no I/O
and reads no clock: time comes from the frames. Operator requests (arm, mode, mission) come
as method calls from whatever carries the ground-station link and return "" on success or
the reason for refusing. Events for the ground station (STATUSTEXT, waypoints reached) are
queued in bounded deques for the telemetry task to drain.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
import numpy.typing as npt

from firmware_py import cpg
from firmware_py.angles import wrap_pi
from firmware_py.config import ControllerConfig, EstimatorType, controller_config, new_param_store
from firmware_py.ekf import EkfEstimator
from firmware_py.estimation import DirectFeedback, Estimator
from firmware_py.guidance.los import GuidanceOutput, GuidanceState, los_step
from firmware_py.guidance.path import WaypointPath
from firmware_py.joints import N_BODY_JOINTS, N_JOINTS
from firmware_py.mapping import cpg_targets
from firmware_py.messages import NavState, SensorFrame, ServoFrame
from firmware_py.modes import Behaviour, ModeId, ModeMachine, VehicleStatus
from firmware_py.params import ParamStore
from firmware_py.servo import ServoState, neutral_pulses, servo_step

FloatArray = npt.NDArray[np.float64]
EVENT_QUEUE_LEN = 32
MAX_TICK_DT_S = 0.5  # a gap longer than this is treated as a pause, not integrated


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


@dataclass(frozen=True)
class TickReport:
    """What one tick saw and decided, for telemetry and tests."""

    time_usec: int
    mode: ModeId
    nav: NavState
    guidance: GuidanceOutput | None  # None when not following
    heading_error_rad: float  # wrap(χ_d − ψ); NaN when not following
    joint_angles_rad: FloatArray  # commanded θ for joints 1–9 before servo limits
    pwm_us: tuple[int, ...]


class Controller:
    """``estimator`` overrides the one parameter EST_TYPE selects (tests use this)."""

    def __init__(self, params: ParamStore | None = None, estimator: Estimator | None = None):
        self.params = params if params is not None else new_param_store()
        self._fixed_estimator = estimator is not None
        self.estimator: Estimator = estimator if estimator is not None else DirectFeedback()
        self._estimator_type: EstimatorType | None = None
        self.modes = ModeMachine(self)
        self.mission: WaypointPath | None = None
        self.statustext: deque[tuple[Severity, str]] = deque(maxlen=EVENT_QUEUE_LEN)
        self.reached: deque[int] = deque(maxlen=EVENT_QUEUE_LEN)  # MISSION_ITEM_REACHED seqs
        self.failsafe_reason = ""
        self.clock_resets = 0  # sensor clock went backwards (plant restarted)
        # Sensor-clock times [µs] of the first AUTO tick of a mission and of its last
        # waypoint, for run reports (None until they happen).
        self.mission_started_usec: int | None = None
        self.mission_completed_usec: int | None = None
        self._config_version = -1
        self._config = self.config
        self._cpg = cpg.CpgState.initial(self._config.cpg)
        self._servo = ServoState.initial()
        self._guidance = GuidanceState()
        self._last_time_usec: int | None = None
        self._nav = NavState.invalid()
        self.last: TickReport | None = None

    # -- configuration --------------------------------------------------------------------
    @property
    def config(self) -> ControllerConfig:
        """Stage configuration, rebuilt only when a parameter changed."""
        if self._config_version != self.params.version:
            self._config = controller_config(self.params.values())
            self._config_version = self.params.version
            self._configure_estimator(self._config)
        return self._config

    def _configure_estimator(self, cfg: ControllerConfig) -> None:
        if self._fixed_estimator:
            return
        if cfg.estimator != self._estimator_type:
            self._estimator_type = cfg.estimator
            if cfg.estimator is EstimatorType.EKF:
                self.estimator = EkfEstimator(cfg.ekf)
            else:
                self.estimator = DirectFeedback()
        elif isinstance(self.estimator, EkfEstimator):
            self.estimator.configure(cfg.ekf)

    # -- operator requests ----------------------------------------------------------------
    def status(self) -> VehicleStatus:
        return VehicleStatus(
            nav_valid=self._nav.valid,
            mission_valid=self.mission is not None,
            failsafe=self.failsafe_reason,
        )

    def _request(self, target: ModeId) -> str:
        reason = self.modes.request(target, self.status())
        if reason:
            self.say(Severity.WARNING, reason)
        return reason

    def arm(self) -> str:
        if self.modes.armed:
            return ""
        return self._request(ModeId.HOLD)

    def disarm(self) -> str:
        return self._request(ModeId.STANDBY)

    def set_mode(self, mode: ModeId) -> str:
        return self._request(mode)

    def start_mission(self) -> str:
        """MAV_CMD_MISSION_START: follow the mission from its first waypoint."""
        self._guidance = GuidanceState()
        self.mission_started_usec = self.mission_completed_usec = None
        return self._request(ModeId.AUTO)

    def set_mission(self, path: WaypointPath | None) -> None:
        """Replace the mission (already validated by the mission server). Guidance restarts
        at the first segment; in AUTO an empty mission drops the vehicle to HOLD."""
        self.mission = path
        self._guidance = GuidanceState()
        if path is None and self.modes.id == ModeId.AUTO:
            self._request(ModeId.HOLD)

    def set_current_waypoint(self, waypoint: int) -> str:
        """MISSION_SET_CURRENT: head for path waypoint ``waypoint`` (≥ 1) next."""
        if self.mission is None:
            return "no mission loaded"
        if not 0 <= waypoint < self.mission.n_waypoints:
            return f"waypoint {waypoint} outside the mission"
        segment = max(waypoint - 1, 0)
        self._guidance = GuidanceState(segment=segment, beta_hat_rad=self._guidance.beta_hat_rad)
        return ""

    def raise_failsafe(self, reason: str) -> None:
        if self.failsafe_reason == reason:
            return
        self.failsafe_reason = reason
        self.say(Severity.CRITICAL, f"failsafe: {reason}")
        self.modes.failsafe()

    def clear_failsafe(self) -> None:
        if self.failsafe_reason:
            self.say(Severity.NOTICE, f"failsafe cleared: {self.failsafe_reason}")
        self.failsafe_reason = ""

    def say(self, severity: Severity, text: str) -> None:
        self.statustext.append((severity, text))

    def on_mode_enter(self, mode: ModeId) -> None:
        if mode == ModeId.AUTO and self._guidance.finished:
            self._guidance = GuidanceState()
        self.say(Severity.INFO, f"mode {mode.name}")

    # -- the tick -------------------------------------------------------------------------
    def _dt(self, time_usec: int) -> float:
        last, self._last_time_usec = self._last_time_usec, time_usec
        if last is None:
            return 0.0
        if time_usec < last:
            self.clock_resets += 1
            self.estimator.reset()
            self.say(Severity.WARNING, "sensor clock went backwards: plant reset")
            return 0.0
        return min((time_usec - last) * 1e-6, MAX_TICK_DT_S)

    def tick(self, frame: SensorFrame, now_usec: int | None = None) -> ServoFrame:
        """One control step for ``frame``. The step's time comes from the frame (lockstep) or,
        in real time, from the firmware's own timer ``now_usec`` [µs], so that a frame used
        twice (latest-sample semantics) still advances the gait by the loop period."""
        cfg = self.config
        dt = self._dt(frame.time_usec if now_usec is None else now_usec)
        nav = self.estimator.update(frame, dt)
        self._nav = nav
        if isinstance(self.estimator, EkfEstimator):
            health = self.estimator.health
            if not health.healthy:
                self.raise_failsafe(f"estimator: {health.reason}")
        behaviour = self.modes.mode.update(self.status())
        report_guidance: GuidanceOutput | None = None
        heading_error = math.nan
        if behaviour is Behaviour.FOLLOW and not (nav.valid and self.mission is not None):
            behaviour = Behaviour.GLIDE  # nothing to steer on this tick
        if behaviour is Behaviour.FOLLOW:
            assert self.mission is not None
            if self.mission_started_usec is None:
                self.mission_started_usec = frame.time_usec
            self._guidance, report_guidance = los_step(
                self.mission, self._guidance, nav.x_m, nav.y_m, dt, cfg.guidance
            )
            self.reached.extend(report_guidance.reached)
            heading_error = wrap_pi(report_guidance.course_rad - nav.psi_rad)
            amp_target, offset_target = cpg_targets(heading_error, cfg.mapping)
            if report_guidance.finished:
                self.mission_completed_usec = frame.time_usec
                self.say(Severity.INFO, "mission complete")
                self._request(ModeId.HOLD)
        else:
            amp_target = offset_target = np.zeros(N_BODY_JOINTS)

        angles = np.zeros(N_JOINTS)  # flippers (J8, J9) held at trim
        if behaviour is Behaviour.NEUTRAL:
            self._cpg = cpg.CpgState.initial(cfg.cpg)
            self._servo = ServoState(angles, self._servo.clamped, self._servo.faults)
            pwm = neutral_pulses(cfg.servo)
        else:
            command = cpg.CpgCommand(amp_target, offset_target)
            self._cpg = cpg.step(self._cpg, command, dt, cfg.cpg)
            angles[:N_BODY_JOINTS] = self._cpg.angles_rad()
            self._servo, pwm = servo_step(self._servo, angles, dt, cfg.servo)
        self.last = TickReport(
            time_usec=frame.time_usec,
            mode=self.modes.id,
            nav=nav,
            guidance=report_guidance,
            heading_error_rad=heading_error,
            joint_angles_rad=angles,
            pwm_us=pwm,
        )
        return ServoFrame(time_usec=frame.time_usec, pwm_us=pwm)

    @property
    def guidance_state(self) -> GuidanceState:
        return self._guidance

    @property
    def servo_clamps(self) -> tuple[int, ...]:
        return tuple(int(c) for c in self._servo.clamped)
