"""What the control tick tells the ground station about: the severity of its messages
(STATUSTEXT) and the kinds of failsafe it keeps (controller.py re-exports both)."""

from __future__ import annotations

from enum import IntEnum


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
