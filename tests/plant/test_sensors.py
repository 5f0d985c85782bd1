"""Stage 6 — sensors: rates, noise statistics, heading from the magnetometer, faults."""

import math

import numpy as np
import pytest

from sitl_plant.sensors import SensorConfig, SensorModel
from sitl_plant.state import TruthState


def _truth(t_usec: int, psi: float = 0.7, r: float = 0.1) -> TruthState:
    return TruthState(t_usec, t_usec * 1e-6, 3.0, 1.0, psi, 0.2, 0.0, r, (0.0,) * 9, 0)


def _stream(cfg: SensorConfig, seconds: float, seed: int = 1):
    model = SensorModel(seed, cfg)
    return model, [model.sample(_truth(k * 20_000)) for k in range(round(seconds * 50))]


def test_gps_at_5_hz_and_imu_at_every_frame() -> None:
    _, frames = _stream(SensorConfig(), 10.0)
    fixes = [f.gps for f in frames if f.gps is not None]
    assert len(frames) == 500 and len(fixes) == 50
    assert all(f.time_usec % 200_000 == 0 for f in fixes)


def test_noise_statistics() -> None:
    model, frames = _stream(SensorConfig(), 400.0)
    fixes = np.array([(f.gps.x_m, f.gps.y_m) for f in frames if f.gps is not None])
    err = fixes - np.array([3.0, 1.0])
    assert np.all(np.abs(err.std(axis=0) - 0.1) < 0.01)
    assert np.all(np.abs(err.mean(axis=0)) < 0.01)
    gyro = np.array([f.gyro_radps for f in frames])
    assert np.all(gyro[:, :2] == 0.0)
    assert abs(gyro[:, 2].mean() - (0.1 + model.gyro_bias_radps)) < 2e-4
    assert abs(gyro[:, 2].std() - 0.002) < 2e-4


def test_magnetometer_gives_the_heading() -> None:
    quiet = SensorConfig(mag_sigma_gauss=0.0, mag_bias_sigma_gauss=0.0)
    model = SensorModel(3, quiet)
    for k, psi in enumerate(np.linspace(-3.1, 3.1, 13)):
        mx, my, mz = model.sample(_truth(k * 20_000, psi=float(psi))).mag_gauss
        assert math.isclose(math.atan2(-my, mx), psi, abs_tol=1e-12)
        assert math.isclose(mz, 0.36)
    _, frames = _stream(SensorConfig(), 20.0)
    heading_err = [math.atan2(-f.mag_gauss[1], f.mag_gauss[0]) - 0.7 for f in frames]
    assert abs(float(np.mean(heading_err))) < math.radians(3)


def test_dropout_windows_invalidate_fixes() -> None:
    _, frames = _stream(SensorConfig(gps_dropout_windows_s=((2.0, 4.0),)), 6.0)
    fixes = [f.gps for f in frames if f.gps is not None]
    for fix in fixes:
        inside = 2.0 <= fix.time_usec * 1e-6 < 4.0
        assert fix.valid is (not inside)
        assert math.isnan(fix.x_m) is inside


def test_outlier_windows_give_large_valid_errors() -> None:
    cfg = SensorConfig(gps_outlier_windows_s=((0.0, 100.0),), gps_outlier_sigma_m=3.0)
    _, frames = _stream(cfg, 100.0)
    err = np.array([f.gps.x_m - 3.0 for f in frames if f.gps is not None])
    assert all(f.gps.valid for f in frames if f.gps is not None)
    assert 2.5 < err.std() < 3.5


def test_random_dropouts_cover_the_expected_fraction() -> None:
    cfg = SensorConfig(gps_dropout_rate_hz=0.05, gps_dropout_duration_s=2.0)
    _, frames = _stream(cfg, 2000.0)
    valid = [f.gps.valid for f in frames if f.gps is not None]
    lost = 1 - np.mean(valid)
    # renewal process: mean on-time 1/0.05 = 20 s, off-time 2 s (+ one period) → ~9–10 %
    assert 0.05 < lost < 0.16


def test_disabled_faults_do_not_change_the_clean_noise_stream() -> None:
    _, clean = _stream(SensorConfig(), 10.0, seed=5)
    _, faulty = _stream(SensorConfig(gps_dropout_windows_s=((4.0, 5.0),)), 10.0, seed=5)
    assert [f.gyro_radps for f in clean] == [f.gyro_radps for f in faulty]
    same = [a.gps == b.gps for a, b in zip(clean, faulty, strict=True) if a.gps is not None]
    assert sum(same) == len(same) - 5


def test_time_must_increase() -> None:
    model = SensorModel(0)
    model.sample(_truth(20_000))
    with pytest.raises(ValueError, match="increase"):
        model.sample(_truth(20_000))


def test_the_ideal_receiver_reports_the_antennas_velocity_and_draws_nothing_more() -> None:
    # truth: u = 0.2 m/s, v = 0 in the head frame at ψ = 0.7 (_truth)
    _, plain = _stream(SensorConfig(), 2.0, seed=3)
    _, with_velocity = _stream(SensorConfig(gps_velocity=True), 2.0, seed=3)
    for a, b in zip(plain, with_velocity, strict=True):
        assert a.gyro_radps == b.gyro_radps and a.mag_gauss == b.mag_gauss
        if a.gps is None:
            assert b.gps is None
            continue
        assert b.gps is not None
        assert (a.gps.x_m, a.gps.y_m) == (b.gps.x_m, b.gps.y_m)  # the same noise draws
        assert math.isnan(a.gps.vn_mps) and math.isnan(a.gps.ve_mps)  # none by default
        assert b.gps.vn_mps == pytest.approx(0.2 * math.cos(0.7), abs=1e-12)
        assert b.gps.ve_mps == pytest.approx(0.2 * math.sin(0.7), abs=1e-12)
    # the sway velocity counts too, rotated with the heading (v + starboard: east at ψ = 0)
    model = SensorModel(0, SensorConfig(gps_velocity=True))
    fix = model.sample(TruthState(0, 0.0, 3.0, 1.0, 0.0, 0.1, 0.05, 0.0, (0.0,) * 9, 0)).gps
    assert fix is not None and (fix.vn_mps, fix.ve_mps) == (0.1, 0.05)
