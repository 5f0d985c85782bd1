"""The EKF (firmware_py/ekf/): models, gating, dead reckoning, divergence, and accuracy on
a synthetic swim and on the plant's own sensor stream.

Deterministic: every random draw comes from a seeded generator, time is simulation time.
Figures quoted in docs/ekf.md are printed by the scenario tests (``pytest -s``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.stats import chi2

from firmware_py.config import ekf_config, new_param_store
from firmware_py.controller import Controller
from firmware_py.ekf import (
    N_STATES,
    EkfConfig,
    EkfEstimator,
    Ix,
    gate_threshold,
    gps_jacobian,
    gps_model,
    gyro_jacobian,
    gyro_model,
    heading_jacobian,
    heading_model,
    heading_residual,
    process_jacobian,
    process_model,
)
from firmware_py.ekf.estimator import READMIT_AFTER_S
from firmware_py.estimation import Estimator
from firmware_py.messages import PositionFix, SensorFrame

DT_US = 20_000  # 50 Hz control rate
DT_S = DT_US * 1e-6
GPS_EVERY = 10  # 5 Hz fixes
GPS_SIGMA_M = 0.1
COMPASS_SIGMA_RAD = math.radians(0.6)  # white part, as sitl_plant's magnetometer
COMPASS_BIAS_RAD = math.radians(1.0)  # hard-iron residual, unobservable
GYRO_SIGMA_RADPS = 0.002
GYRO_BIAS_RADPS = 0.004
SETTLE_S = 5.0  # the filter starts with u = 0 while the truth swims at 0.4 m/s


# -- a synthetic swim ---------------------------------------------------------------------
@dataclass(frozen=True)
class Truth:
    """Truth sampled at the control rate."""

    time_usec: np.ndarray  # [µs]
    x_m: np.ndarray
    y_m: np.ndarray
    psi_rad: np.ndarray  # body heading, wrapped
    r_radps: np.ndarray


Course = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]  # t → (χ, χ̇)


def sine_course(speed_mps: float = 0.4) -> Course:
    """The course along y = A sin(2π x/λ) of the paper's path (A = 0.5 m, λ = 10/3 m)."""
    k = 2.0 * math.pi * 0.5 / (10.0 / 3.0)  # peak slope: ±43° of course
    w = 2.0 * math.pi * speed_mps / (10.0 / 3.0)

    def course(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = np.cos(w * t)
        return np.arctan(k * c), -k * w * np.sin(w * t) / (1.0 + (k * c) ** 2)

    return course


def circle_course(start_rad: float, rate_radps: float) -> Course:
    def course(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return start_rad + rate_radps * t, np.full_like(t, rate_radps)

    return course


def swim(
    seconds: float,
    course: Course,
    speed_mps: float = 0.4,
    wiggle_deg: float = 5.0,
    wiggle_hz: float = 0.6,
) -> Truth:
    """A kinematic swim: the body origin moves along the course χ at a speed with a 1.2 Hz
    thrust ripple, while the body heading ψ = χ + a gait wiggle at 0.6 Hz (so the body
    slips sideways by the wiggle: v = −U sin(ψ − χ)). Integrated on a 1 ms grid."""
    fine = np.arange(0.0, seconds + 1e-9, 1e-3)
    chi, _ = course(fine)
    speed = speed_mps + 0.03 * np.sin(2.0 * math.pi * 2.0 * wiggle_hz * fine)
    vn, ve = speed * np.cos(chi), speed * np.sin(chi)
    x = 1.0 + np.concatenate(([0.0], np.cumsum(0.5 * (vn[1:] + vn[:-1]) * 1e-3)))
    y = 1.0 + np.concatenate(([0.0], np.cumsum(0.5 * (ve[1:] + ve[:-1]) * 1e-3)))
    step = DT_US // 1000
    t = fine[::step]
    chi_t, chi_rate = course(t)
    a = math.radians(wiggle_deg)
    wiggle_w = 2.0 * math.pi * wiggle_hz
    psi = chi_t + a * np.sin(wiggle_w * t)
    r = chi_rate + a * wiggle_w * np.cos(wiggle_w * t)
    return Truth(
        time_usec=np.arange(len(t), dtype=np.int64) * DT_US,
        x_m=x[::step],
        y_m=y[::step],
        psi_rad=np.remainder(psi + math.pi, 2.0 * math.pi) - math.pi,
        r_radps=r,
    )


@dataclass(frozen=True)
class Stream:
    frames: list[SensorFrame]
    outlier: list[bool]  # per frame: its fix is an outlier
    fixes: np.ndarray  # (n_fixes, 2) the fixes sent (NaN rows for dropped ones)
    fix_truth: np.ndarray  # (n_fixes, 2) truth at the fix times


def sensor_stream(
    truth: Truth,
    seed: int = 1,
    outlier_fraction: float = 0.0,
    dropout_s: tuple[float, float] | None = None,
    burst_after_dropout: int = 0,
    fix_age_ticks: int = 0,
) -> Stream:
    """GPS σ = 0.1 m at 5 Hz, compass and gyro with noise and bias. The same seed gives
    the same noise whatever the options: every variate is drawn for every sample.

    Outliers are 2–5 m in a uniformly random direction. ``burst_after_dropout`` makes the
    first fixes after the dropout outliers. ``fix_age_ticks`` delivers each fix that many
    ticks after it was taken (receiver latency)."""
    rng = np.random.default_rng(seed)
    frames, outlier, fixes, fix_truth = [], [], [], []
    after_dropout = 0
    pending: PositionFix | None = None
    for k, t_us in enumerate(truth.time_usec.tolist()):
        t_s = t_us * 1e-6
        n_gyro, n_compass = rng.standard_normal(2)
        fix = None
        is_outlier = False
        if k % GPS_EVERY == 0:
            noise = rng.standard_normal(2)
            u_out, u_size, u_dir = rng.random(3)
            fx = truth.x_m[k] + GPS_SIGMA_M * noise[0]
            fy = truth.y_m[k] + GPS_SIGMA_M * noise[1]
            dropped = dropout_s is not None and dropout_s[0] <= t_s < dropout_s[1]
            if dropout_s is not None and t_s >= dropout_s[1]:
                after_dropout += 1
            is_outlier = u_out < outlier_fraction or 0 < after_dropout <= burst_after_dropout
            if is_outlier:
                size, direction = 2.0 + 3.0 * u_size, 2.0 * math.pi * u_dir
                fx += size * math.cos(direction)
                fy += size * math.sin(direction)
            fix_truth.append((truth.x_m[k], truth.y_m[k]))
            if dropped:
                fixes.append((math.nan, math.nan))
            else:
                fixes.append((fx, fy))
                fix = PositionFix(t_us, fx, fy)
        if fix_age_ticks:
            if k % GPS_EVERY == fix_age_ticks:
                fix, pending = pending, None
            else:
                pending = fix if fix is not None else pending
                fix = None
        gyro = truth.r_radps[k] + GYRO_BIAS_RADPS + GYRO_SIGMA_RADPS * n_gyro
        compass = truth.psi_rad[k] + COMPASS_BIAS_RAD + COMPASS_SIGMA_RAD * n_compass
        compass = math.remainder(compass, 2.0 * math.pi)
        frames.append(SensorFrame(t_us, float(gyro), compass, fix))
        outlier.append(is_outlier)
    return Stream(frames, outlier, np.array(fixes), np.array(fix_truth))


@dataclass(frozen=True)
class Track:
    x_m: np.ndarray
    y_m: np.ndarray
    psi_rad: np.ndarray
    valid: np.ndarray
    sigma_x_m: np.ndarray
    sigma_y_m: np.ndarray
    pos_sigma_m: np.ndarray
    vn_mps: np.ndarray
    ve_mps: np.ndarray


def run(frames: list[SensorFrame], ekf: EkfEstimator | None = None) -> tuple[EkfEstimator, Track]:
    ekf = ekf if ekf is not None else EkfEstimator()
    rows = []
    for k, frame in enumerate(frames):
        nav = ekf.update(frame, 0.0 if k == 0 else DT_S)
        sigma = ekf.estimate.sigma
        health = ekf.health
        row = (nav.x_m, nav.y_m, nav.psi_rad, nav.valid, sigma[Ix.X], sigma[Ix.Y])
        rows.append((*row, health.pos_sigma_m, nav.vn_mps, nav.ve_mps))
    a = np.array(rows, dtype=float)
    return ekf, Track(a[:, 0], a[:, 1], a[:, 2], a[:, 3] > 0.5, *a[:, 4:].T)


def position_error(track: Track, truth: Truth) -> np.ndarray:
    return np.hypot(track.x_m - truth.x_m, track.y_m - truth.y_m)


def heading_error(track: Track, truth: Truth) -> np.ndarray:
    return np.remainder(track.psi_rad - truth.psi_rad + math.pi, 2.0 * math.pi) - math.pi


def rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


@pytest.fixture(scope="module")
def sine_truth() -> Truth:
    return swim(60.0, sine_course())


@pytest.fixture(scope="module")
def baseline(sine_truth: Truth) -> tuple[Stream, EkfEstimator, Track]:
    stream = sensor_stream(sine_truth, seed=1)
    ekf, track = run(stream.frames)
    return stream, ekf, track


# -- models -----------------------------------------------------------------------------
def random_states(n: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    lo = np.array([-10.0, -10.0, -math.pi, -0.2, -0.3, -2.0, -0.02])
    hi = np.array([10.0, 10.0, math.pi, 0.8, 0.3, 2.0, 0.02])
    return [rng.uniform(lo, hi).reshape(-1, 1) for _ in range(n)]


def numeric_jacobian(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray) -> np.ndarray:
    eps = 1e-6
    cols = []
    for i in range(len(x)):
        dx = np.zeros_like(x)
        dx[i, 0] = eps
        cols.append(((f(x + dx) - f(x - dx)) / (2.0 * eps))[:, 0])
    return np.stack(cols, axis=1)


def unwrapped_process(x: np.ndarray, dt: float) -> np.ndarray:
    out = process_model(x, dt)  # ψ wrapped: undo it so that differences are smooth
    out[Ix.PSI, 0] = float(x[Ix.PSI, 0]) + dt * float(x[Ix.R, 0])
    return out


@pytest.mark.parametrize("dt", [0.0, 0.02, 0.05, 0.5])
def test_process_jacobian_matches_finite_differences(dt: float) -> None:
    for x in random_states(20, seed=11):
        numeric = numeric_jacobian(lambda s: unwrapped_process(s, dt), x)
        assert process_jacobian(x, dt) == pytest.approx(numeric, abs=1e-7)


@pytest.mark.parametrize("age", [0.0, 0.2])
def test_measurement_jacobians_match_finite_differences(age: float) -> None:
    for x in random_states(20, seed=12):
        assert gps_jacobian(x, age) == pytest.approx(
            numeric_jacobian(lambda s: gps_model(s, age), x), abs=1e-7
        )
        assert heading_jacobian(x) == pytest.approx(numeric_jacobian(heading_model, x), abs=1e-7)
        assert gyro_jacobian(x) == pytest.approx(numeric_jacobian(gyro_model, x), abs=1e-7)


def test_process_model_follows_a_steady_turn_exactly_enough() -> None:
    # Given a vehicle on a 0.4 m/s, 0.6 rad/s turn, when it is predicted for 10 s at 50 Hz
    x = np.zeros((N_STATES, 1))
    x[Ix.U, 0], x[Ix.R, 0] = 0.4, 0.6
    for _ in range(500):
        x = process_model(x, 0.02)
    # then it lies on the exact circle (the midpoint heading leaves no Euler drift)
    radius = 0.4 / 0.6
    exact = (radius * math.sin(6.0), radius * (1.0 - math.cos(6.0)))
    assert math.hypot(x[Ix.X, 0] - exact[0], x[Ix.Y, 0] - exact[1]) < 1e-3


@pytest.mark.parametrize(
    ("z", "h", "expected"),
    [
        (math.pi - 0.01, -math.pi + 0.01, -0.02),
        (-math.pi + 0.01, math.pi - 0.01, 0.02),
        (math.pi, 0.0, math.pi),  # half-open: +π, never −π
        (0.0, math.pi, math.pi),
        (3.0, -3.0, 6.0 - 2.0 * math.pi),
        (0.3, 0.1, 0.2),
    ],
)
def test_heading_residual_is_wrapped_to_minus_pi_pi(z: float, h: float, expected: float) -> None:
    y = heading_residual(np.array([[z]]), np.array([[h]]))
    assert y.shape == (1, 1)
    assert float(y[0, 0]) == pytest.approx(expected, abs=1e-12)
    assert -math.pi < float(y[0, 0]) <= math.pi


def test_heading_is_tracked_through_the_wrap_at_plus_minus_pi() -> None:
    # Given a circle swim that starts just short of south (ψ = π) and crosses ±π 4 times
    truth = swim(40.0, circle_course(math.pi - 0.3, 0.6), wiggle_deg=3.0)
    ekf, track = run(sensor_stream(truth, seed=2).frames)
    # then the heading estimate stays within a few degrees and always in (−π, π]
    err = heading_error(track, truth)
    assert np.degrees(np.abs(err)).max() < 4.0
    assert np.all((track.psi_rad > -math.pi) & (track.psi_rad <= math.pi))
    assert ekf.health.healthy and ekf.health.heading.rejected == 0
    assert rms(position_error(track, truth)[truth.time_usec >= SETTLE_S * 1e6]) < 0.1


@pytest.mark.parametrize("k", [2.0, 3.0, 4.0, 5.0])
def test_gate_thresholds_are_chi_square_quantiles_of_the_scalar_tail(k: float) -> None:
    p = math.erfc(k / math.sqrt(2.0))
    assert gate_threshold(k, 1) == pytest.approx(chi2.ppf(1.0 - p, 1), rel=1e-9)
    assert gate_threshold(k, 2) == pytest.approx(chi2.ppf(1.0 - p, 2), rel=1e-6)
    with pytest.raises(ValueError):
        gate_threshold(k, 3)


# -- configuration ------------------------------------------------------------------------
def test_default_parameters_give_the_default_config() -> None:
    # the parameter table and EkfConfig's defaults describe the same filter
    assert ekf_config(new_param_store().values()) == pytest.approx(EkfConfig())
    cfg = new_param_store().values()
    assert ekf_config(cfg).heading_sigma_rad == pytest.approx(math.radians(1.1))


def test_incoherent_ekf_config_is_refused() -> None:
    with pytest.raises(ValueError, match="gps_sigma_m"):
        EkfConfig(gps_sigma_m=0.0)
    with pytest.raises(ValueError, match="q_gyro_bias"):
        EkfConfig(q_gyro_bias=math.nan)
    assert not new_param_store().set("EKF_GATE", 0.5).ok


def test_ekf_is_an_estimator_the_controller_can_tick_with() -> None:
    ekf = EkfEstimator()
    estimator: Estimator = ekf
    ctrl = Controller(estimator=estimator)
    truth = swim(2.0, sine_course())
    for frame in sensor_stream(truth).frames:
        ctrl.tick(frame)
    assert ctrl.last is not None and ctrl.last.nav.valid
    assert ctrl.last.nav.x_m == pytest.approx(truth.x_m[-1], abs=0.3)


# -- initialisation, inputs, dt -------------------------------------------------------------
def test_nav_is_invalid_until_a_first_fix_and_heading() -> None:
    ekf = EkfEstimator()
    # heading and gyro but no fix: not initialised
    assert not ekf.update(SensorFrame(0, 0.0, 0.5), 0.0).valid
    # a fix but the compass invalid: still not
    assert not ekf.update(SensorFrame(20_000, 0.0, math.nan, PositionFix(20_000, 3, 4)), DT_S).valid
    assert not ekf.health.initialised and ekf.health.healthy
    # both: valid, at the fix and the heading
    nav = ekf.update(SensorFrame(40_000, 0.01, 0.5, PositionFix(40_000, 3.0, 4.0)), DT_S)
    assert nav.valid and (nav.x_m, nav.y_m, nav.psi_rad) == (3.0, 4.0, 0.5)
    assert nav.r_radps == pytest.approx(0.01)
    assert ekf.health.initialised and ekf.health.pos_sigma_m == pytest.approx(GPS_SIGMA_M)


def start(ekf: EkfEstimator | None = None) -> EkfEstimator:
    ekf = ekf if ekf is not None else EkfEstimator()
    ekf.update(SensorFrame(0, 0.0, 0.0, PositionFix(0, 1.0, 1.0)), 0.0)
    return ekf


def test_dt_zero_predicts_nothing() -> None:
    ekf = start()
    x, p = ekf.kf.x.copy(), ekf.kf.P.copy()
    # when a frame with nothing valid in it arrives with dt = 0
    nav = ekf.update(SensorFrame(20_000, math.nan, math.nan), 0.0)
    # then neither the state nor its covariance moved, and the estimate stays valid
    assert np.array_equal(ekf.kf.x, x) and np.array_equal(ekf.kf.P, p)
    assert nav.valid and ekf.health.healthy and ekf.health.bad_dt == 0
    # and with measurements and dt = 0 it only fuses (P shrinks, stays finite)
    ekf.update(SensorFrame(40_000, 0.0, 0.0), 0.0)
    assert np.isfinite(ekf.kf.P).all() and np.trace(ekf.kf.P) < np.trace(p)


def test_a_repeated_frame_is_predicted_over_but_not_fused_twice() -> None:
    # Given a real-time run that ticks twice on the same (latest) sample
    ekf = start()
    frame = SensorFrame(20_000, 0.0, 0.0, PositionFix(20_000, 1.0, 1.0))
    ekf.update(frame, DT_S)
    accepted = (ekf.health.gyro.accepted, ekf.health.heading.accepted, ekf.health.gps.accepted)
    p = ekf.kf.P.copy()
    ekf.update(frame, DT_S)
    # then time advanced (P grew) but no sample was counted or fused again
    h = ekf.health
    assert (h.gyro.accepted, h.heading.accepted, h.gps.accepted) == accepted
    assert h.repeated_frames == 1 and h.gps.invalid == 1
    assert np.trace(ekf.kf.P) > np.trace(p)


@pytest.mark.parametrize("dt", [math.nan, math.inf, -0.02])
def test_bad_dt_is_counted_and_not_predicted(dt: float) -> None:
    ekf = start()
    p = ekf.kf.P.copy()
    ekf.update(SensorFrame(20_000, math.nan, math.nan), dt)
    assert ekf.health.bad_dt == 1 and np.array_equal(ekf.kf.P, p) and ekf.health.healthy


def test_nan_inputs_are_skipped_counted_and_never_reach_the_state() -> None:
    # Given a running filter, when each sensor in turn delivers NaN
    ekf = start()
    t = 0
    for k in range(1, 301):
        t += DT_US
        gyro = math.nan if k % 3 == 0 else 0.0
        heading = math.nan if k % 5 == 0 else 0.0
        fix = None
        if k % GPS_EVERY == 0:
            fix = PositionFix(t, math.nan if k % 20 == 0 else 1.0, 1.0)
        ekf.update(SensorFrame(t, gyro, heading, fix), DT_S)
    # then the state is finite and still valid, and every NaN was counted per type
    h = ekf.health
    assert np.isfinite(ekf.kf.x).all() and h.healthy and ekf.valid
    assert (h.gyro.invalid, h.heading.invalid, h.gps.invalid) == (100, 60, 15)
    assert h.gps.accepted == 1 + 15  # the initial fix and the finite ones


def test_stale_and_repeated_fixes_are_not_fused() -> None:
    ekf = start()
    ekf.update(SensorFrame(20_000, 0.0, 0.0, PositionFix(0, 1.0, 1.0)), DT_S)  # repeat
    ekf.update(SensorFrame(1_000_000, 0.0, 0.0, PositionFix(400_000, 1.0, 1.0)), DT_S)  # 0.6 s old
    assert ekf.health.gps.invalid == 2 and ekf.health.gps.accepted == 1


def test_fix_latency_is_compensated(sine_truth: Truth) -> None:
    # Given fixes delivered 0.18 s after they were taken (9 ticks)
    late = sensor_stream(sine_truth, seed=1, fix_age_ticks=9)
    _, track = run(late.frames)
    settled = sine_truth.time_usec >= SETTLE_S * 1e6
    vx, vy = np.gradient(sine_truth.x_m), np.gradient(sine_truth.y_m)
    dx, dy = track.x_m - sine_truth.x_m, track.y_m - sine_truth.y_m
    along = ((dx * vx + dy * vy) / np.hypot(vx, vy))[settled]
    # then there is no lag along the track (uncompensated, 0.4 m/s × 0.18 s gives ≈ −6 cm)
    assert abs(float(along.mean())) < 0.025
    assert rms(position_error(track, sine_truth)[settled]) < 0.075


# -- accuracy -------------------------------------------------------------------------------
def test_position_rms_is_clearly_below_the_gps_noise(
    sine_truth: Truth, baseline: tuple[Stream, EkfEstimator, Track]
) -> None:
    stream, ekf, track = baseline
    settled = sine_truth.time_usec >= SETTLE_S * 1e6
    err = position_error(track, sine_truth)[settled]
    raw = np.hypot(*(stream.fixes - stream.fix_truth).T)
    hdg = np.degrees(heading_error(track, sine_truth)[settled])
    print(
        f"\nsine swim 60 s: position RMS {rms(err):.3f} m (max {err.max():.3f}), raw fixes "
        f"{rms(raw):.3f} m; heading RMS {rms(hdg):.2f}° (max {np.abs(hdg).max():.2f}°, "
        f"compass bias {math.degrees(COMPASS_BIAS_RAD):.1f}°)"
    )
    assert track.valid.all()
    # the raw fixes' radial RMS is σ√2 = 0.141 m; the estimate is well under σ itself
    assert rms(err) < 0.6 * rms(raw) and rms(err) < GPS_SIGMA_M
    assert err.max() < 2.5 * GPS_SIGMA_M
    # heading: the unobservable compass bias plus a fraction of a degree
    assert rms(hdg) < 1.5 and np.abs(hdg).max() < 2.5
    # the filter's 1σ is honest: ~all errors per axis inside 3σ
    ex = np.abs(track.x_m - sine_truth.x_m)[settled] / track.sigma_x_m[settled]
    ey = np.abs(track.y_m - sine_truth.y_m)[settled] / track.sigma_y_m[settled]
    assert np.mean(ex < 3.0) > 0.97 and np.mean(ey < 3.0) > 0.97
    h = ekf.health
    assert h.healthy and h.gps.rejected == 0 and h.heading.rejected == 0
    est = ekf.estimate
    assert est.gyro_bias_radps == pytest.approx(GYRO_BIAS_RADPS, abs=0.002)
    # the velocity over ground that LOCAL_POSITION_NED reports
    assert (track.vn_mps[-1], track.ve_mps[-1]) == (est.vn_mps, est.ve_mps)
    speed = np.hypot(track.vn_mps, track.ve_mps)[settled]
    assert np.abs(speed - 0.4).max() < 0.1


def test_covariance_stays_symmetric_positive_definite_over_a_long_run() -> None:
    # Given 3 min of swimming with outliers and a dropout
    truth = swim(180.0, sine_course())
    frames = sensor_stream(truth, seed=4, outlier_fraction=0.05, dropout_s=(60.0, 70.0)).frames
    ekf = EkfEstimator()
    min_eig = math.inf
    for k, frame in enumerate(frames):
        ekf.update(frame, 0.0 if k == 0 else DT_S)
        if k % 5 == 0:
            p = ekf.kf.P
            assert np.array_equal(p, p.T)
            min_eig = min(min_eig, float(np.linalg.eigvalsh(p)[0]))
    # then P stayed symmetric and positive definite throughout
    assert min_eig > 0.0
    assert ekf.health.healthy


def test_outliers_are_rejected_counted_and_barely_move_the_track(
    sine_truth: Truth, baseline: tuple[Stream, EkfEstimator, Track]
) -> None:
    # Given the same noise as the baseline, with 5 % of the fixes 2–5 m off
    _, _, clean = baseline
    stream = sensor_stream(sine_truth, seed=1, outlier_fraction=0.05)
    n_outliers = sum(stream.outlier)
    ekf, track = run(stream.frames)
    shift = np.hypot(track.x_m - clean.x_m, track.y_m - clean.y_m)
    err = position_error(track, sine_truth)[sine_truth.time_usec >= SETTLE_S * 1e6]
    print(
        f"\n{n_outliers} outliers of 2–5 m in 301 fixes: {ekf.health.gps.rejected} rejected; "
        f"track moved by {rms(shift) * 100:.1f} cm RMS, {shift.max() * 100:.1f} cm at most; "
        f"position RMS {rms(err):.3f} m"
    )
    # then every outlier, and no good fix, was rejected
    assert n_outliers >= 10
    assert ekf.health.gps.rejected == n_outliers
    # and the track moved by a few centimetres at most (only the fixes' absence shows)
    assert shift.max() < 0.1 and rms(shift) < 0.03
    assert ekf.health.healthy and ekf.health.gps.test_ratio < 1.0


def test_gps_dropout_is_dead_reckoned_and_the_filter_reconverges(sine_truth: Truth) -> None:
    # Given a 10 s GPS dropout mid-run
    stream = sensor_stream(sine_truth, seed=1, dropout_s=(30.0, 40.0))
    ekf, track = run(stream.frames)
    t = sine_truth.time_usec * 1e-6
    err = position_error(track, sine_truth)
    during = (t >= 30.0) & (t < 40.0)
    # then the estimate stays valid while its uncertainty grows monotonically
    assert track.valid[during].all()
    assert np.all(np.diff(track.pos_sigma_m[during]) > 0.0)
    end = int(np.flatnonzero(during)[-1])
    print(
        f"\n10 s dropout: error at its end {err[end]:.3f} m (1σ {track.pos_sigma_m[end]:.3f} m); "
        + ", ".join(
            f"{n} fix{'es' if n > 1 else ''} after: {err[end + 1 + (n - 1) * GPS_EVERY]:.3f} m"
            for n in (1, 2, 3, 5)
        )
    )
    assert err[during].max() < 0.5
    assert err[end] < 3.0 * track.pos_sigma_m[end]  # the covariance was honest
    # and within a few fixes the error is back to the level of normal operation
    after_3 = end + 1 + 2 * GPS_EVERY
    assert err[after_3 : after_3 + 5 * GPS_EVERY].max() < 0.15
    assert track.pos_sigma_m[after_3] < GPS_SIGMA_M
    assert ekf.health.healthy and ekf.health.gps.rejected == 0


def test_an_outlier_burst_at_the_end_of_a_dropout_is_not_taken_for_the_position(
    sine_truth: Truth,
) -> None:
    # Given a 10 s dropout whose first three fixes after it are 2–5 m outliers: the gate is
    # then wide enough (1σ ≈ 0.9 m) to let them in
    stream = sensor_stream(sine_truth, seed=1, dropout_s=(30.0, 40.0), burst_after_dropout=3)
    ekf, track = run(stream.frames)
    t = sine_truth.time_usec * 1e-6
    err = position_error(track, sine_truth)
    # then no outlier pulled the estimate (a second fix must confirm the first) ...
    assert err[(t >= 40.0) & (t < 42.0)].max() < 0.5
    assert ekf.health.gps_unconfirmed >= 2
    # ... and the first good pair brings it back
    assert err[(t >= 42.0) & (t < 45.0)].max() < 0.15


# -- divergence -----------------------------------------------------------------------------
def test_nan_in_the_state_is_divergence_latched_until_reset() -> None:
    ekf = start()
    ekf.kf.x[Ix.U, 0] = math.nan  # e.g. a numerical fault
    nav = ekf.update(SensorFrame(20_000, 0.0, 0.0), DT_S)
    assert not nav.valid
    assert not ekf.health.healthy and "non-finite" in ekf.health.reason
    # latched: good frames do not revive it
    nav = ekf.update(SensorFrame(40_000, 0.0, 0.0, PositionFix(40_000, 1.0, 1.0)), DT_S)
    assert not nav.valid and ekf.health.divergences == 1
    # reset() starts afresh from the next fix and heading
    ekf.reset()
    assert ekf.health.healthy and not ekf.health.initialised
    assert ekf.update(SensorFrame(60_000, 0.0, 0.0, PositionFix(60_000, 1.0, 1.0)), DT_S).valid
    assert ekf.health.divergences == 1


def test_covariance_that_is_not_positive_definite_is_divergence() -> None:
    ekf = start()
    ekf.kf.P[Ix.X, Ix.Y] = ekf.kf.P[Ix.Y, Ix.X] = 1.0  # |ρ| > 1
    ekf.update(SensorFrame(20_000, 0.0, 0.0, PositionFix(20_000, 1.0, 1.0)), DT_S)
    assert not ekf.health.healthy and "positive definite" in ekf.health.reason


def test_losing_both_heading_sensors_raises_heading_uncertainty() -> None:
    ekf = start()
    t, reason_at = 0, None
    for k in range(1, 1000):
        t += DT_US
        ekf.update(SensorFrame(t, math.nan, math.nan), DT_S)
        if not ekf.health.healthy:
            reason_at = k * DT_S
            break
    assert reason_at is not None and reason_at < 10.0
    assert "heading uncertainty" in ekf.health.reason


def test_a_long_gps_loss_raises_position_uncertainty() -> None:
    # Given a swim whose GPS never comes back
    truth = swim(60.0, sine_course())
    ekf, track = run(sensor_stream(truth, dropout_s=(10.0, 1e9)).frames)
    assert not ekf.health.healthy and "position uncertainty" in ekf.health.reason
    t_fail = truth.time_usec[np.argmin(track.valid[1:]) + 1] * 1e-6 - 10.0
    # after well over the 10 s dropout it must ride through, and well before a minute
    assert 12.0 < t_fail < 40.0


def test_gps_rejected_for_the_timeout_is_divergence() -> None:
    # Given fixes that jump by 5 m and stay there (the filter cannot follow through the gate)
    truth = swim(30.0, sine_course())
    frames = []
    for f in sensor_stream(truth).frames:
        if f.fix is not None and f.time_usec >= 10_000_000:
            f = SensorFrame(
                f.time_usec,
                f.gyro_z_radps,
                f.heading_rad,
                PositionFix(f.time_usec, f.fix.x_m + 5.0, f.fix.y_m),
            )
        frames.append(f)
    ekf, track = run(frames)
    h = ekf.health
    assert not h.healthy and h.reason.startswith("gps: every sample rejected for 5.")
    t = truth.time_usec * 1e-6
    assert track.valid[t < 15.0].all() and not track.valid[t > 15.5].any()


# -- on the plant's own sensors -------------------------------------------------------------
def test_on_the_plants_own_sensor_stream() -> None:
    """sitl_plant driven open-loop by its gait (turning at a 15° yaw offset, open water),
    its SensorModel's HIL frames mapped to SensorFrames here, against the plant's truth."""
    from sitl_plant.gait import Gait, gait_pwm_us
    from sitl_plant.plant import Plant, PlantConfig
    from sitl_plant.sensors import SensorConfig, SensorSample
    from sitl_plant.world import WorldConfig

    def to_frame(s: SensorSample) -> SensorFrame:
        mx, my, _ = s.mag_gauss
        fix = None
        if s.gps is not None:  # a dropout arrives as valid = False with NaN coordinates
            fix = PositionFix(s.gps.time_usec, s.gps.x_m, s.gps.y_m)
        return SensorFrame(s.time_usec, s.gyro_radps[2], math.atan2(-my, mx), fix)

    def fly(sensors: SensorConfig) -> tuple[EkfEstimator, np.ndarray]:
        plant = Plant(PlantConfig(world=WorldConfig.open_water(), sensors=sensors), seed=3)
        gait = Gait(yaw_offset_deg=15.0)
        ekf = EkfEstimator()
        ekf.update(to_frame(plant.sample()), 0.0)
        rows = []
        for k in range(2000):  # 40 s
            nav = ekf.update(to_frame(plant.step(gait_pwm_us(gait, k * DT_S))), DT_S)
            tr = plant.truth()
            psi_err = math.remainder(nav.psi_rad - tr.psi_rad, 2 * math.pi)
            rows.append((tr.t_s, nav.x_m - tr.x_m, nav.y_m - tr.y_m, psi_err))
        return ekf, np.array(rows)

    ekf, a = fly(SensorConfig())
    settled = a[:, 0] >= SETTLE_S
    err = np.hypot(a[settled, 1], a[settled, 2])
    hdg = np.degrees(a[settled, 3])
    print(
        f"\nplant, 40 s turning: position RMS {rms(err):.3f} m (max {err.max():.3f}); "
        f"heading RMS {rms(hdg):.2f}° (max {np.abs(hdg).max():.2f}°)"
    )
    assert ekf.health.healthy and np.isfinite(a).all()
    assert rms(err) < GPS_SIGMA_M and err.max() < 0.25
    assert np.abs(hdg).max() < 5.0  # the hard-iron error varies with heading

    # the same with a 10 s dropout and the plant's outlier bursts (σ = 3 m, 1 s long)
    windows = SensorConfig(gps_dropout_windows_s=((20.0, 30.0),), gps_outlier_rate_hz=0.1)
    ekf, a = fly(windows)
    t = a[:, 0]
    err = np.hypot(a[:, 1], a[:, 2])
    end = int(np.flatnonzero(t < 30.0)[-1])
    print(
        f"plant, dropout 20–30 s + outlier bursts: error at dropout end {err[end]:.3f} m, "
        f"max after {err[t > 30.0].max():.3f} m, RMS after 32 s {rms(err[t > 32.0]):.3f} m; "
        f"gps rejected {ekf.health.gps.rejected}, unconfirmed {ekf.health.gps_unconfirmed}"
    )
    assert ekf.health.healthy and ekf.health.gps.rejected > 0
    assert err[t > 30.0].max() < 0.6 and rms(err[t > 32.0]) < GPS_SIGMA_M


def test_predict_and_update_give_filterpys_bit_for_bit() -> None:
    """PlanarEKF's predict, innovate and update_with are filterpy's predict and update
    without their overhead, into the filter's own arrays: same state, same covariance, to
    the last bit, for random states, covariances and measurements, one filter kept through
    predictions and updates of both sizes in turn (as the estimator uses it)."""
    from filterpy.kalman import ExtendedKalmanFilter

    from firmware_py.ekf import PlanarEKF

    rng = np.random.default_rng(1)
    ours, theirs = PlanarEKF(), PlanarEKF()
    for i in range(600):
        dim = 1 + i % 2
        a = rng.normal(size=(7, 7))
        p = a @ a.T + 0.1 * np.eye(7)
        x = rng.normal(size=(7, 1))
        f = np.eye(7) + 0.1 * rng.normal(size=(7, 7))
        q = np.diag(rng.uniform(1e-6, 1e-2, size=7))
        for kf in (ours, theirs):
            kf.x, kf.P, kf.F, kf.Q, kf.dt_s = x.copy(), p.copy(), f.copy(), q.copy(), 0.02
        ours.predict()
        ExtendedKalmanFilter.predict(theirs)
        assert np.array_equal(ours.x, theirs.x) and np.array_equal(ours.P, theirs.P)
        assert np.array_equal(ours.P_prior, theirs.P_prior)
        h = rng.normal(size=(dim, 7))
        r = np.diag(rng.uniform(1e-4, 1e-1, size=dim))
        z = rng.normal(size=(dim, 1))
        hx = h @ ours.x
        ours.innovate(z, h, hx, r, np.subtract)
        ours.update_with(h, r)
        theirs.update(z, lambda _x, h=h: h, lambda _x, hx=hx: hx, R=r, residual=np.subtract)
        assert np.array_equal(ours.x, theirs.x)
        assert np.array_equal(ours.P, theirs.P)
        assert np.array_equal(ours.K, theirs.K) and np.array_equal(ours.y, theirs.y)
        assert np.array_equal(ours.x_post, theirs.x_post)


# -- re-admitting a compass the estimate fell behind ----------------------------------------
def still_then_compass(offsets_rad: Callable[[int], float], seconds: float) -> EkfEstimator:
    """5 s at rest on heading 0 (the filter grows sure of it), then ``seconds`` with the
    compass at ``offsets_rad(k)`` for sample k, the gyro still reading 0."""
    ekf = start()
    t = 0
    for k in range(round((5.0 + seconds) / DT_S)):
        t += DT_US
        late = k * DT_S >= 5.0
        heading = offsets_rad(k) if late else 0.0
        fix = PositionFix(t, 1.0, 1.0) if k % 5 == 0 else None
        ekf.update(SensorFrame(t, 0.0, heading, fix), DT_S)
    return ekf


def test_a_compass_consistently_off_is_let_in_again_not_called_divergence() -> None:
    # Given an estimate 15° behind a compass that agrees with itself (as after a fast turn)
    ekf = still_then_compass(lambda k: math.radians(15.0), 8.0)
    # then after READMIT_AFTER_S the compass is fused again: healthy, on the compass's heading
    h = ekf.health
    assert h.healthy and h.heading_readmits == 1, h.reason
    assert ekf.estimate.psi_rad == pytest.approx(math.radians(15.0), abs=math.radians(0.5))
    assert h.heading.rejected == pytest.approx(READMIT_AFTER_S / DT_S, abs=2)


def test_a_scattered_compass_stays_rejected_and_ends_in_divergence() -> None:
    # Given compass samples far off and scattered (±20°, alternating): not one heading
    ekf = still_then_compass(lambda k: math.radians(20.0 if k % 2 else -20.0), 8.0)
    h = ekf.health
    assert not h.healthy and h.reason.startswith("heading: every sample rejected for 5.")
    assert h.heading_readmits == 0
