"""Stage 1 — servos: PWM pulse width [µs] → commanded joint angle → joint motion.

Each channel has its OWN characteristic (the plant's, independent of the firmware's
calibration, docs/interface.md "Pulse widths"):

    θ_c = (pwm − centre_us) · deg_per_us · π/180                       [rad]
    θ̇_d = sat(ω_n/(2ζ) · (θ_c − θ), ±ω_max)                            [rad/s]
    θ̈   = 2 ζ ω_n (θ̇_d − θ̇)                                           [rad/s²]

a proportional position loop commanding a speed that saturates at ω_max, and the motor
following that speed with the lag 1/(2ζω_n) of its inertia: unsaturated, exactly the
second-order loop θ̈ = ω_n²(θ_c − θ) − 2ζω_n θ̇, critically damped. Second order because the
joints' rates θ̇ enter the body's momentum (recoil, reactive forces): with a first-order
lag they would jump at every new pulse, 50 times a second, and kick the body; here θ̇ is
continuous and θ̈ bounded. The saturation acts on the commanded speed, so the right-hand
side stays continuous and the integrator converges through it. A pulse of 0 µs (channel
not driven) lets the servo brake to a stop where it is (θ̈ = −2ζω_n θ̇). Pulses outside
600–2400 µs are clamped to that range (the servo's mechanical ±90°). A non-finite pulse
(NaN, ±inf) cannot come over the wire (MAVLink servo outputs are uint16), so in-process it
is a bug in the caller and raises ValueError.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from sitl_plant.compiled import jit, jit_inline
from sitl_plant.geometry import N_JOINTS

PWM_HOLD_US = 0.0  # "channel not driven": hold position (docs/interface.md)
PWM_MIN_US = 600.0  # shortest valid pulse [µs] (docs/interface.md: −90°)
PWM_MAX_US = 2400.0  # longest valid pulse [µs] (docs/interface.md: +90°)


@dataclass(frozen=True)
class ServoConfig:
    """The plant's servo characteristic, per channel 1..9 (index 0..8)."""

    centre_us: tuple[float, ...] = (1500.0,) * N_JOINTS  # pulse at 0° [µs]; interface.md
    deg_per_us: tuple[float, ...] = (0.1,) * N_JOINTS  # gain [°/µs]; interface.md (10 µs/°)
    # Natural frequency of the position loop [rad/s]; chosen: a standard-size waterproof
    # hobby servo settles a small step in ~0.15 s; critically damped, the 2 % settling time
    # is 5.83/ω_n, so ω_n = 38.9 rad/s (6.2 Hz; checked in tests/plant/test_servos.py). At
    # the 0.6 Hz gait: amplitude ratio 0.99, phase lag 11°; at 1.5 Hz 0.94 and 27°.
    natural_frequency_radps: float = 38.9
    damping_ratio: float = 1.0  # ζ [-]; chosen: critically damped (no overshoot)
    # Slew limit [°/s]; chosen: the 0.15–0.20 s/60° no-load speed class of such servos
    # (0.18 s/60° ≈ 333 °/s). The paper gait's fastest joint (J7, 60° at 0.6 Hz) needs
    # 226 °/s; above ~0.9 Hz J7's 60° amplitude saturates it.
    rate_limit_deg_s: float = 333.0

    def __post_init__(self) -> None:
        if len(self.centre_us) != N_JOINTS or len(self.deg_per_us) != N_JOINTS:
            raise ValueError(f"servo characteristic needs {N_JOINTS} channels")
        if not (
            self.natural_frequency_radps > 0.0
            and self.damping_ratio > 0.0
            and self.rate_limit_deg_s > 0.0
        ):
            raise ValueError("servo natural frequency, damping and rate limit must be > 0")


