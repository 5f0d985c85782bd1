"""Stage 1 — servos: the plant's own PWM characteristic, clamping, hold, lag, rate limit."""

import math

import numpy as np
import pytest

from sitl_plant.integrator import rk4_step
from sitl_plant.servos import ServoConfig, pwm_to_command, servo_rate

CFG = ServoConfig()


def test_centre_gain_and_sign() -> None:
    pwm = np.array([1500, 1600, 1400, 2400, 600, 1510, 1500, 1500, 1500], float)
    cmd = pwm_to_command(pwm, CFG)
    deg = np.degrees(cmd.theta_c_rad)
    np.testing.assert_allclose(deg[:6], [0.0, 10.0, -10.0, 90.0, -90.0, 1.0], atol=1e-12)
    assert not cmd.held.any()


def test_out_of_range_is_clamped() -> None:
    pwm = np.array([3000, 100, 2400, 600, 1, 65535, 1500, 1500, 1500], float)
    deg = np.degrees(pwm_to_command(pwm, CFG).theta_c_rad)
    np.testing.assert_allclose(deg[:6], [90.0, -90.0, 90.0, -90.0, -90.0, 90.0], atol=1e-12)


def test_zero_pulse_holds_position() -> None:
    pwm = np.full(9, 2000.0)
    pwm[3] = 0.0
    cmd = pwm_to_command(pwm, CFG)
    theta = np.full(9, 0.3)
    rate = servo_rate(theta, cmd, CFG)
    assert cmd.held[3] and rate[3] == 0.0
    assert np.all(rate[np.arange(9) != 3] != 0.0)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_pulse_raises(bad: float) -> None:
    pwm = np.full(9, 1500.0)
    pwm[4] = bad
    with pytest.raises(ValueError, match="finite"):
        pwm_to_command(pwm, CFG)


def test_wrong_shape_raises() -> None:
    with pytest.raises(ValueError, match="shape"):
        pwm_to_command(np.full(8, 1500.0), CFG)


def test_small_step_is_first_order_lag() -> None:
    """A 2° step (below the rate limit) follows 1 − exp(−t/τ)."""
    cmd = pwm_to_command(np.full(9, 1520.0), CFG)
    theta = np.zeros(9)
    h = 0.001
    for _ in range(round(CFG.tau_s / h)):
        theta = rk4_step(lambda x, c: servo_rate(x, c, CFG), theta, cmd, h)
    np.testing.assert_allclose(theta, math.radians(2.0) * (1 - math.exp(-1.0)), rtol=1e-6)


def test_large_step_is_rate_limited() -> None:
    cmd = pwm_to_command(np.full(9, 2400.0), CFG)
    rate = servo_rate(np.zeros(9), cmd, CFG)
    np.testing.assert_allclose(np.degrees(rate), CFG.rate_limit_deg_s)
