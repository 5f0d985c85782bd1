"""The pressure (depth) sensor and the accelerometer (issue 25): the hydrostatic pressure
of the truth's depth with the MS5837-30BA's noise, resolution and rate, roll and pitch from
the gravity vector, their own random stream — and the whole chain to the firmware's frame
through HIL_SENSOR (sitl_plant/hil.py → firmware_py/hil.py)."""

import math

import numpy as np
import pytest

from firmware_py.hil import HilDecoder
from sitl_plant.hil import HilEncoder
from sitl_plant.sensors import SURFACE, DepthTruth, SensorConfig, SensorModel
from sitl_plant.state import TruthState

RHO_G_HPA_PER_M = 998.2 * 9.80665 / 100.0


def _truth(t_usec: int) -> TruthState:
    return TruthState(t_usec, t_usec * 1e-6, 3.0, 1.0, 0.7, 0.2, 0.0, 0.1, (0.0,) * 9, 0)


def _samples(depth: DepthTruth, seconds: float = 40.0, seed: int = 1) -> list:
    model = SensorModel(seed, SensorConfig())
    return [model.sample(_truth(k * 20_000), depth=depth) for k in range(round(seconds * 50))]


def test_the_depth_sensors_draw_from_their_own_stream() -> None:
    # Given one seed at the surface and 0.3 m down, level, sinking and pitching
    surface = _samples(SURFACE)
    deep = _samples(DepthTruth(depth_m=0.3, w_mps=0.05, q_radps=0.1))
    # then the GPS, gyro z and compass are the very same numbers: the planar runs unchanged
    for a, b in zip(surface, deep, strict=True):
        assert (a.gyro_radps[2], a.mag_gauss, a.gps) == (b.gyro_radps[2], b.mag_gauss, b.gps)
        assert a.gyro_radps[:2] == (0.0, 0.0)  # a planar body's gyro x, y: nothing drawn
    assert any(a.pressure != b.pressure for a, b in zip(surface, deep, strict=True))
    assert np.mean([b.gyro_radps[1] for b in deep]) == pytest.approx(0.1, abs=0.001)


@pytest.mark.parametrize("roll_deg, pitch_deg", [(30.0, 0.0), (-25.0, 15.0), (10.0, -40.0)])
def test_a_rolled_pitched_body_reads_its_true_heading(roll_deg: float, pitch_deg: float) -> None:
    # Given a body at ψ = 0.7 rad, rolled and pitched: its magnetometer sees R(φ, θ, ψ)ᵀ m_n
    roll, pitch = math.radians(roll_deg), math.radians(pitch_deg)
    encoder = HilEncoder(1)
    level = HilDecoder(lambda lat, lon: (0.0, 0.0), sysid=1)
    tilted = HilDecoder(lambda lat, lon: (0.0, 0.0), sysid=1, tilt_compensated=True)
    model = SensorModel(3, SensorConfig())
    depth = DepthTruth(depth_m=0.2, roll_rad=roll, pitch_rad=pitch)
    heading_level, heading_tilted = [], []
    for k in range(200):
        payload = encoder.sensors(model.sample(_truth(k * 20_000), depth=depth))
        heading_level += [f.heading_rad for f in level.decode(payload)]
        heading_tilted += [f.heading_rad for f in tilted.decode(payload)]
    # then the level compass is off by degrees, the tilt-compensated one reads ψ to within
    # its noise and bias (0.6°, 1°) and the accelerometer's roll and pitch noise (0.06°)
    error = np.degrees(np.array(heading_tilted) - 0.7)
    assert abs(error.mean()) < 2.0 and error.std() < 1.0
    assert abs(np.degrees(np.mean(heading_level) - 0.7)) > 3.0


