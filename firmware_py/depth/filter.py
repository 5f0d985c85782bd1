"""Depth d and vertical speed w (+ down) from the pressure sensor: a two-state Kalman filter
beside the horizontal EKF (docs/ekf.md, "Depth", says why beside and not in it).

Process model: constant vertical speed driven by white acceleration of density q
(``DPT_Q_ACC``)::

    x = [d, w],  F = [[1, dt], [0, 1]],  Q = q² [[dt³/3, dt²/2], [dt²/2, dt]]

Measurement: z = d (the pressure's depth), R = σ² (``DPT_NOISE``). Innovation gating as the
EKF's: a reading whose normalised innovation ν²/S exceeds ``DPT_GATE``² is rejected. Health,
by the EKF's rules for position: the depth sensor rejected — or silent — for ``DPT_REJ_TIME``
seconds, or the depth σ above ``DPT_SMAX``, is a verdict (``DepthFilter.fault``), which the
control tick turns into the depth failsafe while depth is being controlled. Readings that are
no readings (NaN, out of the sensor's range) are counted and ignored. Each reading is fused
once; frames without one only predict. The algebra is written out for 2 × 2: no numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from firmware_py.depth.pressure import PressureConfig, depth_from_pressure

INIT_W_SIGMA_MPS = 0.3  # vertical speed σ at the first reading [m/s]: this body's speed


@dataclass(frozen=True)
class DepthFilterConfig:
    sigma_m: float = 0.0021  # measurement σ [m] (DPT_NOISE)
    q_acc: float = 0.045  # vertical acceleration noise density [m/s²/√Hz] (DPT_Q_ACC)
    gate_sigma: float = 4.0  # innovation gate [σ] (DPT_GATE)
    reject_timeout_s: float = 1.0  # rejected or silent this long = fault (DPT_REJ_TIME)
    sigma_max_m: float = 0.25  # depth σ above which = fault (DPT_SMAX)
    pressure: PressureConfig = field(default_factory=PressureConfig)

    def __post_init__(self) -> None:
        if not (self.sigma_m > 0.0 and self.q_acc >= 0.0 and self.gate_sigma > 0.0):
            raise ValueError(f"depth filter configuration out of range: {self}")
        if not (self.reject_timeout_s > 0.0 and self.sigma_max_m > 0.0):
            raise ValueError(f"depth filter configuration out of range: {self}")


@dataclass(frozen=True)
class DepthEstimate:
    depth_m: float  # [m], + down; NaN before the first reading
    w_mps: float  # vertical speed [m/s], + down
    sigma_m: float  # depth σ [m]
    valid: bool  # initialised and without fault


class DepthFilter:
    """The filter's state and its counters; ``update`` once per frame."""

    def __init__(self, cfg: DepthFilterConfig | None = None) -> None:
        self.cfg = cfg if cfg is not None else DepthFilterConfig()
        self.accepted = 0  # readings fused
        self.rejected = 0  # readings the gate refused
        self.invalid = 0  # NaN or out-of-range readings, ignored
        self.reset()

    def configure(self, cfg: DepthFilterConfig) -> None:
        self.cfg = cfg

    def reset(self) -> None:
        """Forget the state (the counters stay): the next plausible reading starts it."""
        self.d = self.w = math.nan
        self.p00 = self.p01 = self.p11 = math.nan
        self._since_accepted_s = 0.0
        self.fault = ""  # why the estimate is not usable; "" when it is
        self.last_ratio = math.nan  # the last reading's ν²/S over the gate's (> 1: rejected)

    @property
    def initialised(self) -> bool:
        return math.isfinite(self.d)

    def estimate(self) -> DepthEstimate:
        sigma = math.sqrt(self.p00) if self.initialised else math.nan
        return DepthEstimate(self.d, self.w, sigma, self.initialised and not self.fault)

    def update(self, pressure_hpa: float, dt_s: float) -> DepthEstimate:
        """Predict by ``dt_s`` and fuse ``pressure_hpa`` (NaN: no reading this frame)."""
        cfg = self.cfg
        reading = math.nan
        if not math.isnan(pressure_hpa):
            reading = depth_from_pressure(pressure_hpa, cfg.pressure)
            if math.isnan(reading):
                self.invalid += 1
        if not self.initialised:
            if not math.isnan(reading):
                self._start(reading)
            return self.estimate()
        self._predict(dt_s)
        self._since_accepted_s += dt_s
        if not math.isnan(reading):
            self._fuse(reading)
        self._check()
        return self.estimate()

    def _start(self, reading: float) -> None:
        self.d, self.w = reading, 0.0
        self.p00, self.p01, self.p11 = self.cfg.sigma_m**2, 0.0, INIT_W_SIGMA_MPS**2
        self.accepted += 1
        self._since_accepted_s = 0.0
        self.fault = ""

    def _predict(self, dt: float) -> None:
        q2 = self.cfg.q_acc**2
        self.d += dt * self.w
        p00 = self.p00 + dt * (2.0 * self.p01 + dt * self.p11) + q2 * dt**3 / 3.0
        p01 = self.p01 + dt * self.p11 + q2 * dt**2 / 2.0
        self.p00, self.p01, self.p11 = p00, p01, self.p11 + q2 * dt

    def _fuse(self, reading: float) -> None:
        cfg = self.cfg
        nu = reading - self.d
        s = self.p00 + cfg.sigma_m**2
        self.last_ratio = nu * nu / (s * cfg.gate_sigma**2)
        if self.last_ratio > 1.0:
            self.rejected += 1
            return
        k0, k1 = self.p00 / s, self.p01 / s
        self.d += k0 * nu
        self.w += k1 * nu
        # P ← (I − K H) P, symmetric for a scalar measurement
        p00, p01, p11 = self.p00, self.p01, self.p11
        self.p00, self.p01, self.p11 = (1.0 - k0) * p00, (1.0 - k0) * p01, p11 - k1 * p01
        self.accepted += 1
        self._since_accepted_s = 0.0

    def _check(self) -> None:
        cfg = self.cfg
        if self._since_accepted_s >= cfg.reject_timeout_s:
            self.fault = f"depth sensor rejected or silent for {self._since_accepted_s:.1f} s"
        elif math.sqrt(self.p00) > cfg.sigma_max_m:
            self.fault = f"depth σ {math.sqrt(self.p00):.3f} m above {cfg.sigma_max_m:.3f} m"
        else:
            self.fault = ""
