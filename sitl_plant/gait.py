"""Open-loop gait generator for maneuvering trials (the plant never imports the firmware).

    θ_i(t) = χ_i + R_i sin(2π f t − k_i Δφ),   i a gait joint, k_i its place in the gait (1, 2, …)

with the vehicle's gait from its file: its gait joints and full amplitudes R_i, frequency f
and phase lag Δφ; the steering joints take the offset χ (a "rudder" for the turning trials),
every other joint 0. The paper's dolphin (§III-C): f = 0.6 Hz, R_5, R_6, R_7 = 20°, 40°, 60°
(the pitch joints of the tail: the dolphin swims by oscillating in the vertical plane),
χ_1, χ_3, χ_4 = the yaw offset (30° for a turn). Angles map to pulses by the NOMINAL servo of
docs/interface.md (1500 µs + 10 µs/°, rounded to whole µs as SERVO_OUTPUT_RAW carries them).

Phase lag (the paper gives none): Δφ = π/2 per joint for the dolphin, chosen from the
fluke's kinematics, not from the resulting speed. The joint angles are relative, so the
fluke's pitch to the body is θ5 + θ6 + θ7; with the 20/40/60° amplitudes a small lag stacks
them (2π/8, the common CPG value, gives ±101° — the fluke becomes a paddle), while Δφ = π/2
gives ±57° and puts the fluke's pitch ~90° behind its heave (−91°, measured in
tests/plant/test_gait.py), the phase at which heaving-and-pitching foils make thrust
efficiently (feathering; Anderson et al. 1998, J. Fluid Mech. 360). docs/plant.md gives the
speed for other lags.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

import vehicles

NOMINAL_CENTRE_US = 1500.0  # docs/interface.md
NOMINAL_US_PER_DEG = 10.0  # docs/interface.md


@dataclass(frozen=True)
class Gait:
    """Open-loop gait parameters and the joints they drive (indices in the vehicle's joint
    order). Default: the paper's dolphin."""

    frequency_hz: float = 0.6  # paper Table I / §III-C
    # full amplitude of each gait joint [deg]; paper: R5..R7 = 20, 40, 60, J1–J4 still
    amplitude_deg: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 20.0, 40.0, 60.0)
    yaw_offset_deg: float = 0.0  # χ of every steering joint [deg]; paper uses 30 for the turn
    phase_lag_rad: float = math.pi / 2.0  # Δφ per joint [rad]; chosen, see module docstring
    gait_joints: tuple[int, ...] = (0, 1, 2, 3, 4, 5, 6)  # J1..J7
    steering_joints: tuple[int, ...] = (0, 2, 3)  # J1, J3, J4
    n_joints: int = 9

    def __post_init__(self) -> None:
        if len(self.amplitude_deg) != len(self.gait_joints):
            raise ValueError("one amplitude per gait joint")

    @classmethod
    def of(cls, vehicle: vehicles.Vehicle, **changes: Any) -> Gait:
        """The vehicle's own gait from its file (frequency, amplitudes, lag, roles)."""
        g = vehicle.gait
        gait = cls(
            frequency_hz=g.frequency_hz,
            amplitude_deg=g.amplitude_deg,
            phase_lag_rad=math.radians(g.phase_lag_deg),
            gait_joints=tuple(vehicle.joint_index(n) for n in g.joints),
            steering_joints=tuple(vehicle.joint_index(n) for n in vehicle.control.steering_joints),
            n_joints=vehicle.n_joints,
        )
        return replace(gait, **changes)

    def with_offset(self, yaw_offset_deg: float) -> Gait:
        """The same gait with another yaw offset."""
        return replace(self, yaw_offset_deg=yaw_offset_deg)

    def with_frequency(self, frequency_hz: float) -> Gait:
        return replace(self, frequency_hz=frequency_hz)


def gait_angles_rad(gait: Gait, t_s: float) -> np.ndarray:
    """Joint angles [rad] (n,) of the open-loop gait at time t_s [s]."""
    theta = np.zeros(gait.n_joints)
    phase = 2.0 * math.pi * gait.frequency_hz * t_s
    for k, (j, amp) in enumerate(zip(gait.gait_joints, gait.amplitude_deg, strict=True)):
        if amp != 0.0:  # a still joint stays exactly 0
            theta[j] = math.radians(amp) * math.sin(phase - (k + 1) * gait.phase_lag_rad)
    for j in gait.steering_joints:  # χ + R sin(…): the offset bends the beating joint
        theta[j] += math.radians(gait.yaw_offset_deg)
    return theta


def nominal_pwm_us(theta_rad: np.ndarray) -> np.ndarray:
    """Nominal servo: angle [rad] → pulse [µs], 1500 + 10 µs/°, rounded to whole µs."""
    pwm: np.ndarray = np.round(NOMINAL_CENTRE_US + NOMINAL_US_PER_DEG * np.degrees(theta_rad))
    return pwm


def gait_pwm_us(gait: Gait, t_s: float) -> np.ndarray:
    """Pulses (n,) [µs] of the open-loop gait at time t_s [s]."""
    return nominal_pwm_us(gait_angles_rad(gait, t_s))
