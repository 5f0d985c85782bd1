"""The control tick: sensor frame in, servo frame out.

    estimation → guidance (LOS/ALOS) → mapping (eq. 14–15) → CPG (eq. 13) → servo mapping

``Controller`` owns the stages' state, the mode machine and the mission. It does no I/O
and reads no clock: time comes from the frames. Operator requests (arm, mode, mission) come
as method calls from whatever carries the ground-station link and return "" on success or
the reason for refusing. Events for the ground station (STATUSTEXT, waypoints reached) are
queued in bounded deques for the telemetry task to drain.

Failsafes are kept by kind (``FailsafeKind``), each with its reason; while any is active
the vehicle cannot arm, enter HOLD, AUTO or SYSID. The tick raises and clears the
estimator, fence and plant-reset ones itself; the process reports the sensor stream and the
ground station
(``on_sensor_lost``/``on_sensor_back``, ``on_gcs_lost``/``on_gcs_back``, ``on_sensor_reset``),
because only it has a wall clock.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace

from firmware_py import cpg, failsafe
from firmware_py.config import ControllerConfig, EstimatorType, controller_config, new_param_store
from firmware_py.depth import DepthStage
from firmware_py.depth_tick import DepthTick
from firmware_py.ekf import EkfEstimator
from firmware_py.estimation import DirectFeedback, Estimator
from firmware_py.failsafe import (
    GcsAction,
    circle_heading_error,
    clear_course,
    fence_breach,
    fence_room,
    path_inside,
    turn_away_sign,
)
from firmware_py.frame import DOLPHIN, Frame
from firmware_py.guidance.lookahead import LookaheadMode
from firmware_py.guidance.los import GuidanceConfig, GuidanceOutput, GuidanceState, los_step
from firmware_py.guidance.path import WaypointPath
from firmware_py.learned.mlp import MlpPolicy
from firmware_py.learned.observation import lookahead_observation
from firmware_py.mapping import MappingResidual, cpg_targets, residual_targets
from firmware_py.messages import NavState, SensorFrame, ServoFrame
from firmware_py.modes import Behaviour, ModeId, ModeMachine, VehicleStatus
from firmware_py.params import ParamStore
from firmware_py.servo import ServoState, neutral_pulses, servo_step
from firmware_py.steering import BeatMeanVelocity, SteeringState, beat_mean_step, steer_step
from firmware_py.sysid import Programme
from firmware_py.tick_commands import OutsideCommands
from firmware_py.tick_types import (
    FailsafeEvent,
    FailsafeKind,
    LookaheadCommand,
    Severity,
    Steering,
    TickReport,
)

EVENT_QUEUE_LEN = 32
FAILSAFE_LOG_LEN = 32  # the failsafes raised, kept for the run's report (the first ones)
MAX_TICK_DT_S = 0.5  # a gap longer than this is treated as a pause, not integrated


class Controller(OutsideCommands, DepthTick):
    """The control tick of one vehicle's ``frame`` (the paper's dolphin unless given; the
    ``params`` must be its table, `new_param_store(frame)`). ``estimator`` overrides the one
    parameter EST_TYPE selects (tests use this); ``policy`` is the learned look-ahead that
    ``LOS_DELTA_MODE`` = 2 flies (its store must know it is there:
    ``new_param_store(frame, policy.kind)``)."""

    def __init__(
        self,
        params: ParamStore | None = None,
        estimator: Estimator | None = None,
        policy: MlpPolicy | None = None,
        frame: Frame | None = None,
    ):
        self.frame = frame if frame is not None else DOLPHIN
        self.params = params if params is not None else new_param_store(self.frame)
        self.policy = policy
        n, n_gait = self.frame.n_joints, self.frame.n_gait
        self._still = (0.0,) * n_gait  # the CPG's targets for a still body [rad]
        self._neutral = (0.0,) * n  # every joint at its trim [rad]
        # the gait joints first (the dolphin's J1–J7), the fins after them at trim: the
        # joint angles are the CPG's followed by zeros; otherwise they are placed one by one
        self._gait_first = self.frame.gait_joints == tuple(range(n_gait))
        self._at_trim = (0.0,) * (n - n_gait)
        fin = self.frame.side_fin  # dive planes: horizontal fins after the whole gait chain
        self._dive_planes = fin is not None and not fin.vertical and n_gait == self.frame.n_body
        self.depth = DepthStage()  # the third dimension (firmware_py/depth/, depth_tick.py)
        self._fixed_estimator = estimator is not None
        self.estimator: Estimator = estimator if estimator is not None else DirectFeedback()
        self._estimator_type: EstimatorType | None = None
        self.modes = ModeMachine(self)
        self.mission: WaypointPath | None = None
        self.statustext: deque[tuple[Severity, str]] = deque(maxlen=EVENT_QUEUE_LEN)
        self.reached: deque[int] = deque(maxlen=EVENT_QUEUE_LEN)  # MISSION_ITEM_REACHED seqs
        self.failsafes: dict[FailsafeKind, str] = {}  # active failsafes and their reasons
        self.failsafe_count = 0  # failsafes raised since start
        self.failsafe_log: list[FailsafeEvent] = []  # the first FAILSAFE_LOG_LEN raised
        self.fence_clearances = 0  # times the fence steered clear of an edge (AUTO went on)
        self._clearing: failsafe.Edge | None = None  # the edge the fence is steering clear of
        self.clock_resets = 0  # sensor clock went backwards (plant restarted)
        self._resume_pending = False  # FS_SENSOR_RESUME: resume AUTO once nav is valid
        self._resume_allowed = False  # the sensor failsafe stopped a running mission
        self._circling = 0.0  # HOLD after a fence breach: circle this way (+1 starboard)
        # Sensor-clock times [µs] of the first AUTO tick of a mission and of its last
        # waypoint, for run reports (None until they happen).
        self.mission_started_usec: int | None = None
        self.mission_completed_usec: int | None = None
        self._config_version = -1
        self._config = self.config
        self._cpg = cpg.CpgState.initial(self._config.cpg)
        self._servo = ServoState.initial(self.frame.n_joints)
        self._guidance = GuidanceState()
        self._last_waypoint: int | None = None  # MISSION_START's last item, as a waypoint
        self._steering = SteeringState()
        self._beat_mean = BeatMeanVelocity()
        self._last_time_usec: int | None = None
        self._nav = NavState.invalid()
        self._gait_command: cpg.CpgCommand | None = None  # command_gait: targets from outside
        self._lookahead_command: LookaheadCommand | None = None  # command_lookahead
        self._mapping_residual: MappingResidual | None = None  # command_mapping
        self._programme = Programme(self.frame.programme)  # what SYSID flies (sysid.py)
        # the learned look-ahead: its decision in force, ticks to its next one, the last
        # guidance output while following (what the policy observes) and the guidance
        # configuration its base makes (cached: (config it came from, base) → config)
        self._policy_command = LookaheadCommand()
        self._policy_countdown = 1
        self._policy_guidance: GuidanceOutput | None = None
        self._command_guidance: tuple[GuidanceConfig, float, GuidanceConfig] | None = None
        self.last: TickReport | None = None

    # -- configuration --------------------------------------------------------------------
    @property
    def config(self) -> ControllerConfig:
        """Stage configuration, rebuilt only when a parameter changed."""
        if self._config_version != self.params.version:
            self._config = controller_config(self.params.values(), self.frame)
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
            depth_fault=self.depth.fault(),
            mission_depth=self.mission is not None and self.mission.has_depth,
        )

    def _request(self, target: ModeId) -> str:
        reason = self.modes.request(target, self.status())
        if reason:
            self.say(Severity.WARNING, reason)
        return reason

    def arm(self) -> str:
        if self.modes.armed:
            return ""
        if FailsafeKind.ESTIMATOR in self.failsafes:
            # A filter that diverged while disarmed is started again; arming succeeds once
            # it has a valid estimate (the check below refuses until then).
            self.estimator.reset()
            self._nav = NavState.invalid()
            self.clear_failsafe(FailsafeKind.ESTIMATOR)
        return self._request(ModeId.HOLD)

    def disarm(self) -> str:
        return self._request(ModeId.STANDBY)

    def set_mode(self, mode: ModeId) -> str:
        return self._request(mode)

    def start_mission(self, first_waypoint: int = 0, last_waypoint: int | None = None) -> str:
        """MAV_CMD_MISSION_START: follow the mission heading for path waypoint
        ``first_waypoint`` (0 and 1: from the start) and end it on reaching
        ``last_waypoint`` (None: the last one)."""
        self._guidance = GuidanceState(segment=max(first_waypoint - 1, 0))
        self._last_waypoint = last_waypoint
        self.mission_started_usec = self.mission_completed_usec = None
        return self._request(ModeId.AUTO)

    def set_mission(self, path: WaypointPath | None) -> None:
        """Replace the mission (already validated by the mission server). Guidance restarts
        at the first segment; in AUTO an empty mission drops the vehicle to HOLD."""
        self.mission = path
        self._guidance = GuidanceState()
        self._last_waypoint = None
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

    @property
    def failsafe_reason(self) -> str:
        """The active failsafes' reasons, "" when none."""
        return "; ".join(self.failsafes.values())

    def raise_failsafe(
        self, reason: str, kind: FailsafeKind = FailsafeKind.SENSOR, hold: bool = False
    ) -> None:
        """Make ``kind`` active with ``reason``: FAILSAFE (servos neutral), or HOLD when
        ``hold``. Announced once per kind; a new reason for an active kind only replaces
        the text."""
        if kind in self.failsafes:
            self.failsafes[kind] = reason
            return
        self.failsafes[kind] = reason
        self.failsafe_count += 1
        if len(self.failsafe_log) < FAILSAFE_LOG_LEN:
            self.failsafe_log.append(FailsafeEvent(self._last_time_usec or 0, kind, reason))
        self.say(Severity.CRITICAL, f"failsafe: {reason}")
        if hold:
            self.modes.hold()
        else:
            self.modes.failsafe()

    def clear_failsafe(self, kind: FailsafeKind | None = None) -> None:
        """Clear one failsafe kind (every kind when None). The mode stays where the
        failsafe put it: the operator recovers (FAILSAFE → HOLD, HOLD → AUTO)."""
        kinds = list(self.failsafes) if kind is None else [kind]
        for k in kinds:
            reason = self.failsafes.pop(k, None)
            if reason is not None:
                self.say(Severity.NOTICE, f"failsafe cleared: {reason}")

    # -- reports from the process (it owns the wall clock) -------------------------------
    def on_sensor_lost(self, silent_s: float) -> None:
        """No sensor frame for ``silent_s`` of wall clock. The estimator is reset — it has
        nothing to go on, and would only diverge on repeated frames — and ticks run on
        without it until frames return."""
        self._resume_allowed = self.modes.id == ModeId.AUTO and self.config.failsafe.sensor_resume
        self._resume_pending = False
        self.estimator.reset()
        self.failsafes.pop(FailsafeKind.ESTIMATOR, None)  # its cause is the stream
        self.raise_failsafe(f"sensor stream lost ({silent_s:.1f} s silent)", FailsafeKind.SENSOR)

    def on_sensor_back(self) -> None:
        if FailsafeKind.SENSOR not in self.failsafes:
            return
        self.clear_failsafe(FailsafeKind.SENSOR)
        if self._resume_allowed:
            self._resume_pending = True  # once the estimate is valid again (tick)
        elif self.modes.id == ModeId.FAILSAFE:
            self.say(Severity.WARNING, "sensor stream back: mission not resumed")
        self._resume_allowed = False

    def on_sensor_reset(self) -> None:
        """The sensor clock jumped back: the plant restarted and the world with it. The
        estimate is thrown away; the vehicle stops (FAILSAFE) and never resumes by itself."""
        self.clock_resets += 1
        self._last_time_usec = None
        self._resume_pending = self._resume_allowed = False
        self.estimator.reset()
        self.failsafes.pop(FailsafeKind.ESTIMATOR, None)
        self.say(Severity.WARNING, "sensor clock went backwards: plant reset")
        self.raise_failsafe("plant restarted (sensor clock reset)", FailsafeKind.RESET)

    def on_gcs_lost(self, silent_s: float) -> None:
        text = f"GCS lost ({silent_s:.1f} s without heartbeat)"
        action = self.config.failsafe.gcs_action
        if action is GcsAction.CONTINUE:
            self.say(Severity.WARNING, f"{text}: continuing (FS_GCS_ACT 0)")
        else:
            self.raise_failsafe(text, FailsafeKind.GCS, hold=action is GcsAction.HOLD)

    def on_gcs_back(self) -> None:
        if FailsafeKind.GCS in self.failsafes:
            self.clear_failsafe(FailsafeKind.GCS)
        else:
            self.say(Severity.INFO, "GCS back")

    def say(self, severity: Severity, text: str) -> None:
        self.statustext.append((severity, text))

    def on_mode_enter(self, mode: ModeId) -> None:
        self._circling = 0.0
        self._programme.restart()  # SYSID flies its programme from the beginning
        if mode == ModeId.AUTO:
            # a learned look-ahead decides first on the second tick, on the first's report
            self._policy_command, self._policy_countdown = LookaheadCommand(), 1
            self._policy_guidance = None
        self._clearing = None
        if mode == ModeId.DEPTH_HOLD:
            self.depth.start(self._nav, self.config.depth)
        else:
            self.depth.stop()
        if mode == ModeId.AUTO and self._guidance.finished:
            self._guidance = GuidanceState()
        if mode == ModeId.STANDBY:
            self._resume_pending = self._resume_allowed = False
            self.failsafes.pop(FailsafeKind.FENCE, None)  # checked only while armed
            if FailsafeKind.ESTIMATOR in self.failsafes:
                # Disarming is the recovery from a diverged filter: start it again.
                self.estimator.reset()
                self.clear_failsafe(FailsafeKind.ESTIMATOR)
        self.say(Severity.INFO, f"mode {mode.name}")

    # -- the tick -------------------------------------------------------------------------
    def _dt(self, time_usec: int) -> float:
        last, self._last_time_usec = self._last_time_usec, time_usec
        if last is None:
            return 0.0
        if time_usec < last:
            self.on_sensor_reset()
            self._last_time_usec = time_usec
            return 0.0
        return min((time_usec - last) * 1e-6, MAX_TICK_DT_S)

    def tick(self, frame: SensorFrame) -> ServoFrame:
        """One control step for ``frame``, on its clock: the step integrates the time since
        the last frame ticked (none for the same frame again, a stale real-time tick) — the
        time that passed on the vehicle, whenever the tick runs.

        The stages, in order, each a method below: estimation → the failsafes decided before
        steering → the mode's behaviour → steering (guidance and mapping, eq. 7–12, 14–15) →
        gait (CPG eq. 13 and servo mapping) → the fence, which needs the course just steered.
        """
        cfg = self.config
        dt = self._dt(frame.time_usec)
        nav = self._estimate(frame, dt)
        self._failsafe_checks(nav, cfg)
        behaviour = self._behaviour(nav)
        steering = self._steer(behaviour, nav, frame.time_usec, dt, cfg)
        angles, pwm = self._gait(behaviour, steering.command, dt, cfg)
        self._fence_check(nav, cfg, steering)
        self.last = TickReport(
            time_usec=frame.time_usec,
            mode=self.modes.id,
            nav=nav,
            guidance=steering.guidance,
            heading_error_rad=steering.heading_error_rad,
            joint_angles_rad=angles,
            pwm_us=pwm,
            on_course=steering.on_course,
            depth=self.depth.report(),
        )
        return ServoFrame(time_usec=frame.time_usec, pwm_us=pwm)

    def _estimate(self, frame: SensorFrame, dt: float) -> NavState:
        """Stage 1 — estimation: the estimator's update on ``frame``; while the sensor
        failsafe is active the frame is stale and nothing is estimated on it."""
        if FailsafeKind.SENSOR in self.failsafes:
            nav = NavState.invalid(frame.time_usec)
        else:
            nav = self.estimator.update(frame, dt)
            self.depth.estimate(frame, dt, self.config.depth)
        self._nav = nav
        self._beat_mean = beat_mean_step(
            self._beat_mean, nav, dt, self.config.steering.course_tau_s
        )
        return nav

    def _behaviour(self, nav: NavState) -> Behaviour:
        """What the mode asks of this tick, given what there is to steer on."""
        behaviour = self.modes.mode.update(self.status())
        if behaviour is Behaviour.FOLLOW and not (nav.valid and self.mission is not None):
            behaviour = Behaviour.GLIDE  # nothing to steer on this tick
        if behaviour is Behaviour.GLIDE and nav.valid and self._circling:
            behaviour = Behaviour.CIRCLE  # a glide would reach the fence: circle away from it
        return behaviour

    def _steer(
        self, behaviour: Behaviour, nav: NavState, time_usec: int, dt: float, cfg: ControllerConfig
    ) -> Steering:
        """Stages 2–3 — guidance and mapping: FOLLOW runs LOS/ALOS on the mission and maps
        the heading error to the CPG's targets (eq. 14–15); CIRCLE maps a right-angle error
        to the side ``_circling`` says; anything else stills the body (zero targets)."""
        if behaviour is Behaviour.FOLLOW:
            return self._follow(nav, time_usec, dt, cfg)
        if behaviour is Behaviour.SCRIPT:  # SYSID: the programme's targets, HOLD at its end
            return self._programme.steer(time_usec, nav.psi_rad, cfg, self.say, self._request)
        if behaviour is Behaviour.HEADING:
            return self._hold_heading(nav, cfg, self._still)
        if behaviour is Behaviour.CIRCLE:
            heading_error = circle_heading_error(
                nav.x_m, nav.y_m, nav.psi_rad, self._circling, cfg.fence
            )
            # at full amplitude: the body turns only while it swims, and eq. 15 at a right
            # angle would leave it 8 % of its stroke (b = 0.7), too little to come round
            command = cpg.CpgCommand(*cpg_targets(heading_error, cfg.mapping, 0.0))
            return Steering(None, heading_error, command)
        return Steering(None, math.nan, cpg.CpgCommand(self._still, self._still))

    def _follow(self, nav: NavState, time_usec: int, dt: float, cfg: ControllerConfig) -> Steering:
        """Guidance along the mission (eq. 7–12) and the mapping of its heading error; the
        mission's start and end are recorded, and its end asks for HOLD."""
        assert self.mission is not None
        if self.mission_started_usec is None:
            self.mission_started_usec = time_usec
        command = self._lookahead_command
        if command is None and cfg.lookahead_mode is LookaheadMode.LEARNED:
            command = self._learned_lookahead(cfg)
        if command is None:
            self._guidance, guidance = los_step(
                self.mission, self._guidance, nav.x_m, nav.y_m, dt, cfg.guidance
            )
        else:
            self._guidance, guidance = los_step(
                self.mission, self._guidance, nav.x_m, nav.y_m, dt,
                self._guidance_for(cfg.guidance, command.lookahead_m), command.scale,
            )  # fmt: skip
        self._policy_guidance = guidance
        last = self._last_waypoint
        if last is not None and last in guidance.reached:  # MISSION_START's last item
            upto = guidance.reached.index(last) + 1
            guidance = replace(guidance, reached=guidance.reached[:upto], finished=True)
            self._guidance = replace(self._guidance, finished=True)
            self._last_waypoint = None
        self.reached.extend(guidance.reached)
        steered = guidance
        if self._clearing is not None:  # the fence steers clear of a wall (_fence_check)
            course = clear_course(guidance.course_rad, self._clearing)
            steered = replace(guidance, course_rad=course)
        self._steering, errors = steer_step(
            self._steering, steered, self.mission, nav, dt, cfg.steering
        )
        gait = self._gait_command
        residual = self._mapping_residual
        if gait is None and residual is not None:
            gait = cpg.CpgCommand(
                *residual_targets(
                    errors.heading_error_rad, cfg.mapping, errors.amplitude_error_rad, residual
                )
            )
        elif gait is None:
            gait = cpg.CpgCommand(
                *cpg_targets(errors.heading_error_rad, cfg.mapping, errors.amplitude_error_rad)
            )
        if guidance.finished:
            self.mission_completed_usec = time_usec
            self.say(Severity.INFO, "mission complete")
            self._request(ModeId.HOLD)
        return Steering(steered, errors.heading_error_rad, gait, errors.on_course, guidance)

    def _learned_lookahead(self, cfg: ControllerConfig) -> LookaheadCommand:
        """Stage 2a (``LOS_DELTA_MODE`` = 2) — the policy decides every decision period, on
        the observation of the last tick (``firmware_py.learned.observation``: what the
        learning environment shows it after a step), and its look-ahead holds in between."""
        policy, mission = self.policy, self.mission
        assert policy is not None, "the store refuses the learned mode without a policy"
        assert mission is not None, "only while following a mission"
        if self._policy_countdown == 0 and self.last is not None:
            obs = lookahead_observation(
                self.last.nav, self.last.heading_error_rad, self._policy_guidance,
                mission, cfg.body_length_m,
            )  # fmt: skip
            base_L, scale = policy.lookahead(float(policy.act(obs)[0]))
            self._policy_command = LookaheadCommand(scale, base_L * cfg.body_length_m)
            self._policy_countdown = max(1, round(policy.decision_period_s * cfg.loop_hz))
        self._policy_countdown = max(self._policy_countdown - 1, 0)
        return self._policy_command

    def _guidance_for(self, guidance: GuidanceConfig, lookahead_m: float | None) -> GuidanceConfig:
        """``guidance`` with a fixed look-ahead of ``lookahead_m`` (None: as it is)."""
        if lookahead_m is None:
            return guidance
        cached = self._command_guidance
        if cached is None or cached[0] is not guidance or cached[1] != lookahead_m:
            made = replace(guidance, lookahead_m=lookahead_m, adaptive_lookahead=None)
            self._command_guidance = cached = (guidance, lookahead_m, made)
        return cached[2]

    def _gait(
        self, behaviour: Behaviour, command: cpg.CpgCommand, dt: float, cfg: ControllerConfig
    ) -> tuple[tuple[float, ...], tuple[int, ...]]:
        """Stages 4–5 — the CPG (eq. 13) towards ``command`` and the servo mapping: the joint
        angles commanded (every joint: the fins at trim) and the pulses. NEUTRAL restarts
        the CPG and sends every servo its trim."""
        if behaviour is Behaviour.NEUTRAL:
            self._cpg = cpg.CpgState.initial(cfg.cpg)
            self._servo = ServoState(self._neutral, self._servo.clamped, self._servo.faults)
            return self._neutral, neutral_pulses(cfg.servo)
        self._cpg = cpg.step(self._cpg, command, dt, self._programme.cpg or cfg.cpg)
        if self._gait_first:
            angles = self._cpg.angles_rad() + self._fin_angles(self._at_trim, dt, cfg)
        else:
            placed = list(self._neutral)
            for j, angle in zip(self.frame.gait_joints, self._cpg.angles_rad(), strict=True):
                placed[j] = angle
            angles = tuple(placed)
        self._servo, pwm = servo_step(self._servo, angles, dt, cfg.servo)
        return angles, pwm

    def _failsafe_checks(self, nav: NavState, cfg: ControllerConfig) -> None:
        """The failsafes the tick decides before it steers: estimator health, the end of a
        plant reset, and the resumption of a mission the sensor failsafe stopped."""
        if isinstance(self.estimator, EkfEstimator) and self.estimator.divergence:
            self.raise_failsafe(f"estimator: {self.estimator.divergence}", FailsafeKind.ESTIMATOR)
        self._depth_checks(cfg)
        if not nav.valid:
            return
        if FailsafeKind.RESET in self.failsafes:
            self.clear_failsafe(FailsafeKind.RESET)
        if self._resume_pending:
            self._resume_pending = False
            if self._request(ModeId.HOLD) == "" and self._request(ModeId.AUTO) == "":
                self.say(Severity.NOTICE, "sensor stream back: mission resumed")

    def _fence_check(self, nav: NavState, cfg: ControllerConfig, steering: Steering) -> None:
        """The fence, after guidance has said where it steers (``steering.course_rad``, NaN
        when not following). A breach in AUTO on a mission whose path ahead stays inside
        the fence steers clear of the edge from the next tick on and the mission goes on
        (``failsafe.path_inside``, ``clear_course``), until guidance's own course has a
        margin of room again; any other breach, or one whose nose would reach the edge within
        FENCE_PREDICT (carried by a current faster than it swims), stops the mission (HOLD):
        HOLD circles away from the edge from the next tick on; cleared once none is ahead."""
        if not (self.modes.armed and nav.valid):
            return
        # where the vehicle is going over a tail beat, not the head's sway within one
        mean = self._beat_mean
        breach = fence_breach(
            nav.x_m, nav.y_m, nav.psi_rad, mean.vn_mps, mean.ve_mps, cfg.fence, steering.course_rad
        )
        if breach is not None and not self._circling:
            if breach.distance_m >= 0.0 and self._can_clear(steering, cfg):
                if self._clearing is None:
                    self.fence_clearances += 1
                    self.say(Severity.WARNING, f"fence: steering clear, {breach.describe()}")
                self._clearing = breach.edge
                return
            self.raise_failsafe(f"fence: {breach.describe()}", FailsafeKind.FENCE, hold=True)
            if self.modes.id == ModeId.HOLD:  # (FAILSAFE stays neutral)
                self._circling = turn_away_sign(nav.psi_rad, breach.edge)
        elif breach is None and FailsafeKind.FENCE in self.failsafes:
            self.clear_failsafe(FailsafeKind.FENCE)  # AUTO may be requested again
        elif breach is None and self._clearing is not None:
            own = steering.mission_guidance
            room = fence_room(
                nav.x_m, nav.y_m, nav.psi_rad, mean.vn_mps, mean.ve_mps, cfg.fence,
                own.course_rad if own is not None else math.nan,
            )  # fmt: skip
            if room is None or room.room_m >= cfg.fence.margin_m:
                self._clearing = None
                self.say(Severity.INFO, "fence: clear, back on the mission's course")

    def _can_clear(self, steering: Steering, cfg: ControllerConfig) -> bool:
        """May the fence steer clear rather than stop: following a mission whose path ahead
        (to the active segment's end, and at least the look-ahead on) is inside the fence."""
        own = steering.mission_guidance
        if self.modes.id != ModeId.AUTO or own is None or self.mission is None:
            return False
        return path_inside(
            self.mission, own.segment, own.along_track_m, cfg.guidance.lookahead_m, cfg.fence
        )

    @property
    def guidance_state(self) -> GuidanceState:
        return self._guidance

    @property
    def servo_clamps(self) -> tuple[int, ...]:
        return tuple(int(c) for c in self._servo.clamped)