def test_the_yaw_rate_of_a_rolled_body_is_the_euler_rate() -> None:
    from firmware_py.hil import euler_yaw_rate

    # a body rolled 30° turning at ψ̇ = 0.5 rad/s, level in pitch: q = ψ̇ sin φ, r = ψ̇ cos φ
    phi = math.radians(30.0)
    assert euler_yaw_rate((0.0, 0.5 * math.sin(phi), 0.5 * math.cos(phi)), phi, 0.0) == (
        pytest.approx(0.5)
    )
    assert euler_yaw_rate((0.3, 0.2, -0.4), 0.0, 0.0) == -0.4  # level: r, exactly


def test_pressure_is_hydrostatic_with_the_bar30s_noise_resolution_and_rate() -> None:
    samples = _samples(DepthTruth(depth_m=0.25), seconds=200.0)
    readings = [s.pressure for s in samples if s.pressure is not None]
    assert len(readings) == len(samples) // 2  # 25 Hz readings in 50 Hz frames
    p = np.array([r.abs_pressure_hpa for r in readings])
    expected = 1013.25 + RHO_G_HPA_PER_M * 0.25
    assert abs(p.mean() - expected) < 0.02  # hPa: 0.2 mm of water
    assert abs(p.std() - 0.2) < 0.02  # 0.2 mbar RMS, plus the 0.1 mbar step's 0.03
    steps = p / 0.1
    assert np.allclose(steps, np.round(steps), atol=1e-6)  # 0.1 mbar resolution
    depth = np.array([r.depth_m for r in readings])
    assert abs(depth.mean() - 0.25) < 2e-4 and readings[0].temperature_c == 20.0


def test_the_accelerometer_gives_roll_and_pitch() -> None:
    sample = _samples(DepthTruth(roll_rad=0.2, pitch_rad=-0.1), seconds=1.0)[0]
    ax, ay, az = sample.accel_mps2
    assert math.atan2(-ay, -az) == pytest.approx(0.2, abs=0.005)
    assert math.atan2(ax, math.hypot(ay, az)) == pytest.approx(-0.1, abs=0.005)


def test_the_firmware_reads_depth_roll_and_pitch_from_hil_sensor() -> None:
    encoder = HilEncoder(1)
    decoder = HilDecoder(lambda lat, lon: (0.0, 0.0), sysid=1)
    model = SensorModel(5, SensorConfig())
    truth = DepthTruth(depth_m=0.3, roll_rad=0.1, pitch_rad=0.05)
    frames = []
    for k in range(50):
        sample = model.sample(_truth(k * 20_000), depth=truth)
        frames += decoder.decode(encoder.sensors(sample))
    assert len(frames) == 50 and decoder.bad_packets == 0
    with_pressure = [f for f in frames if math.isfinite(f.pressure_hpa)]
    assert len(with_pressure) == 25  # the others say "no new reading" (bit 9 clear)
    depths = [(f.pressure_hpa - 1013.25) / RHO_G_HPA_PER_M for f in with_pressure]
    assert np.mean(depths) == pytest.approx(0.3, abs=0.002)
    assert all(f.pressure_temp_c == 20.0 for f in with_pressure)
    assert np.mean([f.roll_rad for f in frames]) == pytest.approx(0.1, abs=0.002)
    assert np.mean([f.pitch_rad for f in frames]) == pytest.approx(0.05, abs=0.002)


def test_the_truth_message_carries_depth_roll_and_pitch() -> None:
    from pymavlink.dialects.v20 import common as mavlink

    encoder = HilEncoder(1)
    level = encoder.truth(_truth(0))
    deep = encoder.truth(_truth(0), DepthTruth(depth_m=0.3, roll_rad=0.1, pitch_rad=0.2))
    parser = mavlink.MAVLink(None)
    msg_level, msg_deep = parser.parse_buffer(level + deep)
    assert (msg_level.attitude_quaternion[1], msg_level.attitude_quaternion[2]) == (0.0, 0.0)
    assert msg_level.alt == 488_000 and msg_deep.alt == 487_700
    w, x, y, z = msg_deep.attitude_quaternion
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(2 * (w * y - z * x))
    assert roll == pytest.approx(0.1, abs=1e-6) and pitch == pytest.approx(0.2, abs=1e-6)
