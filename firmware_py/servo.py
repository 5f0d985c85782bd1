"""Servo output: joint angle → pulse width, one channel per joint (the dolphin's 9).

Per channel, as ArduPilot's SERVOn_* parameters: a minimum, trim and maximum pulse [µs], a
reversal flag and a slew-rate limit [deg/s]. The pulse is

    pwm = trim + s·k·θ,   s = −1 if reversed else +1,   k = µs per degree (nominal 10)

The minimum and maximum pulses are the channel's mechanical limits: an angle beyond them is
clamped to the limit and counted, never passed on. A non-finite angle holds the previous
command and is counted as a fault.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

DOLPHIN_JOINTS = 9  # the paper's J1–J9 on channels 1–9

Channels = tuple[float, ...]  # one value per joint's channel, in joint order
Counts = tuple[int, ...]  # one count per joint's channel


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
    channels: tuple[ServoChannel, ...] = (ServoChannel(),) * DOLPHIN_JOINTS
    us_per_deg: float = 10.0  # [µs/deg], the nominal servo of docs/interface.md
    # Derived once here, one value per channel, so that the tick does no per-channel lookup:
    lo_rad: Channels = field(init=False, repr=False)  # lowest angle the pulses allow [rad]
    hi_rad: Channels = field(init=False, repr=False)  # highest angle [rad]
    slew_radps: Channels = field(init=False, repr=False)  # [rad/s], 0 = unlimited
    us_per_rad: Channels = field(init=False, repr=False)  # signed by reversal [µs/rad]

    def __post_init__(self) -> None:
        if not self.channels:
            raise ValueError("servo output needs at least one channel")
        if not (math.isfinite(self.us_per_deg) and self.us_per_deg > 0.0):
            raise ValueError(f"µs per degree must be positive, got {self.us_per_deg}")
        us_per_rad = tuple(
            (-1.0 if ch.reversed else 1.0) * math.degrees(1.0) * self.us_per_deg
            for ch in self.channels
        )
        ends = [
            ((ch.min_us - ch.trim_us) / k, (ch.max_us - ch.trim_us) / k)
            for ch, k in zip(self.channels, us_per_rad, strict=True)
        ]
        derived = {
            "lo_rad": tuple(min(e) for e in ends),
            "hi_rad": tuple(max(e) for e in ends),
            "slew_radps": tuple(math.radians(ch.slew_dps) for ch in self.channels),
            "us_per_rad": us_per_rad,
        }
        for name, values in derived.items():
            object.__setattr__(self, name, values)


@dataclass(frozen=True)
class ServoState:
    angle_cmd_rad: Channels  # last commanded angle per channel after limits [rad]
    clamped: Counts  # per channel: commands clamped to a mechanical limit [count]
    faults: Counts  # per channel: non-finite commands held [count]

    @staticmethod
    def initial(n_joints: int = DOLPHIN_JOINTS) -> ServoState:
        return ServoState((0.0,) * n_joints, (0,) * n_joints, (0,) * n_joints)


def servo_step(
    state: ServoState, angles_rad: Sequence[float], dt_s: float, cfg: ServoConfig
) -> tuple[ServoState, tuple[int, ...]]:
    """Map one angle [rad] per joint to its channel's pulse [µs] through limits and slew over
    ``dt_s`` [s].

    Channel by channel in scalar maths (nine values for the dolphin: a numpy operation would
    cost more in dispatch than its arithmetic); clamps are ``min(max(x, lo), hi)``,
    ``np.clip``'s own definition, and the pulse is rounded half to even as ``np.rint`` does.
    """
    n = len(cfg.channels)
    if len(angles_rad) != n:
        raise ValueError(f"servo output needs {n} angles, got shape ({len(angles_rad)},)")
    commands, pulses, clamped, faults = [], [], list(state.clamped), list(state.faults)
    for i, (angle, ch) in enumerate(zip(angles_rad, cfg.channels, strict=True)):
        previous, lo, hi = state.angle_cmd_rad[i], cfg.lo_rad[i], cfg.hi_rad[i]
        if math.isfinite(angle):
            target = float(angle)
            clamped[i] += target < lo or target > hi
        else:
            target = previous  # held
            faults[i] += 1
        target = min(max(target, lo), hi)
        slew = cfg.slew_radps[i]
        if slew > 0.0:
            step_max = slew * dt_s
            target = previous + min(max(target - previous, -step_max), step_max)
        commands.append(target)
        pulse = round(ch.trim_us + cfg.us_per_rad[i] * target)
        pulses.append(min(max(pulse, ch.min_us), ch.max_us))
    return ServoState(tuple(commands), tuple(clamped), tuple(faults)), tuple(pulses)


def neutral_pulses(cfg: ServoConfig) -> tuple[int, ...]:
    """Trim pulse of every channel: the joints centred (standby and failsafe output)."""
    return tuple(ch.trim_us for ch in cfg.channels)
