"""Telemetry to the ground station: the streams at their rates, and the events at once.

Streams (intervals from ``StreamRates``, settable by MAV_CMD_SET_MESSAGE_INTERVAL):
HEARTBEAT, SYS_STATUS, ATTITUDE, LOCAL_POSITION_NED and GLOBAL_POSITION_INT (the estimate,
never the truth), VFR_HUD, SCALED_PRESSURE2 (the external pressure sensor, as ArduSub sends
its Bar30's), SERVO_OUTPUT_RAW, MISSION_CURRENT, CURRENT_MODE (standard modes), and
NAMED_VALUE_FLOAT for the guidance state. Events: STATUSTEXT and MISSION_ITEM_REACHED,
drained from the controller's queues, and CURRENT_MODE whenever the mode changes.

NAMED_VALUE_FLOAT names (≤ 10 characters):

    XTE       cross-track error y_e [m], + starboard of the path
    CRS_D     desired course χ_d [deg]
    HDG_ERR   heading error χ_d − ψ [deg]
    BETA      ALOS sideslip estimate β̂ [deg]
    LOOP_P99  control-loop work time, 99th percentile [µs]
    OVERRUNS  control loops that took longer than their period [count]
    FRM_DROP  sensor frames missed or out of order [count]
    LONG_LOOP control periods longer than 1.2 × nominal [count]
    EKF_GREJ  GPS fixes the EKF's innovation gate rejected [count]
    EKF_HREJ  compass samples rejected [count]
    EKF_DR_S  seconds since the last fused fix (dead reckoning) [s]

Depth as ArduSub reports it: a negative altitude below the surface — GLOBAL_POSITION_INT's
``relative_alt`` = −depth [mm] and ``alt`` = home altitude − depth [mm], VFR_HUD's ``alt`` =
−depth [m] and ``climb`` = −w [m/s]; LOCAL_POSITION_NED's z = depth (NED, + down) and vz = w.
ATTITUDE carries the accelerometer's roll and pitch (0 before the first). Before the depth
filter has a reading, depth is reported as 0 (the surface), as it was before there was one.

ESTIMATOR_STATUS (when the EKF is the estimator): pos_horiz_ratio and mag_ratio are the
GPS and compass innovation test ratios (> 1: rejected), pos_horiz_accuracy the 1σ position
uncertainty [m]; flags say attitude, horizontal velocity and position are good, and
GPS_GLITCH while fixes are being rejected.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from firmware_py.comms.codec import MavMessage, Send, mavlink, statustext_messages
from firmware_py.comms.commands import heartbeat_message
from firmware_py.comms.gcs import GcsEndpoint
from firmware_py.comms.geo import Home, ned_to_global, to_e7
from firmware_py.comms.mission_server import mission_current_message, mission_item_reached_message
from firmware_py.comms.standard_modes import current_mode_message
from firmware_py.controller import Controller
from firmware_py.ekf import EkfEstimator
from firmware_py.hil import channel_pulses
from firmware_py.modes import ModeId
from firmware_py.tick_types import FailsafeKind

UINT16_MAX = 65535
# SYS_STATUS sensor bits this vehicle has: 3-D gyro, 3-D magnetometer, GPS
_SENSORS = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
    | mavlink.MAV_SYS_STATUS_SENSOR_GPS
)
# The pool fence (FENCE_*): present and enabled when FENCE_ENABLE is 1; its health bit is
# clear only while the fence failsafe is active. A health bit of 0 means "has an error", and
# MAVProxy's fence module announces "fence breach" when this one is clear, so it is set
# whenever no fence is breached, fence or not (ArduPilot does the same).
_FENCE = mavlink.MAV_SYS_STATUS_GEOFENCE


@dataclass(frozen=True)
class LoopFigures:
    """Loop and link health the telemetry reports (assembled by the vehicle)."""

    load_permille: int  # control work time / period, ×1000
    work_us_p99: float
    overruns: int
    long_loops: int
    frames_dropped: int
    sensors_healthy: bool


class Telemetry:
    def __init__(
        self,
        controller: Controller,
        endpoint: GcsEndpoint,
        send: Send,
        figures: Callable[[], LoopFigures],
    ) -> None:
        self.controller = controller
        self.endpoint = endpoint
        self.send = send
        self.figures = figures
        self._chunk = 0
        self._mode_sent: ModeId | None = None  # the mode of the last CURRENT_MODE event
        self._builders: dict[int, Callable[[int], list[MavMessage]]] = {
            mavlink.MAVLINK_MSG_ID_HEARTBEAT: self._heartbeat,
            mavlink.MAVLINK_MSG_ID_SYS_STATUS: self._sys_status,
            mavlink.MAVLINK_MSG_ID_ATTITUDE: self._attitude,
            mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: self._local_position,
            mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: self._global_position,
            mavlink.MAVLINK_MSG_ID_VFR_HUD: self._vfr_hud,
            mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2: self._scaled_pressure2,
            mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: self._servo_output,
            mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: self._mission_current,
            mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: self._named_values,
            mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS: self._estimator_status,
            mavlink.MAVLINK_MSG_ID_CURRENT_MODE: self._current_mode,
        }

    def run(self, now_s: float, boot_ms: int) -> None:
        """Send the events, then every stream that is due at ``now_s`` (the link's clock)."""
        self.events()
        rates = self.endpoint.rates
        for msg_id, build in self._builders.items():
            if rates.due(msg_id, now_s):
                for msg in build(boot_ms):
                    self.send(msg)

    def events(self) -> None:
        ctrl = self.controller
        while ctrl.statustext:
            severity, text = ctrl.statustext.popleft()
            self._chunk = (self._chunk + 1) % UINT16_MAX
            for msg in statustext_messages(int(severity), text, self._chunk):
                self.send(msg)
        if ctrl.modes.id != self._mode_sent:  # the spec: CURRENT_MODE on any mode change
            self._mode_sent = ctrl.modes.id
            self.send(*self._current_mode(0))
        plan = self.endpoint.mission.plan
        while ctrl.reached:
            waypoint = ctrl.reached.popleft()
            if plan is not None:
                self.send(mission_item_reached_message(plan, waypoint))

    def message(self, msg_id: int, boot_ms: int) -> list[MavMessage]:
        """The current value of one stream (MAV_CMD_REQUEST_MESSAGE uses this)."""
        build = self._builders.get(msg_id)
        return build(boot_ms) if build is not None else []

    # -- builders -------------------------------------------------------------------------
    def _heartbeat(self, boot_ms: int) -> list[MavMessage]:
        modes = self.controller.modes
        return [heartbeat_message(modes.id, modes.armed)]

    def _current_mode(self, boot_ms: int) -> list[MavMessage]:
        intended = self.endpoint.commands.intended_mode
        return [current_mode_message(self.controller.modes.id, intended)]

    def _sys_status(self, boot_ms: int) -> list[MavMessage]:
        f = self.figures()
        ctrl = self.controller
        fence = _FENCE if ctrl.config.fence.enabled else 0
        breached = FailsafeKind.FENCE in ctrl.failsafes
        health = (_SENSORS if f.sensors_healthy else 0) | (0 if breached else _FENCE)
        drop = min(f.frames_dropped, UINT16_MAX)
        return [
            mavlink.MAVLink_sys_status_message(
                _SENSORS | fence,
                _SENSORS | fence,
                health,
                min(f.load_permille, 1000),
                UINT16_MAX,
                -1,
                -1,
                0,
                drop,
                f.overruns % UINT16_MAX,
                f.long_loops % UINT16_MAX,
                0,
                0,
                0,
            )
        ]

    def _nav(self) -> tuple[float, float, float, float, float, float] | None:
        report = self.controller.last
        if report is None or not report.nav.valid:
            return None
        nav = report.nav
        vn = nav.vn_mps if math.isfinite(nav.vn_mps) else 0.0
        ve = nav.ve_mps if math.isfinite(nav.ve_mps) else 0.0
        return nav.x_m, nav.y_m, nav.psi_rad, nav.r_radps, vn, ve

    def _depth(self) -> tuple[float, float, float, float]:
        """Depth [m] and vertical speed [m/s] (+ down), roll and pitch [rad]: 0 where none."""
        report = self.controller.last
        depth = report.depth if report is not None else None
        if depth is None:
            return 0.0, 0.0, 0.0, 0.0

        def known(value: float) -> float:
            return value if math.isfinite(value) else 0.0

        d = depth.estimate
        return known(d.depth_m), known(d.w_mps), known(depth.roll_rad), known(depth.pitch_rad)

    def _attitude(self, boot_ms: int) -> list[MavMessage]:
        nav = self._nav()
        if nav is None:
            return []
        _, _, psi, r, _, _ = nav
        _, _, roll, pitch = self._depth()
        return [mavlink.MAVLink_attitude_message(boot_ms, roll, pitch, psi, 0.0, 0.0, r)]

    def _local_position(self, boot_ms: int) -> list[MavMessage]:
        nav = self._nav()
        if nav is None:
            return []
        x, y, _, _, vn, ve = nav
        z, w, _, _ = self._depth()
        return [mavlink.MAVLink_local_position_ned_message(boot_ms, x, y, z, vn, ve, w)]

    def _vfr_hud(self, boot_ms: int) -> list[MavMessage]:
        nav = self._nav()
        if nav is None:
            return []
        _, _, psi, _, vn, ve = nav
        depth, w, _, _ = self._depth()
        speed = math.hypot(vn, ve)
        hdg = round(math.degrees(psi)) % 360
        return [mavlink.MAVLink_vfr_hud_message(speed, speed, hdg, 0, -depth, -w)]

    def _scaled_pressure2(self, boot_ms: int) -> list[MavMessage]:
        """The external pressure sensor's last reading (ArduSub: SCALED_PRESSURE2 is the
        Bar30): press_abs [hPa], temperature [cdegC]; nothing before the first reading."""
        report = self.controller.last
        depth = report.depth if report is not None else None
        if depth is None or not math.isfinite(depth.pressure_hpa):
            return []
        temp = depth.temperature_c
        cdeg = round(temp * 100) if math.isfinite(temp) else 0
        return [mavlink.MAVLink_scaled_pressure2_message(boot_ms, depth.pressure_hpa, 0.0, cdeg, 0)]

    def _global_position(self, boot_ms: int) -> list[MavMessage]:
        nav = self._nav()
        if nav is None:
            return []
        x, y, psi, _, vn, ve = nav
        home = Home.from_params(self.controller.params.values())
        lat, lon = ned_to_global(home, x, y)
        hdg = round(math.degrees(psi) * 100) % 36000
        depth, w, _, _ = self._depth()
        return [
            mavlink.MAVLink_global_position_int_message(
                boot_ms,
                to_e7(lat),
                to_e7(lon),
                round((home.alt_m - depth) * 1000),
                -round(depth * 1000),
                round(vn * 100),
                round(ve * 100),
                round(w * 100),
                hdg,
            )
        ]

    def _servo_output(self, boot_ms: int) -> list[MavMessage]:
        report = self.controller.last
        if report is None:
            return []
        pwm = channel_pulses(report.pwm_us, self.controller.frame.channels)
        return [
            mavlink.MAVLink_servo_output_raw_message(
                report.time_usec % (1 << 32), 0, *pwm[:8], *pwm[8:]
            )
        ]

    def _mission_current(self, boot_ms: int) -> list[MavMessage]:
        ctrl = self.controller
        plan = self.endpoint.mission.plan
        report = ctrl.last
        auto = ctrl.modes.id == ModeId.AUTO
        target = None
        state = mavlink.MISSION_STATE_NOT_STARTED
        if report is not None and report.guidance is not None:
            target = report.guidance.segment + 1
            state = (
                mavlink.MISSION_STATE_COMPLETE
                if report.guidance.finished
                else mavlink.MISSION_STATE_ACTIVE
            )
        elif ctrl.guidance_state.finished:
            # Stay on the last item, as PX4 and ArduPilot do: MAVSDK takes MISSION_CURRENT's
            # seq as its progress (only the last reached seq is ignored), and seq 0 here would
            # turn a finished mission back into "at item 0 of n" (MAVProxy: "waypoint 0").
            target = ctrl.guidance_state.segment + 1
            state = mavlink.MISSION_STATE_COMPLETE
        elif ctrl.guidance_state.segment > 0:
            target, state = ctrl.guidance_state.segment + 1, mavlink.MISSION_STATE_PAUSED
        return [mission_current_message(plan, target, state, 1 if auto else 0)]

    def _named_values(self, boot_ms: int) -> list[MavMessage]:
        f = self.figures()
        values: list[tuple[str, float]] = [
            ("LOOP_P99", f.work_us_p99),
            ("OVERRUNS", float(f.overruns)),
            ("FRM_DROP", float(f.frames_dropped)),
            ("LONG_LOOP", float(f.long_loops)),
        ]
        report = self.controller.last
        if report is not None and report.guidance is not None:
            g = report.guidance
            values += [
                ("XTE", g.cross_track_m),
                ("CRS_D", math.degrees(g.course_rad)),
                ("HDG_ERR", math.degrees(report.heading_error_rad)),
                ("BETA", math.degrees(g.beta_hat_rad)),
            ]
        estimator = self.controller.estimator
        if isinstance(estimator, EkfEstimator):
            health = estimator.health
            values += [
                ("EKF_GREJ", float(health.gps.rejected)),
                ("EKF_HREJ", float(health.heading.rejected)),
                ("EKF_DR_S", health.since_fix_s),
            ]
        return [
            mavlink.MAVLink_named_value_float_message(boot_ms, name.encode(), value)
            for name, value in values
            if math.isfinite(value)
        ]

    def _estimator_status(self, boot_ms: int) -> list[MavMessage]:
        estimator = self.controller.estimator
        if not isinstance(estimator, EkfEstimator):
            return []
        health = estimator.health
        flags = 0
        if health.initialised and health.healthy:
            flags = (
                mavlink.ESTIMATOR_ATTITUDE
                | mavlink.ESTIMATOR_VELOCITY_HORIZ
                | mavlink.ESTIMATOR_POS_HORIZ_REL
                | mavlink.ESTIMATOR_POS_HORIZ_ABS
            )
        if health.gps.test_ratio > 1.0:
            flags |= mavlink.ESTIMATOR_GPS_GLITCH

        def finite(value: float) -> float:
            return value if math.isfinite(value) else 0.0

        return [
            mavlink.MAVLink_estimator_status_message(
                boot_ms * 1000,
                flags,
                0.0,
                finite(health.gps.test_ratio),
                0.0,
                finite(health.heading.test_ratio),
                0.0,
                0.0,
                finite(health.pos_sigma_m),
                0.0,
            )
        ]