class ServoModel(NamedTuple):
    """The constants of `ServoConfig` as the compiled step takes them (derived once)."""

    centre_us: tuple[float, ...]  # (9) pulse at 0° [µs]
    gain_rad_per_us: tuple[float, ...]  # (9) [rad/µs]
    natural_frequency_radps: float  # ω_n [rad/s]
    two_zeta_wn: float  # 2ζω_n [1/s]
    rate_limit_radps: float  # ω_max [rad/s]


def build_servo_model(cfg: ServoConfig) -> ServoModel:
    """Degrees to radians, once."""
    centre = tuple(float(c) for c in cfg.centre_us)
    gain = tuple(float(g) * (math.pi / 180.0) for g in cfg.deg_per_us)
    wn = cfg.natural_frequency_radps
    return ServoModel(
        centre, gain, wn, 2.0 * cfg.damping_ratio * wn, cfg.rate_limit_deg_s * (math.pi / 180.0)
    )


class ServoCommand(NamedTuple):
    """Output of `pwm_to_command`: what the servos are asked to do this control period."""

    theta_c_rad: np.ndarray  # commanded joint angle (9,) [rad]; 0 where held
    held: np.ndarray  # (9,) bool: True where the pulse was 0 µs (hold position)
    drive: np.ndarray  # (9,) 1.0 where driven, 0.0 where held (multiplies θ̇)


def validate_pwm(pwm_us: np.ndarray) -> np.ndarray:
    """Check shape and finiteness; return the pulses as float64 (9,) [µs]."""
    pwm = np.ascontiguousarray(pwm_us, dtype=np.float64)  # the layout the step is compiled for
    if pwm.shape != (N_JOINTS,):
        raise ValueError(f"pwm_us must have shape ({N_JOINTS},), got {pwm.shape}")
    if not all_finite(pwm):
        raise ValueError(f"pwm_us must be finite (0 µs = hold), got {pwm.tolist()}")
    return pwm


@jit
def all_finite(values: np.ndarray) -> bool:
    """No NaN or ±inf in `values` (np.isfinite(values).all(), without numpy's 1 µs a call)."""
    for v in values:  # noqa: SIM110 (a loop numba compiles; all() of a generator it does not)
        if not math.isfinite(v):
            return False
    return True


@jit
def pwm_to_command(pwm_us: np.ndarray, servo: ServoModel) -> ServoCommand:
    """Map valid pulses (9,) [µs] (`validate_pwm`) to commanded angles [rad] by the plant's
    own characteristic. 0 µs holds; other pulses are clamped to [600, 2400] µs first."""
    theta_c = np.zeros(N_JOINTS)
    held = np.zeros(N_JOINTS, dtype=np.bool_)
    drive = np.zeros(N_JOINTS)
    for j in range(N_JOINTS):
        if pwm_us[j] == PWM_HOLD_US:
            held[j] = True
        else:
            clamped = min(max(pwm_us[j], PWM_MIN_US), PWM_MAX_US)
            theta_c[j] = (clamped - servo.centre_us[j]) * servo.gain_rad_per_us[j]
            drive[j] = 1.0
    return ServoCommand(theta_c, held, drive)


@jit_inline
def servo_acceleration(
    theta_rad: np.ndarray, theta_dot_radps: np.ndarray, cmd: ServoCommand, servo: ServoModel
) -> np.ndarray:
    """Joint accelerations θ̈ [rad/s²] (9,) of the speed-limited second-order servo."""
    wn = servo.natural_frequency_radps
    gain = wn * wn / servo.two_zeta_wn  # ω_n/(2ζ): the position loop's speed per radian
    w_max = servo.rate_limit_radps
    out = np.empty(N_JOINTS)
    for j in range(N_JOINTS):
        speed_cmd = (cmd.theta_c_rad[j] - theta_rad[j]) * gain * cmd.drive[j]
        speed_cmd = min(max(speed_cmd, -w_max), w_max)
        out[j] = servo.two_zeta_wn * (speed_cmd - theta_dot_radps[j])
    return out
