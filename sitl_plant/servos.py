"""Stage 1 — servos: PWM pulse width [µs] → commanded joint angle → joint angle.

Each channel has its OWN characteristic (the plant's, independent of the firmware's
calibration, docs/interface.md "Pulse widths"):

    θ_c = (pwm − centre_us) · deg_per_us · π/180          [rad]
    θ̇   = sat((θ_c − θ) / τ, ±ω_max)                     [rad/s]

a first-order lag with time constant τ whose rate saturates at ω_max. A pulse of 0 µs
(channel not driven) holds the servo where it is (θ̇ = 0). Pulses outside 600–2400 µs
are clamped to that range (the servo's mechanical ±90°). A non-finite pulse (NaN, ±inf)
cannot come over the wire (MAVLink servo outputs are uint16), so in-process it is a bug
in the caller and raises ValueError.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from sitl_plant.geometry import N_JOINTS

PWM_HOLD_US = 0.0  # "channel not driven": hold position (docs/interface.md)
PWM_MIN_US = 600.0  # shortest valid pulse [µs] (docs/interface.md: −90°)
PWM_MAX_US = 2400.0  # longest valid pulse [µs] (docs/interface.md: +90°)


@dataclass(frozen=True)
class ServoConfig:
    """The plant's servo characteristic, per channel 1..9 (index 0..8)."""

    centre_us: tuple[float, ...] = (1500.0,) * N_JOINTS  # pulse at 0° [µs]; interface.md
    deg_per_us: tuple[float, ...] = (0.1,) * N_JOINTS  # gain [°/µs]; interface.md (10 µs/°)
    # Time constant of the position loop [s]; chosen: a standard-size waterproof hobby servo
    # settles a small step in ~0.15 s (≈ 3 τ), i.e. a ~3 Hz corner. At the 0.6 Hz gait this
    # is a 0.98 amplitude ratio and an 11° phase lag.
    tau_s: float = 0.05
    # Slew limit [°/s]; chosen: the 0.15–0.20 s/60° no-load speed class of such servos
    # (0.18 s/60° ≈ 333 °/s). The paper gait's fastest joint (J7, 60° at 0.6 Hz) needs
    # 226 °/s, so the limit acts only on steps (offset changes), not on the steady gait.
    rate_limit_deg_s: float = 333.0

    def __post_init__(self) -> None:
        if len(self.centre_us) != N_JOINTS or len(self.deg_per_us) != N_JOINTS:
            raise ValueError(f"servo characteristic needs {N_JOINTS} channels")
        if not (self.tau_s > 0.0 and self.rate_limit_deg_s > 0.0):
            raise ValueError("servo tau_s and rate_limit_deg_s must be > 0")


class ServoCommand(NamedTuple):
    """Output of `pwm_to_command`: what the servos are asked to do this control period."""

    theta_c_rad: np.ndarray  # commanded joint angle (9,) [rad]; 0 where held
    held: np.ndarray  # (9,) bool: True where the pulse was 0 µs (hold position)
    drive: np.ndarray  # (9,) 1.0 where driven, 0.0 where held (multiplies θ̇)


def validate_pwm(pwm_us: np.ndarray) -> np.ndarray:
    """Check shape and finiteness; return a float64 copy (9,) [µs]."""
    pwm = np.asarray(pwm_us, dtype=np.float64)
    if pwm.shape != (N_JOINTS,):
        raise ValueError(f"pwm_us must have shape ({N_JOINTS},), got {pwm.shape}")
    if not np.all(np.isfinite(pwm)):
        raise ValueError(f"pwm_us must be finite (0 µs = hold), got {pwm.tolist()}")
    return pwm


def pwm_to_command(pwm_us: np.ndarray, cfg: ServoConfig) -> ServoCommand:
    """Map pulses [µs] to commanded angles [rad] by the plant's own characteristic.

    0 µs holds; other pulses are clamped to [600, 2400] µs before mapping.
    """
    pwm = validate_pwm(pwm_us)
    held = pwm == PWM_HOLD_US
    clamped = np.clip(pwm, PWM_MIN_US, PWM_MAX_US)
    centre = np.asarray(cfg.centre_us)
    gain = np.asarray(cfg.deg_per_us) * (math.pi / 180.0)
    theta_c = np.where(held, 0.0, (clamped - centre) * gain)
    return ServoCommand(theta_c, held, np.where(held, 0.0, 1.0))


def servo_rate(theta_rad: np.ndarray, cmd: ServoCommand, cfg: ServoConfig) -> np.ndarray:
    """Joint rates θ̇ [rad/s] (9,): rate-limited first-order lag; 0 on held channels."""
    w_max = cfg.rate_limit_deg_s * (math.pi / 180.0)
    # np.clip's own definition, minimum(maximum(x, lo), hi), without its dispatch overhead
    rate = np.minimum(np.maximum((cmd.theta_c_rad - theta_rad) * (1.0 / cfg.tau_s), -w_max), w_max)
    out: np.ndarray = rate * cmd.drive
    return out
