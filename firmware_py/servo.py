"""Servo output: joint angle → pulse width for the 9 channels.

Per channel, as ArduPilot's SERVOn_* parameters: a minimum, trim and maximum pulse [µs], a
reversal flag and a slew-rate limit [deg/s]. The pulse is

    pwm = trim + s·k·θ,   s = −1 if reversed else +1,   k = µs per degree (nominal 10)

The minimum and maximum pulses are the channel's mechanical limits: an angle beyond them is
clamped to the limit and counted, never passed on. A non-finite angle holds the previous
command and is counted as a fault.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from firmware_py.joints import N_JOINTS

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class ServoChannel:
    min_us: int = 800  # [µs] lower mechanical limit
    trim_us: int = 1500  # [µs] pulse at 0°
    max_us: int = 2200  # [µs] upper mechanical limit
    reversed: bool = False
    slew_dps: float = 0.0  # [deg/s] largest change of the command; 0 = unlimited

    def __post_init__(self) -> None:
        if not self.min_us < self.trim_us < self.max_us:
            raise ValueError(
                f"servo needs min < trim < max, got {self.min_us}, {self.trim_us}, {self.max_us}"
            )
        if not (math.isfinite(self.slew_dps) and self.slew_dps >= 0.0):
            raise ValueError(f"slew rate must be ≥ 0, got {self.slew_dps}")


@dataclass(frozen=True)
class ServoConfig:
    channels: tuple[ServoChannel, ...] = (ServoChannel(),) * N_JOINTS
    us_per_deg: float = 10.0  # [µs/deg], the nominal servo of docs/interface.md
    # Derived once here so that the tick does no per-channel Python work:
    lo_rad: FloatArray = field(init=False, repr=False)  # lowest angle the pulses allow [rad]
    hi_rad: FloatArray = field(init=False, repr=False)  # highest angle [rad]
    slew_radps: FloatArray = field(init=False, repr=False)  # [rad/s], 0 = unlimited
    us_per_rad: FloatArray = field(init=False, repr=False)  # signed by reversal [µs/rad]
    trim_us: FloatArray = field(init=False, repr=False)
    min_us: FloatArray = field(init=False, repr=False)
    max_us: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if len(self.channels) != N_JOINTS:
            raise ValueError(f"servo output needs {N_JOINTS} channels")
        if not (math.isfinite(self.us_per_deg) and self.us_per_deg > 0.0):
            raise ValueError(f"µs per degree must be positive, got {self.us_per_deg}")
        chans = self.channels
        sign = np.array([-1.0 if ch.reversed else 1.0 for ch in chans])
        us_per_rad = sign * math.degrees(1.0) * self.us_per_deg
        trim = np.array([ch.trim_us for ch in chans], dtype=np.float64)
        pmin = np.array([ch.min_us for ch in chans], dtype=np.float64)
        pmax = np.array([ch.max_us for ch in chans], dtype=np.float64)
        ends = np.stack(((pmin - trim) / us_per_rad, (pmax - trim) / us_per_rad))
        derived = {
            "lo_rad": ends.min(axis=0),
            "hi_rad": ends.max(axis=0),
            "slew_radps": np.radians([ch.slew_dps for ch in chans]),
            "us_per_rad": us_per_rad,
            "trim_us": trim,
            "min_us": pmin,
            "max_us": pmax,
        }
        for name, array in derived.items():
            array.setflags(write=False)
            object.__setattr__(self, name, array)


@dataclass(frozen=True)
class ServoState:
    angle_cmd_rad: FloatArray  # last commanded angle per channel after limits [rad], (9,)
    clamped: IntArray  # per channel: commands clamped to a mechanical limit [count]
    faults: IntArray  # per channel: non-finite commands held [count]

    @staticmethod
    def initial() -> ServoState:
        return ServoState(
            np.zeros(N_JOINTS), np.zeros(N_JOINTS, np.int64), np.zeros(N_JOINTS, np.int64)
        )


def servo_step(
    state: ServoState, angles_rad: FloatArray, dt_s: float, cfg: ServoConfig
) -> tuple[ServoState, tuple[int, ...]]:
    """Map 9 joint angles [rad] to 9 pulses [µs] through limits and slew over ``dt_s`` [s]."""
    if angles_rad.shape != (N_JOINTS,):
        raise ValueError(f"servo output needs {N_JOINTS} angles, got shape {angles_rad.shape}")
    finite = np.isfinite(angles_rad)
    target = np.where(finite, angles_rad, state.angle_cmd_rad)
    clamped_now = finite & ((target < cfg.lo_rad) | (target > cfg.hi_rad))
    target = np.clip(target, cfg.lo_rad, cfg.hi_rad)
    step_max = cfg.slew_radps * dt_s
    delta = np.clip(target - state.angle_cmd_rad, -step_max, step_max)
    command = np.where(cfg.slew_radps > 0.0, state.angle_cmd_rad + delta, target)
    raw = np.clip(np.rint(cfg.trim_us + cfg.us_per_rad * command), cfg.min_us, cfg.max_us)
    pulses = tuple(int(p) for p in raw)
    new_state = ServoState(
        angle_cmd_rad=command,
        clamped=state.clamped + clamped_now,
        faults=state.faults + ~finite,
    )
    return new_state, pulses


def neutral_pulses(cfg: ServoConfig) -> tuple[int, ...]:
    """Trim pulse of every channel: the joints centred (standby and failsafe output)."""
    return tuple(ch.trim_us for ch in cfg.channels)
