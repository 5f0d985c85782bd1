"""What the EKF reports of itself: innovations per measurement type, its verdict on its
own health (for the estimator failsafe and ESTIMATOR_STATUS) and the full estimate."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class InnovationStats:
    """What the gate saw of one measurement type."""

    innovation: tuple[float, ...]  # last residual z − h(x) [m] (GPS) / [rad] / [rad/s]
    nis: float  # last normalised innovation squared yᵀ S⁻¹ y [-]; NaN before the first
    test_ratio: float  # nis / gate threshold [-]; > 1 means the sample was rejected
    accepted: int  # samples fused
    rejected: int  # samples refused by the gate
    invalid: int  # samples skipped as NaN / infinite (or, for GPS, stale or repeated)


@dataclass(frozen=True)
class EkfHealth:
    """The estimator's verdict on itself, for the failsafe and ESTIMATOR_STATUS."""

    healthy: bool  # False once the filter has diverged (latched until reset())
    reason: str  # why it is unhealthy; "" when healthy
    initialised: bool  # a first fix and heading have been taken
    gps: InnovationStats
    heading: InnovationStats
    gyro: InnovationStats
    pos_sigma_m: float  # 1σ position uncertainty along its major axis [m]
    psi_sigma_rad: float  # 1σ heading uncertainty [rad]
    since_fix_s: float  # time since the last fused fix (dead reckoning) [s]; NaN if none
    gps_unconfirmed: int  # fixes held for confirmation that the next fix contradicted
    bad_dt: int  # updates whose dt was NaN, infinite or negative (not predicted)
    repeated_frames: int  # frames seen twice (same time_usec): samples not fused again
    divergences: int  # times divergence was detected since construction
    heading_readmits: int = 0  # times a consistently rejected compass was let in again


@dataclass(frozen=True)
class EkfEstimate:
    """The full state estimate with its 1σ uncertainties."""

    time_usec: int  # [µs]
    x_m: float  # north [m]
    y_m: float  # east [m]
    psi_rad: float  # heading [rad], (−π, π]
    u_mps: float  # surge [m/s]
    v_mps: float  # sway [m/s], + starboard
    r_radps: float  # yaw rate [rad/s]
    gyro_bias_radps: float  # [rad/s]
    vn_mps: float  # north velocity [m/s]
    ve_mps: float  # east velocity [m/s]
    sigma: tuple[float, ...]  # 1σ of each state, in ``Ix`` order [SI units of the state]
    valid: bool  # initialised and healthy


class _Channel:
    """Mutable bookkeeping of one measurement type."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.innovation: tuple[float, ...] = ()
        self.nis = math.nan
        self.test_ratio = math.nan
        self.accepted = 0
        self.rejected = 0
        self.invalid = 0
        self.rejecting_since_usec: int | None = None

    def snapshot(self) -> InnovationStats:
        return InnovationStats(
            self.innovation, self.nis, self.test_ratio, self.accepted, self.rejected, self.invalid
        )
