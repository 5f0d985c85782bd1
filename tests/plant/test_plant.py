"""plant.step edge cases, determinism across seeds, and the pool walls."""

import math
from dataclasses import replace

import numpy as np
import pytest

from sitl_plant import Gait, Plant, PlantConfig, PlantState, TruthState, gait_pwm_us, step
from sitl_plant.sensors import SensorConfig
from sitl_plant.world import WorldConfig

CFG = PlantConfig()
CENTRE = np.full(9, 1500.0)


def test_dt_zero_returns_the_same_state() -> None:
    s0 = PlantState.initial(u_mps=0.3)
    assert step(s0, np.full(9, 2000.0), 0.0, CFG) is s0


@pytest.mark.parametrize("dt", [-0.01, math.nan, math.inf])
def test_bad_dt_raises(dt: float) -> None:
    with pytest.raises(ValueError, match="dt_s"):
        step(PlantState.initial(), CENTRE, dt, CFG)


def test_nan_pwm_raises_even_with_dt_zero() -> None:
    pwm = CENTRE.copy()
    pwm[2] = math.nan
    with pytest.raises(ValueError, match="finite"):
        step(PlantState.initial(), pwm, 0.0, CFG)


def test_out_of_range_pwm_acts_as_the_limit() -> None:
    s0 = PlantState.initial()
    hi = step(s0, np.full(9, 9999.0), 0.02, CFG)
    at_limit = step(s0, np.full(9, 2400.0), 0.02, CFG)
    np.testing.assert_array_equal(hi.theta_rad, at_limit.theta_rad)


def test_zero_pwm_holds_the_joint() -> None:
    s0 = PlantState.initial(theta_rad=(0.2,) * 9)
    pwm = np.full(9, 1500.0)
    pwm[6] = 0.0
    s = s0
    for _ in range(20):
        s = step(s, pwm, 0.02, CFG)
    assert s.theta_rad[6] == 0.2 and abs(s.theta_rad[5]) < 0.05


def test_state_is_immutable_and_time_advances_in_microseconds() -> None:
    s1 = step(PlantState.initial(), CENTRE, 0.02, CFG)
    assert s1.time_usec == 20_000
    with pytest.raises(ValueError):
        s1.eta[0] = 5.0


def test_still_robot_with_centred_servos_stays_put() -> None:
    s = PlantState.initial()
    for _ in range(50):
        s = step(s, CENTRE, 0.02, CFG)
    np.testing.assert_array_equal(s.eta, PlantState.initial().eta)
    np.testing.assert_array_equal(s.nu, 0.0)


def _run(seed: int, n: int = 150) -> tuple[list[TruthState], list]:
    noisy = SensorConfig(gps_dropout_rate_hz=0.5, gps_outlier_rate_hz=0.5)
    plant = Plant(replace(CFG, sensors=noisy), seed=seed)
    gait = Gait(yaw_offset_deg=15.0)
    truth, frames = [plant.truth()], [plant.sample()]
    for k in range(n):
        frames.append(plant.step(gait_pwm_us(gait, k * 0.02)))
        truth.append(plant.truth())
    return truth, frames


def test_same_seed_is_bit_identical_and_other_seed_changes_only_the_noise() -> None:
    truth_a, frames_a = _run(7)
    truth_b, frames_b = _run(7)
    truth_c, frames_c = _run(8)
    assert truth_a == truth_b and frames_a == frames_b  # dataclass equality: every bit
    assert truth_a == truth_c
    assert [f.gyro_radps for f in frames_a] != [f.gyro_radps for f in frames_c]
    assert truth_a[-1].x_m > truth_a[0].x_m  # it did swim


def _swim_at_wall(u0: float, psi: float, n: int) -> PlantState:
    s = PlantState.initial(x_m=14.0, y_m=1.0, psi_rad=psi, u_mps=u0)
    gait = Gait()
    for k in range(n):
        s = step(s, gait_pwm_us(gait, k * 0.02), 0.02, CFG)
    return s


def test_wall_stops_the_robot_at_the_wall() -> None:
    s = _swim_at_wall(0.3, 0.0, 600)  # nose at 14.38 m, 0.62 m from the north wall
    nose_x = s.eta[0] + math.cos(s.eta[2]) * 0.379
    assert s.wall_contacts >= 1  # the gait's surge oscillation touches it repeatedly
    assert 14.95 <= nose_x <= 15.0 + 1e-9
    assert s.nu[0] * math.cos(s.eta[2]) <= 1e-9  # no velocity into the wall


@pytest.mark.parametrize("speed", [5.0, 20.0, 100.0])
def test_no_tunnelling_at_any_speed(speed: float) -> None:
    """Up to 100 m/s (RK4 stays stable while the drag time constant m/(c|u|) > h/2.8)."""
    s = _swim_at_wall(speed, 0.3, 20)
    c, si = math.cos(s.eta[2]), math.sin(s.eta[2])
    nose = (s.eta[0] + 0.379 * c, s.eta[1] + 0.379 * si)
    assert 0.0 <= nose[0] <= 15.0 + 1e-9 and 0.0 <= nose[1] <= 2.0 + 1e-9
    assert s.wall_contacts >= 1


def test_open_water_has_no_walls() -> None:
    cfg = replace(CFG, world=WorldConfig.open_water())
    s = step(PlantState.initial(x_m=14.9, u_mps=1.0), CENTRE, 0.5, cfg)
    assert s.eta[0] > 15.0 and s.wall_contacts == 0


def test_current_carries_a_still_robot_along() -> None:
    cfg = replace(CFG, world=WorldConfig.open_water(current_n_mps=(0.0, 0.1)))
    s = PlantState.initial(x_m=0.0, y_m=0.0)
    for _ in range(1500):
        s = step(s, CENTRE, 0.02, cfg)
    assert 0.05 < s.nu[1] <= 0.1 + 1e-9 and s.eta[1] > 0.5  # drifts east, toward 0.1 m/s
