"""The EKF's tuning in SI units, and the chi-square gate it implies."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class EkfConfig:
    """EKF tuning, SI units (``firmware_py.config.ekf_config`` builds it from parameters).

    Noise values are 1σ per sample; process noise values are square roots of white-noise
    spectral densities, so Q scales with the step and substeps do not change the filter.
    docs/ekf.md derives each default.

    gps_sigma_m : fix noise per axis [m]; plant: 0.1.
    heading_sigma_rad : compass heading error [rad]; plant: 0.010 white + 0.017 hard iron.
    gyro_sigma_radps : gyro noise per 50 Hz sample [rad/s]; plant: 0.002.
    gyro_bias_init_radps : uncertainty of the power-up gyro bias [rad/s]; plant: 0.005.
    q_acc : surge and sway acceleration noise density [m/s²/√Hz]; 0.045.
    q_yaw : yaw acceleration noise density [rad/s²/√Hz]; 4.2 (body bending is fast).
    q_gyro_bias : gyro bias random walk [rad/s/√s]; 1.7e-5.
    gate_sigma : innovation gate, as the number of standard deviations of a scalar
        measurement; the chi-square threshold of an m-dimensional measurement is the one
        with the same tail probability (k² for m = 1, −2 ln p for m = 2).
    reject_timeout_s : a measurement type whose every sample is rejected for this long
        means the filter disagrees with its sensor: divergence.
    pos_sigma_max_m, heading_sigma_max_rad : covariance blow-up limits (1σ, position along
        its major axis) beyond which the estimate is not fit to steer on.
    init_speed_sigma_mps : uncertainty of u and v at initialisation (they start at 0) [m/s].
    velocity_sigma_max_mps : the velocity is reported (``NavState.vn_mps``, ``ve_mps``) only
        once the larger of σ_u, σ_v is below this [m/s]; before, it is NaN and its users
        (course feedback, the fence's prediction) go on without it. Converged, σ ≈ 0.05 m/s;
        half a second after the start it is still 0.3 m/s, and the estimate 0.8 m/s off.
    """

    gps_sigma_m: float = 0.1
    heading_sigma_rad: float = math.radians(1.1)
    gyro_sigma_radps: float = math.radians(0.115)
    gyro_bias_init_radps: float = math.radians(0.3)
    q_acc: float = 0.045
    q_yaw: float = math.radians(243.0)
    q_gyro_bias: float = math.radians(0.001)
    gate_sigma: float = 4.0
    reject_timeout_s: float = 5.0
    pos_sigma_max_m: float = 2.0
    heading_sigma_max_rad: float = math.radians(30.0)
    init_speed_sigma_mps: float = 0.6
    velocity_sigma_max_mps: float = 0.1

    def __post_init__(self) -> None:
        positive = (
            "gps_sigma_m",
            "heading_sigma_rad",
            "gyro_sigma_radps",
            "gyro_bias_init_radps",
            "q_acc",
            "q_yaw",
            "gate_sigma",
            "reject_timeout_s",
            "pos_sigma_max_m",
            "heading_sigma_max_rad",
            "init_speed_sigma_mps",
            "velocity_sigma_max_mps",
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"EKF {name} must be positive and finite, got {value}")
        if not (math.isfinite(self.q_gyro_bias) and self.q_gyro_bias >= 0.0):
            raise ValueError(f"EKF q_gyro_bias must be ≥ 0 and finite, got {self.q_gyro_bias}")


def gate_threshold(gate_sigma: float, dim: int) -> float:
    """Chi-square threshold on the NIS of a ``dim``-dimensional innovation (1 or 2) with the
    tail probability of a ``gate_sigma``-σ scalar gate, p = erfc(k/√2)."""
    if dim == 1:
        return gate_sigma * gate_sigma
    if dim == 2:
        p = math.erfc(gate_sigma / math.sqrt(2.0))
        return -2.0 * math.log(max(p, 1e-300))  # χ²₂ survival function is exp(−t/2)
    raise ValueError(f"gate_threshold supports 1- and 2-D measurements, got {dim}")
