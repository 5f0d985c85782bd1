"""Messages between the firmware's stages: one message, one frozen dataclass.

Ground truth fed back (``--feedback truth``) and the estimator's output share ``NavState``.
Times are the simulation / sensor clock in µs, as HIL_SENSOR.time_usec.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PositionFix:
    time_usec: int  # when the fix was taken [µs]
    x_m: float  # north [m], NED about the home position
    y_m: float  # east [m]
    vn_mps: float = math.nan  # north velocity over ground [m/s]; NaN: the receiver gave none
    ve_mps: float = math.nan  # east velocity over ground [m/s]


@dataclass(frozen=True)
class SensorFrame:
    """One control period's sensor input (HIL_SENSOR, plus HIL_GPS when a fix arrived)."""

    time_usec: int  # sensor clock [µs]; the firmware's clock in lockstep
    gyro_z_radps: float  # yaw rate about body z [rad/s], positive turning to starboard
    heading_rad: float  # compass heading ψ [rad] from north, clockwise; NaN if invalid
    fix: PositionFix | None = None  # a position fix that arrived with this frame
    # the external pressure sensor's new reading [hPa] (HIL_SENSOR abs_pressure with its
    # bit set); NaN when this frame carries none
    pressure_hpa: float = math.nan
    pressure_temp_c: float = math.nan  # its temperature [°C] (HIL_SENSOR temperature)
    # roll φ and pitch θ [rad] from the accelerometer (the gravity vector); NaN: none
    roll_rad: float = math.nan
    pitch_rad: float = math.nan


@dataclass(frozen=True)
class NavState:
    time_usec: int  # [µs]
    x_m: float  # north [m]
    y_m: float  # east [m]
    psi_rad: float  # heading [rad], (−π, π]
    r_radps: float  # yaw rate [rad/s]
    valid: bool  # position and heading are usable
    vn_mps: float = math.nan  # north velocity [m/s], NaN when the estimator has none
    ve_mps: float = math.nan  # east velocity [m/s]

    @staticmethod
    def invalid(time_usec: int = 0) -> NavState:
        return NavState(time_usec, math.nan, math.nan, math.nan, math.nan, False)


@dataclass(frozen=True)
class ServoFrame:
    """The answer to one SensorFrame (SERVO_OUTPUT_RAW)."""

    time_usec: int  # time_usec of the SensorFrame this answers [µs]
    pwm_us: tuple[int, ...]  # one pulse per joint, on its channel [µs] (the dolphin's 1–9)

    def __post_init__(self) -> None:
        if not 1 <= len(self.pwm_us) <= 16:
            raise ValueError(f"a servo frame has 1–16 channels, got {len(self.pwm_us)}")
