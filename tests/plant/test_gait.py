"""The open-loop gait: the paper's amplitudes, nominal pulses, and the phase-lag choice."""

import math

import numpy as np

from sitl_plant.gait import Gait, gait_angles_rad, gait_pwm_us, nominal_pwm_us
from sitl_plant.kinematics import joint_frames
from sitl_plant.plant import PlantConfig, plant_model

KM = plant_model(PlantConfig()).km


def test_paper_amplitudes_and_offsets() -> None:
    gait = Gait(yaw_offset_deg=30.0)
    th = np.array([gait_angles_rad(gait, t) for t in np.linspace(0, 1 / 0.6, 400)])
    np.testing.assert_allclose(np.degrees(th.max(axis=0))[4:7], [20, 40, 60], atol=0.05)
    np.testing.assert_allclose(np.degrees(th[:, [0, 2, 3]]), 30.0)
    assert np.all(th[:, [1, 7, 8]] == 0.0)


def test_nominal_pulses() -> None:
    np.testing.assert_array_equal(
        nominal_pwm_us(np.radians([0, 10, -90, 90, 0.04, 0, 0, 0, 0])),
        [1500, 1600, 600, 2400, 1500, 1500, 1500, 1500, 1500],
    )
    assert gait_pwm_us(Gait(), 0.0).dtype == np.float64


def _fluke_pitch_and_heave(lag: float) -> tuple[float, float]:
    gait = Gait(phase_lag_rad=lag)
    ts = np.linspace(0.0, 1.0 / gait.frequency_hz, 200, endpoint=False)
    frames, p_joint = joint_frames(np.array([gait_angles_rad(gait, t) for t in ts]), KM)
    pitch = np.arctan2(-frames[:, 7, 2, 0], frames[:, 7, 0, 0])  # leading edge up > 0
    heave = p_joint[:, 6, 2]
    phase = np.angle(np.fft.fft(pitch)[1] / np.fft.fft(heave)[1])
    return math.degrees(float(np.max(np.abs(pitch)))), math.degrees(float(phase))


def test_phase_lag_choice_feathers_the_fluke() -> None:
    amp_default, phase_default = _fluke_pitch_and_heave(Gait().phase_lag_rad)
    amp_cpg, _ = _fluke_pitch_and_heave(2 * math.pi / 8)
    assert abs(phase_default + 90.0) < 5.0  # pitch ~90° behind heave (z down)
    assert 50.0 < amp_default < 58.0
    assert amp_cpg > 95.0  # 2π/8 stacks the three joints to a paddle
