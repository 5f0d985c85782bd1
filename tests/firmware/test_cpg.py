import math

import numpy as np
import pytest

from firmware_py import cpg
from firmware_py.angles import wrap_pi

DT = 0.02  # the 50 Hz control tick


def run(state: cpg.CpgState, cmd: cpg.CpgCommand, cfg: cpg.CpgConfig, seconds: float):
    for _ in range(round(seconds / DT)):
        state = cpg.step(state, cmd, DT, cfg)
    return state


def critically_damped(t: float, tau: float) -> float:
    return 1.0 - (1.0 + t / tau) * math.exp(-t / tau)


@pytest.mark.parametrize("gain", [10.0, 20.0, 40.0])
def test_amplitude_and_offset_follow_the_time_constant_the_gains_imply(gain: float) -> None:
    # Given a CPG at rest, when targets step to R̄ and X̄, then r and χ follow the
    # critically damped response 1 − (1 + t/τ)e^{−t/τ} with τ = 2/a, without overshoot.
    cfg = cpg.CpgConfig(amp_gain=gain, offset_gain=gain)
    tau = 2.0 / gain
    target_amp = np.radians([5, 10, 15, 20, 20, 40, 60])
    target_ofs = np.radians([30, 0, -30, 30, 0, 0, 0])
    cmd = cpg.CpgCommand(target_amp, target_ofs)
    state = cpg.CpgState.initial(cfg)
    peak = 0.0
    t = 0.0
    for _ in range(round(8 * tau / DT)):
        state = cpg.step(state, cmd, DT, cfg)
        t += DT
        expected = critically_damped(t, tau)
        np.testing.assert_allclose(state.amp_rad, expected * target_amp, atol=2e-3 * 1.05)
        np.testing.assert_allclose(state.offset_rad, expected * target_ofs, atol=2e-3 * 1.05)
        peak = max(peak, float(np.max(np.divide(state.amp_rad, np.maximum(target_amp, 1e-12)))))
    assert peak <= 1.0 + 1e-6  # critically damped: never overshoots
    np.testing.assert_allclose(state.amp_rad, target_amp, rtol=0.01)


def test_phase_lags_lock_from_a_disturbed_start() -> None:
    cfg = cpg.CpgConfig()
    rng = np.random.default_rng(3)
    locked = cpg.CpgState.initial(cfg)
    disturbed = cpg.CpgState(
        phase_rad=tuple(np.add(locked.phase_rad, rng.uniform(-1.0, 1.0, 7))),
        amp_rad=locked.amp_rad,
        amp_rate=locked.amp_rate,
        offset_rad=locked.offset_rad,
        offset_rate=locked.offset_rate,
    )
    zero = cpg.CpgCommand(np.zeros(7), np.zeros(7))
    state = run(disturbed, zero, cfg, 10.0)
    lags = [wrap_pi(state.phase_rad[i + 1] - state.phase_rad[i]) for i in range(6)]
    np.testing.assert_allclose(lags, -cfg.lag_rad, atol=1e-3)
    # and once locked every oscillator runs at 2πf
    before = state.phase_rad
    state = cpg.step(state, zero, DT, cfg)
    advance = [wrap_pi(a - b) for a, b in zip(state.phase_rad, before, strict=True)]
    np.testing.assert_allclose(advance, 2 * math.pi * cfg.freq_hz * DT, rtol=1e-4)


def test_output_is_offset_plus_amplitude_times_sine() -> None:
    cfg = cpg.CpgConfig()
    state = run(
        cpg.CpgState.initial(cfg),
        cpg.CpgCommand(np.radians([0, 0, 0, 0, 20, 40, 60]), np.radians([10, 0, 0, 0, 0, 0, 0])),
        cfg,
        3.0,
    )
    expected = np.add(state.offset_rad, np.multiply(state.amp_rad, np.sin(state.phase_rad)))
    np.testing.assert_allclose(state.angles_rad(), expected)
    angles = []
    for _ in range(round(1 / cfg.freq_hz / DT)):
        state = cpg.step(state, cpg.CpgCommand(state.amp_rad, state.offset_rad), DT, cfg)
        angles.append(state.angles_rad())
    swing = np.max(angles, axis=0) - np.min(angles, axis=0)
    np.testing.assert_allclose(np.degrees(swing[4:]), [40, 80, 120], rtol=0.02)


def test_dt_zero_and_bad_dt() -> None:
    cfg = cpg.CpgConfig()
    state = cpg.CpgState.initial(cfg)
    cmd = cpg.CpgCommand(np.ones(7), np.ones(7))
    assert cpg.step(state, cmd, 0.0, cfg) is state
    with pytest.raises(ValueError):
        cpg.step(state, cmd, math.nan, cfg)
    with pytest.raises(ValueError):
        cpg.CpgConfig(freq_hz=-1.0)


def test_phases_stay_bounded_over_a_long_run() -> None:
    cfg = cpg.CpgConfig()
    state = run(cpg.CpgState.initial(cfg), cpg.CpgCommand(np.zeros(7), np.zeros(7)), cfg, 600)
    assert all(0.0 <= p < 2 * math.pi for p in state.phase_rad)


def test_a_long_step_stays_stable_and_agrees_with_short_ones() -> None:
    # Issue 18: one RK4 step over a late real-time tick (0.3 s: a·dt = 6 at a = 20 s⁻¹) is
    # beyond RK4's stability limit; the amplitudes rang and the body thrashed. Substeps
    # keep a long step on the same trajectory as the ticks it stands for.
    cfg = cpg.CpgConfig()
    cmd = cpg.CpgCommand(np.radians([0.0, 0, 0, 0, 20, 40, 60]), np.zeros(7))
    start = cpg.CpgState.initial(cfg)
    long = cpg.step(start, cmd, 0.3, cfg)
    short = start
    for _ in range(12):
        short = cpg.step(short, cmd, 0.025, cfg)
    np.testing.assert_allclose(long.amp_rad, short.amp_rad, atol=1e-12)
    assert np.all(
        np.array(long.amp_rad) <= np.radians(60) * 1.05
    )  # no overshoot from the step itself
