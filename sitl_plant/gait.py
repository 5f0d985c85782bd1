"""Open-loop gait generator for maneuvering trials (the plant never imports the firmware).

    θ_i(t) = χ_i + R_i sin(2π f t − i Δφ),   i = 1..7 (joint index),   θ_8 = θ_9 = 0

with the paper's defaults (§III-C): f = 0.6 Hz, R_5, R_6, R_7 = 20°, 40°, 60° (the pitch
joints of the tail: the dolphin swims by oscillating in the vertical plane), χ_1, χ_3,
χ_4 = the yaw offset (30° for a turn), everything else 0. Angles map to pulses by the
NOMINAL servo of docs/interface.md (1500 µs + 10 µs/°, rounded to whole µs as
SERVO_OUTPUT_RAW carries them).

Phase lag (the paper gives none): Δφ = π/2 per joint, chosen from the fluke's kinematics,
not from the resulting speed. The joint angles are relative, so the fluke's pitch to the
body is θ5 + θ6 + θ7; with the 20/40/60° amplitudes a small lag stacks them (2π/8, the
common CPG value, gives ±101° — the fluke becomes a paddle), while Δφ = π/2 gives ±57° and
puts the fluke's pitch ~90° behind its heave (−91°, measured in tests/plant/test_gait.py),
the phase at which heaving-and-pitching foils make thrust efficiently (feathering; Anderson
et al. 1998, J. Fluid Mech. 360). docs/plant.md gives the speed for other lags.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl_plant.geometry import N_JOINTS

NOMINAL_CENTRE_US = 1500.0  # docs/interface.md
NOMINAL_US_PER_DEG = 10.0  # docs/interface.md
YAW_OFFSET_JOINTS = (0, 2, 3)  # J1, J3, J4 (0-based)
FLUKE_JOINTS = (4, 5, 6)  # J5, J6, J7


@dataclass(frozen=True)
class Gait:
    """Open-loop gait parameters."""

    frequency_hz: float = 0.6  # paper Table I / §III-C
    fluke_amplitude_deg: tuple[float, float, float] = (20.0, 40.0, 60.0)  # R5..R7; paper
    yaw_offset_deg: float = 0.0  # χ1 = χ3 = χ4 [deg]; paper uses 30 for the turn
    phase_lag_rad: float = math.pi / 2.0  # Δφ per joint [rad]; chosen, see module docstring

    def with_offset(self, yaw_offset_deg: float) -> Gait:
        """The same gait with another yaw offset."""
        return Gait(self.frequency_hz, self.fluke_amplitude_deg, yaw_offset_deg, self.phase_lag_rad)


def gait_angles_rad(gait: Gait, t_s: float) -> np.ndarray:
    """Joint angles θ_1..θ_9 [rad] of the open-loop gait at time t_s [s]."""
    theta = np.zeros(N_JOINTS)
    phase = 2.0 * math.pi * gait.frequency_hz * t_s
    for j, amp in zip(FLUKE_JOINTS, gait.fluke_amplitude_deg, strict=True):
        theta[j] = math.radians(amp) * math.sin(phase - (j + 1) * gait.phase_lag_rad)
    for j in YAW_OFFSET_JOINTS:
        theta[j] = math.radians(gait.yaw_offset_deg)
    return theta


def nominal_pwm_us(theta_rad: np.ndarray) -> np.ndarray:
    """Nominal servo: angle [rad] → pulse [µs], 1500 + 10 µs/°, rounded to whole µs."""
    pwm: np.ndarray = np.round(NOMINAL_CENTRE_US + NOMINAL_US_PER_DEG * np.degrees(theta_rad))
    return pwm


def gait_pwm_us(gait: Gait, t_s: float) -> np.ndarray:
    """Pulses (9,) [µs] of the open-loop gait at time t_s [s]."""
    return nominal_pwm_us(gait_angles_rad(gait, t_s))
