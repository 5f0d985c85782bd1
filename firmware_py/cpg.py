"""Central pattern generator for the body's gait joints, eq. (13) of the paper.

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

The number of oscillators is the vehicle's (its gait joints, firmware_py/frame.py: the
dolphin's seven, J1–J7), coupled as a chain in the vehicle file's order. The fins (the
dolphin's flippers) are not driven by the CPG: they are held at their trim (0°, feathered),
so that turning comes from the body alone as in the paper.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from firmware_py.angles import TWO_PI

DOLPHIN_GAIT_JOINTS = 7  # the paper's J1–J7
# The longest RK4 step [s]: the 50 Hz tick's, with room for a timer a little late; a·h stays
# ≤ 0.5 at a = 20 s⁻¹, far inside RK4's stability limit (≈ 2.8) on the double pole.
MAX_STEP_S = 0.025


@dataclass(frozen=True)
class CpgConfig:
    """CPG constants, SI units. Typical ranges: f 0.2–2 Hz, a and b 5–50 s⁻¹,
    ω 1–20 s⁻¹, lag 0–π/2 rad per joint. The coupling is a chain: ω_ij = ω for the
    neighbours j = i ± 1 and 0 otherwise, Δφ_i,i+1 = −lag and Δφ_i+1,i = +lag."""

    freq_hz: float = 0.6  # f_i, all joints [Hz]; Table I
    amp_gain: float = 20.0  # a [1/s]
    offset_gain: float = 20.0  # b [1/s]
    coupling: float = 8.0  # ω between neighbours [1/s]
    lag_rad: float = TWO_PI / 4.0  # phase lag of each joint behind the one ahead [rad]
    n_joints: int = DOLPHIN_GAIT_JOINTS  # oscillators: the vehicle's gait joints

    def __post_init__(self) -> None:
        for name in ("freq_hz", "amp_gain", "offset_gain", "coupling", "lag_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"CPG {name} must be ≥ 0 and finite, got {value}")
        if self.n_joints < 1:
            raise ValueError(f"the CPG needs at least one joint, got {self.n_joints}")


Joints = tuple[float, ...]  # one value per gait joint, head to tail (the dolphin's J1–J7)


@dataclass(frozen=True)
class CpgState:
    """The oscillators' state, one float per joint in each field (scalar maths: at a dozen
    joints or fewer a Python float beats a numpy array, docs/performance.md)."""

    phase_rad: Joints  # φ_i, wrapped to [0, 2π) [rad]
    amp_rad: Joints  # r_i [rad]
    amp_rate: Joints  # dr_i/dt [rad/s]
    offset_rad: Joints  # χ_i [rad]
    offset_rate: Joints  # dχ_i/dt [rad/s]

    @staticmethod
    def initial(cfg: CpgConfig) -> CpgState:
        """At rest (no amplitude, no offset) with the phases already locked to the lag
        pattern, so that starting to swim has no phase transient."""
        phase = tuple((-cfg.lag_rad * i) % TWO_PI for i in range(cfg.n_joints))
        zeros = (0.0,) * cfg.n_joints
        return CpgState(phase, zeros, zeros, zeros, zeros)

    def angles_rad(self) -> Joints:
        """θ_i = χ_i + r_i sin φ_i [rad], one per joint."""
        return tuple(
            x + r * math.sin(p)
            for x, r, p in zip(self.offset_rad, self.amp_rad, self.phase_rad, strict=True)
        )


@dataclass(frozen=True)
class CpgCommand:
    amp_target_rad: Sequence[float]  # R̄_i, one per gait joint [rad]
    offset_target_rad: Sequence[float]  # X̄_i, one per gait joint [rad]


def checked_command(command: CpgCommand, n: int) -> CpgCommand:
    """Targets from outside the tick (``Controller.command_gait``) for ``n`` gait joints,
    as floats (as the tick's own are); ValueError if a shape or value is wrong."""
    amp = tuple(float(a) for a in command.amp_target_rad)
    offset = tuple(float(x) for x in command.offset_target_rad)
    if len(amp) != n or len(offset) != n:
        raise ValueError(f"gait targets need shape ({n},) each")
    if not all(math.isfinite(v) for v in (*amp, *offset)):
        raise ValueError("gait targets must be finite")
    if any(a < 0.0 for a in amp):
        raise ValueError("gait amplitudes must be ≥ 0")
    return CpgCommand(amp, offset)


def _phase_rates(phase: Sequence[float], cfg: CpgConfig) -> list[float]:
    """dφ_i/dt = 2π f + Σ_j ω_ij sin(φ_j − φ_i − Δφ_ij) along the chain: the pull of the
    joint ahead (j = i − 1, Δφ = +lag), then that of the joint behind (j = i + 1,
    Δφ = −lag); the two ends have one neighbour each."""
    w, lag, base = cfg.coupling, cfg.lag_rad, TWO_PI * cfg.freq_hz
    sin = math.sin
    rates = []
    last = len(phase) - 1
    for i in range(last + 1):
        ahead = w * sin((phase[i - 1] - phase[i]) - lag) if i > 0 else 0.0
        behind = w * sin((phase[i + 1] - phase[i]) + lag) if i < last else 0.0
        rates.append(base + (ahead + behind))
    return rates


def _phase_step(phase: Joints, h: float, cfg: CpgConfig) -> Joints:
    """One RK4 step of the coupled phases over ``h`` [s], wrapped to [0, 2π)."""
    half = 0.5 * h
    k1 = _phase_rates(phase, cfg)
    k2 = _phase_rates([p + half * k for p, k in zip(phase, k1, strict=True)], cfg)
    k3 = _phase_rates([p + half * k for p, k in zip(phase, k2, strict=True)], cfg)
    k4 = _phase_rates([p + h * k for p, k in zip(phase, k3, strict=True)], cfg)
    sixth = h / 6.0
    return tuple(
        (p + sixth * (((d1 + 2.0 * d2) + 2.0 * d3) + d4)) % TWO_PI
        for p, d1, d2, d3, d4 in zip(phase, k1, k2, k3, k4, strict=True)
    )


def _settle_step(
    x: Joints, rate: Joints, target: Sequence[float], gain: float, h: float
) -> tuple[Joints, Joints]:
    """One RK4 step over ``h`` [s] of d²x/dt² = g (g/4 (x̄ − x) − dx/dt) for each joint, the
    critically damped law of the amplitudes (g = a) and of the offsets (g = b): the values
    and rates (x, dx/dt) after it. Each joint is a system of its own."""
    q, half, sixth = 0.25 * gain, 0.5 * h, h / 6.0
    xs, rates = [], []
    for x1, v1, goal in zip(x, rate, target, strict=True):
        a1 = gain * (q * (goal - x1) - v1)
        x2, v2 = x1 + half * v1, v1 + half * a1
        a2 = gain * (q * (goal - x2) - v2)
        x3, v3 = x1 + half * v2, v1 + half * a2
        a3 = gain * (q * (goal - x3) - v3)
        x4, v4 = x1 + h * v3, v1 + h * a3
        a4 = gain * (q * (goal - x4) - v4)
        xs.append(x1 + sixth * (((v1 + 2.0 * v2) + 2.0 * v3) + v4))
        rates.append(v1 + sixth * (((a1 + 2.0 * a2) + 2.0 * a3) + a4))
    return tuple(xs), tuple(rates)


def step(state: CpgState, cmd: CpgCommand, dt_s: float, cfg: CpgConfig) -> CpgState:
    """Advance eq. (13) by ``dt_s`` [s] with classical RK4 steps of at most
    ``MAX_STEP_S``.

    At the 50 Hz tick a·dt = 0.4, where RK4's error on the double pole is below 1e-4 of the
    step change: one step. A longer tick (real time on a busy machine: a late timer, or a
    speed-up) is split into equal substeps, because one RK4 step is unstable on the double
    pole beyond a·dt ≈ 2.8 (dt ≈ 0.14 s at a = 20 s⁻¹) — it made the amplitudes ring and
    the body thrash (issue 18). dt = 0 returns the state unchanged. The phases are one
    coupled system; each joint's amplitude and offset is a system of its own (scalar maths,
    one joint at a time).
    """
    if not (math.isfinite(dt_s) and dt_s >= 0.0):
        raise ValueError(f"dt must be ≥ 0 and finite, got {dt_s}")
    if dt_s == 0.0:
        return state
    n = max(1, math.ceil(dt_s / MAX_STEP_S - 1e-9))
    h = dt_s / n
    for _ in range(n):
        amp, amp_rate = _settle_step(
            state.amp_rad, state.amp_rate, cmd.amp_target_rad, cfg.amp_gain, h
        )
        offset, offset_rate = _settle_step(
            state.offset_rad, state.offset_rate, cmd.offset_target_rad, cfg.offset_gain, h
        )
        state = CpgState(_phase_step(state.phase_rad, h, cfg), amp, amp_rate, offset, offset_rate)
    return state
