"""Stage 1 — servos: PWM pulse width [µs] → commanded joint angle → joint motion.

Each joint's servo has its OWN characteristic (the plant's, from the vehicle file,
independent of the firmware's calibration, docs/interface.md "Pulse widths"):

    θ_c = (pwm − centre_us) · deg_per_us · π/180                       [rad]
    θ̇_d = sat(ω_n/(2ζ) · (θ_c − θ), ±ω_max)                            [rad/s]
    θ̈   = 2 ζ ω_n (θ̇_d − θ̇)                                           [rad/s²]

a proportional position loop commanding a speed that saturates at ω_max, and the motor
following that speed with the lag 1/(2ζω_n) of its inertia: unsaturated, exactly the
second-order loop θ̈ = ω_n²(θ_c − θ) − 2ζω_n θ̇, critically damped. Second order because the
joints' rates θ̇ enter the body's momentum (recoil, reactive forces): with a first-order
lag they would jump at every new pulse, 50 times a second, and kick the body; here θ̇ is
continuous and θ̈ bounded. The commanded angle is held inside the joint's mechanical
limits (the vehicle file's lower/upper angle). The saturation acts on the commanded speed,
so the right-hand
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

import vehicles
from sitl_plant.compiled import jit, jit_inline

PWM_HOLD_US = 0.0  # "channel not driven": hold position (docs/interface.md)
PWM_MIN_US = 600.0  # shortest valid pulse [µs] (docs/interface.md: −90°)
PWM_MAX_US = 2400.0  # longest valid pulse [µs] (docs/interface.md: +90°)


@dataclass(frozen=True)
class ServoConfig:
    """The plant's servo characteristic, one value per joint (in the vehicle's joint order).

    The dolphin's (every joint the same, its vehicle file): 1500 µs at 0°, 0.1 °/µs
    (docs/interface.md: 10 µs/°); ω_n = 38.9 rad/s — a standard-size waterproof hobby servo
    settles a small step in ~0.15 s; critically damped, the 2 % settling time is 5.83/ω_n
    (checked in tests/plant/test_servos.py); at the 0.6 Hz gait: amplitude ratio 0.99, phase
    lag 11°; at 1.5 Hz 0.94 and 27°; ζ = 1; slew limit 333 °/s, the 0.15–0.20 s/60° no-load
    class of such servos (the paper gait's fastest joint, J7's 60° at 0.6 Hz, needs 226 °/s;
    above ~0.9 Hz it saturates); limits ±90° (600–2400 µs).
    """

    centre_us: tuple[float, ...]  # pulse at 0° [µs]
    deg_per_us: tuple[float, ...]  # gain [°/µs]
    natural_frequency_radps: tuple[float, ...]  # ω_n of the position loop [rad/s]
    damping_ratio: tuple[float, ...]  # ζ [-]
    rate_limit_deg_s: tuple[float, ...]  # slew limit [°/s]
    lower_deg: tuple[float, ...]  # the joint's mechanical limits [°]
    upper_deg: tuple[float, ...]
    channels: tuple[int, ...]  # the SERVO_OUTPUT_RAW channel each joint's servo listens on

    def __post_init__(self) -> None:
        n = len(self.centre_us)
        lengths = {len(getattr(self, f)) for f in self.__dataclass_fields__}
        if lengths != {n} or n == 0:
            raise ValueError(
                f"servo characteristic needs one value per joint, got lengths {lengths}"
            )
        if not all(
            w > 0.0 and z > 0.0 and r > 0.0
            for w, z, r in zip(
                self.natural_frequency_radps, self.damping_ratio, self.rate_limit_deg_s, strict=True
            )
        ):
            raise ValueError("servo natural frequency, damping and rate limit must be > 0")

    @classmethod
    def from_vehicle(cls, v: vehicles.Vehicle) -> ServoConfig:
        """Each joint's servo and limits, from its vehicle file."""
        servos = [j.servo for j in v.joints]
        return cls(
            centre_us=tuple(s.centre_us for s in servos),
            deg_per_us=tuple(s.deg_per_us for s in servos),
            natural_frequency_radps=tuple(s.bandwidth_radps for s in servos),
            damping_ratio=tuple(s.damping_ratio for s in servos),
            rate_limit_deg_s=tuple(s.speed_limit_deg_s for s in servos),
            lower_deg=tuple(j.lower_deg for j in v.joints),
            upper_deg=tuple(j.upper_deg for j in v.joints),
            channels=v.channels,
        )


