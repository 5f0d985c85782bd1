"""Stage 1 — servos: the plant's own PWM characteristic, clamping, hold, 2nd-order loop, speed."""

import math

import numba
import numpy as np
import pytest

from sitl_plant.integrator import rk4_step_for
from sitl_plant.plant import PlantConfig
from sitl_plant.servos import (
    build_servo_model,
    pwm_to_command,
    servo_acceleration,
    validate_pwm,
)

CFG = PlantConfig().servo  # the dolphin's servos (its vehicle file)
SERVO = build_servo_model(CFG)


def _command(pwm: np.ndarray):
    return pwm_to_command(validate_pwm(pwm, 9), SERVO)


@numba.njit
def _servo_rhs(x, cmd):
    return np.concatenate((x[9:], servo_acceleration(x[:9], x[9:], cmd, SERVO)))


_servo_rk4 = rk4_step_for(_servo_rhs)


def test_centre_gain_and_sign() -> None:
    pwm = np.array([1500, 1600, 1400, 2400, 600, 1510, 1500, 1500, 1500], float)
    cmd = _command(pwm)
    deg = np.degrees(cmd.theta_c_rad)
    np.testing.assert_allclose(deg[:6], [0.0, 10.0, -10.0, 90.0, -90.0, 1.0], atol=1e-12)
    assert not cmd.held.any()


def test_out_of_range_is_clamped() -> None:
    pwm = np.array([3000, 100, 2400, 600, 1, 65535, 1500, 1500, 1500], float)
    deg = np.degrees(_command(pwm).theta_c_rad)
    np.testing.assert_allclose(deg[:6], [90.0, -90.0, 90.0, -90.0, -90.0, 90.0], atol=1e-12)


def _run(pwm: np.ndarray, t_s: float, h: float = 0.001, theta_dot: float = 0.0):
    """Integrate the servo ODE from θ = 0.3 rad, θ̇ = theta_dot, for t_s."""
    cmd = _command(pwm)
    x = np.concatenate((np.full(9, 0.3), np.full(9, theta_dot)))
    for _ in range(round(t_s / h)):
        x = _servo_rk4(x, cmd, h)
    return x[:9], x[9:]


def test_zero_pulse_holds_position() -> None:
    pwm = np.full(9, 2000.0)
    pwm[3] = 0.0
    theta, rate = _run(pwm, 0.5)
    assert _command(pwm).held[3]
    assert theta[3] == 0.3 and rate[3] == 0.0
    assert np.all(theta[np.arange(9) != 3] > 0.8)


def test_zero_pulse_brakes_a_moving_servo_to_a_stop_nearby() -> None:
    pwm = np.zeros(9)
    theta, rate = _run(pwm, 0.5, theta_dot=1.0)
    np.testing.assert_allclose(rate, 0.0, atol=1e-6)
    # the motor's lag lets it coast 1/(2ζω_n) · θ̇ before it stops
    np.testing.assert_allclose(theta, 0.3 + 1.0 / (2.0 * CFG.natural_frequency_radps[0]), rtol=1e-3)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_pulse_raises(bad: float) -> None:
    pwm = np.full(9, 1500.0)
    pwm[4] = bad
    with pytest.raises(ValueError, match="finite"):
        validate_pwm(pwm, 9)


def test_wrong_shape_raises() -> None:
    with pytest.raises(ValueError, match="shape"):
        validate_pwm(np.full(8, 1500.0), 9)


def test_small_step_is_critically_damped_and_settles_in_0_15_s() -> None:
    """A 2° step (below the speed limit) follows 1 − (1 + ω_n t) e^(−ω_n t): no overshoot, 2 %
    settling at 5.83/ω_n = 0.15 s (the servo class of ServoConfig's comment)."""
    wn = CFG.natural_frequency_radps[0]
    target = math.radians(2.0) + 0.3  # _run starts at 0.3 rad
    pwm = np.full(9, 1500.0 + 10.0 * math.degrees(target))
    for t in (0.05, 0.15):
        theta, _ = _run(pwm, t)
        expected = 0.3 + (target - 0.3) * (1.0 - (1.0 + wn * t) * math.exp(-wn * t))
        np.testing.assert_allclose(theta, expected, rtol=1e-6)
    theta, _ = _run(pwm, 0.15)
    assert np.all(np.abs(theta - target) <= 0.02 * math.radians(2.0) + 1e-9)
    assert np.all(_run(pwm, 0.5)[0] <= target + 1e-12)  # never overshoots


def test_large_step_runs_at_the_speed_limit() -> None:
    _, rate = _run(np.full(9, 2400.0), 0.1)
    # the motor approaches the limit with its lag 1/(2ζω_n) = 13 ms: within 0.05 % after 0.1 s
    np.testing.assert_allclose(np.degrees(rate), CFG.rate_limit_deg_s[0], rtol=5e-4)
    assert np.all(np.degrees(rate) <= CFG.rate_limit_deg_s[0])


def test_the_joint_rate_is_continuous_across_a_new_pulse() -> None:
    """The reason for second order: a new command changes θ̈, never θ̇ at once."""
    theta = np.zeros(9)
    theta_dot = np.full(9, 0.5)
    a = servo_acceleration(theta, theta_dot, _command(np.full(9, 1500.0)), SERVO)
    b = servo_acceleration(theta, theta_dot, _command(np.full(9, 1600.0)), SERVO)
    assert np.all(np.isfinite(a)) and np.all(b > a)
