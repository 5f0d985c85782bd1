"""Telemetry stream intervals, set by MAV_CMD_SET_MESSAGE_INTERVAL and read by telemetry.

Intervals are in µs as in MAVLink: a positive value is the period, −1 means disabled. A GCS
asking for 0 gets the default back. ``due(msg_id, now_s)`` is the telemetry task's clock:
True when the message should be sent now (and records that it was).
"""

from __future__ import annotations

import math

from firmware_py.comms.codec import mavlink

DISABLED = -1
MIN_INTERVAL_US = 1_000  # 1 kHz; the loop runs at 50 Hz, so this only bounds nonsense
MAX_INTERVAL_US = 3_600_000_000  # an hour

DEFAULT_INTERVALS_US: dict[int, int] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1_000_000,  # 1 Hz, as every GCS expects
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1_000_000,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 100_000,  # 10 Hz
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 200_000,  # 5 Hz, the GPS rate
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 200_000,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 200_000,  # depth as ArduSub reports it (negative alt)
    mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2: 1_000_000,  # the external pressure sensor
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 200_000,
    mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: 200_000,  # guidance state
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 1_000_000,
    mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS: 1_000_000,  # EKF health (when it is selected)
    mavlink.MAVLINK_MSG_ID_CURRENT_MODE: 2_000_000,  # 0.5 Hz, the spec's rate (and on change)
}
# Streams a GCS may not switch off: the GCS would lose the vehicle.
MANDATORY = frozenset({mavlink.MAVLINK_MSG_ID_HEARTBEAT})


class StreamRates:
    """Per-message interval table with the defaults above."""

    def __init__(self, defaults: dict[int, int] | None = None) -> None:
        self._defaults = dict(DEFAULT_INTERVALS_US if defaults is None else defaults)
        self._intervals = dict(self._defaults)
        self._last_sent_s: dict[int, float] = {}
        self.version = 0  # bumped on every change

    def __contains__(self, msg_id: object) -> bool:
        return msg_id in self._intervals

    def message_ids(self) -> tuple[int, ...]:
        return tuple(self._intervals)

    def interval_us(self, msg_id: int) -> int | None:
        """The interval [µs], −1 when disabled, None for a message that is not streamed."""
        return self._intervals.get(msg_id)

    def interval_s(self, msg_id: int) -> float | None:
        """The period [s]; None when disabled or not streamed."""
        interval = self._intervals.get(msg_id)
        return None if interval is None or interval <= 0 else interval * 1e-6

    def set(self, msg_id: int, interval_us: float) -> str:
        """MAV_CMD_SET_MESSAGE_INTERVAL semantics; "" on success, else the reason."""
        if msg_id not in self._intervals:
            return f"message {msg_id} is not a telemetry stream"
        if not math.isfinite(interval_us):
            return f"interval {interval_us} is not a number"
        if interval_us == 0:
            interval = self._defaults[msg_id]
        elif interval_us == DISABLED:
            if msg_id in MANDATORY:
                return f"message {msg_id} cannot be disabled"
            interval = DISABLED
        elif MIN_INTERVAL_US <= interval_us <= MAX_INTERVAL_US:
            interval = round(interval_us)
        else:
            return (
                f"interval {interval_us} µs outside {MIN_INTERVAL_US}…{MAX_INTERVAL_US} "
                "(or 0 = default, −1 = off)"
            )
        if self._intervals[msg_id] != interval:
            self._intervals[msg_id] = interval
            self.version += 1
        return ""

    def due(self, msg_id: int, now_s: float) -> bool:
        """True when ``msg_id`` should be sent at ``now_s``; marks it sent."""
        period = self.interval_s(msg_id)
        if period is None:
            return False
        last = self._last_sent_s.get(msg_id)
        if last is not None and now_s - last < period and now_s >= last:
            return False
        self._last_sent_s[msg_id] = now_s
        return True