class ServoModel(NamedTuple):
    """The constants of `ServoConfig` as the compiled step takes them (derived once), (n,)
    arrays."""

    centre_us: np.ndarray  # pulse at 0° [µs]
    gain_rad_per_us: np.ndarray  # [rad/µs]
    natural_frequency_radps: np.ndarray  # ω_n [rad/s]
    two_zeta_wn: np.ndarray  # 2ζω_n [1/s]
    # ω_n²/(2ζω_n) = ω_n/(2ζ): the position loop's speed per radian [1/s], once per joint
    # here rather than at each of the step's 12 evaluations (the same two operations)
    position_gain: np.ndarray
    rate_limit_radps: np.ndarray  # ω_max [rad/s]
    lower_rad: np.ndarray  # mechanical limits [rad]
    upper_rad: np.ndarray


def build_servo_model(cfg: ServoConfig) -> ServoModel:
    """Degrees to radians, once."""
    deg = math.pi / 180.0
    wn = [float(w) for w in cfg.natural_frequency_radps]
    two_zeta_wn = [2.0 * z * w for z, w in zip(cfg.damping_ratio, wn, strict=True)]
    model = ServoModel(
        np.array([float(c) for c in cfg.centre_us]),
        np.array([float(g) * deg for g in cfg.deg_per_us]),
        np.array(wn),
        np.array(two_zeta_wn),
        np.array([w * w / tzw for w, tzw in zip(wn, two_zeta_wn, strict=True)]),
        np.array([r * deg for r in cfg.rate_limit_deg_s]),
        np.array([math.radians(a) for a in cfg.lower_deg]),
        np.array([math.radians(a) for a in cfg.upper_deg]),
    )
    for arr in model:
        arr.setflags(write=False)
    return model


class ServoCommand(NamedTuple):
    """Output of `pwm_to_command`: what the servos are asked to do this control period."""

    theta_c_rad: np.ndarray  # commanded joint angle (n,) [rad]; 0 where held
    held: np.ndarray  # (n,) bool: True where the pulse was 0 µs (hold position)
    drive: np.ndarray  # (n,) 1.0 where driven, 0.0 where held (multiplies θ̇)


def validate_pwm(pwm_us: np.ndarray, n_joints: int) -> np.ndarray:
    """Check shape and finiteness; return the pulses as float64 (n_joints,) [µs]."""
    pwm = np.ascontiguousarray(pwm_us, dtype=np.float64)  # the layout the step is compiled for
    if pwm.shape != (n_joints,):
        raise ValueError(f"pwm_us must have shape ({n_joints},), got {pwm.shape}")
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
    """Map valid pulses (n,) [µs] (`validate_pwm`) to commanded angles [rad] by the plant's
    own characteristic. 0 µs holds; other pulses are clamped to [600, 2400] µs first, and
    the angle to the joint's limits."""
    n = pwm_us.shape[0]
    theta_c = np.zeros(n)
    held = np.zeros(n, dtype=np.bool_)
    drive = np.zeros(n)
    for j in range(n):
        if pwm_us[j] == PWM_HOLD_US:
            held[j] = True
        else:
            clamped = min(max(pwm_us[j], PWM_MIN_US), PWM_MAX_US)
            angle = (clamped - servo.centre_us[j]) * servo.gain_rad_per_us[j]
            theta_c[j] = min(max(angle, servo.lower_rad[j]), servo.upper_rad[j])
            drive[j] = 1.0
    return ServoCommand(theta_c, held, drive)


@jit_inline
def servo_acceleration(
    theta_rad: np.ndarray, theta_dot_radps: np.ndarray, cmd: ServoCommand, servo: ServoModel
) -> np.ndarray:
    """Joint accelerations θ̈ [rad/s²] (n,) of the speed-limited second-order servo."""
    n = theta_rad.shape[0]
    out = np.empty(n)
    for j in range(n):
        two_zeta_wn = servo.two_zeta_wn[j]
        w_max = servo.rate_limit_radps[j]
        speed_cmd = (cmd.theta_c_rad[j] - theta_rad[j]) * servo.position_gain[j] * cmd.drive[j]
        speed_cmd = min(max(speed_cmd, -w_max), w_max)
        out[j] = two_zeta_wn * (speed_cmd - theta_dot_radps[j])
    return out
