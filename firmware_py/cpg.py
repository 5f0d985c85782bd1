"""Central pattern generator for the seven body joints, eq. (13) of the paper.

    dφ_i/dt = 2π f_i + Σ_j ω_ij sin(φ_j − φ_i − Δφ_ij)
    d²r_i/dt² = a (a/4 (R̄_i − r_i) − dr_i/dt)
    d²χ_i/dt² = b (b/4 (X̄_i − χ_i) − dχ_i/dt)
    θ_i = χ_i + r_i sin φ_i

The amplitude and offset laws are critically damped: both poles sit at −a/2 (−b/2), so r
and χ reach a step target like 1 − (1 + t/τ)·e^{−t/τ} with τ = 2/a (2/b). Oscillators are
coupled as a chain, each to its neighbours, with the aft joint lagging its fore neighbour by
``lag_rad`` so that a wave travels from head to fluke. The paper gives no values for ω, Δφ,
a or b; the gains follow Ijspeert-style swimming CPGs (FIELD-NOTES.md): a = b = 20 s⁻¹
(τ = 0.1 s), ω = 8 s⁻¹. The lag is π/2 per joint, not the 2π/8 of many-segment anguilliform
robots: only the three tail joints J5–J7 oscillate, and with relative joint angles a quarter
period per joint makes the fluke pitch lag its heave by about a quarter period, which is what
lift-based (thunniform) thrust needs; with 2π/8 the three amplitudes stack to ±101° of fluke
pitch and the fluke paddles (docs/plant.md measures half the speed).

The flippers are not driven by the CPG: they are held at their trim (0°, feathered), so that
turning comes from the body alone as in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from firmware_py.angles import TWO_PI
from firmware_py.joints import N_BODY_JOINTS

FloatArray = npt.NDArray[np.float64]
N = N_BODY_JOINTS
# The longest RK4 step [s]: the 50 Hz tick's, with room for a timer a little late; a·h stays
# ≤ 0.5 at a = 20 s⁻¹, far inside RK4's stability limit (≈ 2.8) on the double pole.
MAX_STEP_S = 0.025


@dataclass(frozen=True)
class CpgConfig:
    """CPG constants, SI units. Typical ranges: f 0.2–2 Hz, a and b 5–50 s⁻¹,
    ω 1–20 s⁻¹, lag 0–π/2 rad per joint."""

    freq_hz: float = 0.6  # f_i, all joints [Hz]; Table I
    amp_gain: float = 20.0  # a [1/s]
    offset_gain: float = 20.0  # b [1/s]
    coupling: float = 8.0  # ω between neighbours [1/s]
    lag_rad: float = TWO_PI / 4.0  # phase lag of each joint behind the one ahead [rad]
    weights: FloatArray = field(init=False, repr=False)  # ω_ij, shape (7, 7)
    lags: FloatArray = field(init=False, repr=False)  # Δφ_ij = desired φ_j − φ_i, (7, 7)

    def __post_init__(self) -> None:
        for name in ("freq_hz", "amp_gain", "offset_gain", "coupling", "lag_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"CPG {name} must be ≥ 0 and finite, got {value}")
        weights = np.zeros((N, N))
        lags = np.zeros((N, N))
        for i in range(N - 1):
            weights[i, i + 1] = weights[i + 1, i] = self.coupling
            lags[i, i + 1] = -self.lag_rad  # joint i+1 runs behind joint i
            lags[i + 1, i] = self.lag_rad
        weights.setflags(write=False)
        lags.setflags(write=False)
        object.__setattr__(self, "weights", weights)
        object.__setattr__(self, "lags", lags)


@dataclass(frozen=True)
class CpgState:
    phase_rad: FloatArray  # φ_i, wrapped to [0, 2π) [rad]
    amp_rad: FloatArray  # r_i [rad]
    amp_rate: FloatArray  # dr_i/dt [rad/s]
    offset_rad: FloatArray  # χ_i [rad]
    offset_rate: FloatArray  # dχ_i/dt [rad/s]

    @staticmethod
    def initial(cfg: CpgConfig) -> CpgState:
        """At rest (no amplitude, no offset) with the phases already locked to the lag
        pattern, so that starting to swim has no phase transient."""
        phase = np.mod(-cfg.lag_rad * np.arange(N, dtype=np.float64), TWO_PI)
        zeros = np.zeros(N)
        return CpgState(phase, zeros, zeros.copy(), zeros.copy(), zeros.copy())

    def angles_rad(self) -> FloatArray:
        """θ_i = χ_i + r_i sin φ_i [rad], shape (7,)."""
        return self.offset_rad + self.amp_rad * np.sin(self.phase_rad)


@dataclass(frozen=True)
class CpgCommand:
    amp_target_rad: FloatArray  # R̄_i, shape (7,) [rad]
    offset_target_rad: FloatArray  # X̄_i, shape (7,) [rad]


def _derivative(y: FloatArray, cmd: CpgCommand, cfg: CpgConfig) -> FloatArray:
    phase, amp, amp_rate, offset, offset_rate = y.reshape(5, N)
    diff = phase[None, :] - phase[:, None] - cfg.lags  # φ_j − φ_i − Δφ_ij
    a, b = cfg.amp_gain, cfg.offset_gain
    out = np.empty_like(y)
    out[0:N] = TWO_PI * cfg.freq_hz + np.sum(cfg.weights * np.sin(diff), axis=1)
    out[N : 2 * N] = amp_rate
    out[2 * N : 3 * N] = a * (0.25 * a * (cmd.amp_target_rad - amp) - amp_rate)
    out[3 * N : 4 * N] = offset_rate
    out[4 * N : 5 * N] = b * (0.25 * b * (cmd.offset_target_rad - offset) - offset_rate)
    return out


def step(state: CpgState, cmd: CpgCommand, dt_s: float, cfg: CpgConfig) -> CpgState:
    """Advance eq. (13) by ``dt_s`` [s] with classical RK4 steps of at most
    ``MAX_STEP_S``.

    At the 50 Hz tick a·dt = 0.4, where RK4's error on the double pole is below 1e-4 of the
    step change: one step. A longer tick (real time on a busy machine: a late timer, or a
    speed-up) is split into equal substeps, because one RK4 step is unstable on the double
    pole beyond a·dt ≈ 2.8 (dt ≈ 0.14 s at a = 20 s⁻¹) — it made the amplitudes ring and
    the body thrash (issue 18). dt = 0 returns the state unchanged.
    """
    if not (math.isfinite(dt_s) and dt_s >= 0.0):
        raise ValueError(f"dt must be ≥ 0 and finite, got {dt_s}")
    if dt_s == 0.0:
        return state
    y = np.concatenate(
        (state.phase_rad, state.amp_rad, state.amp_rate, state.offset_rad, state.offset_rate)
    )
    n = max(1, math.ceil(dt_s / MAX_STEP_S - 1e-9))
    h = dt_s / n
    for _ in range(n):
        k1 = _derivative(y, cmd, cfg)
        k2 = _derivative(y + 0.5 * h * k1, cmd, cfg)
        k3 = _derivative(y + 0.5 * h * k2, cmd, cfg)
        k4 = _derivative(y + h * k3, cmd, cfg)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    phase, amp, amp_rate, offset, offset_rate = y.reshape(5, N)
    return CpgState(np.mod(phase, TWO_PI), amp, amp_rate, offset, offset_rate)
