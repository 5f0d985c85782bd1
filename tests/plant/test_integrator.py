"""The one integrator: RK4 order, and the servo→body cascade equals the coupled step."""

import math

import numba
import numpy as np
import pytest

from sitl_plant.integrator import rk4_stages_for, rk4_step_for
from sitl_plant.kinematics import link_kinematics
from sitl_plant.plant import (
    BodyStage,
    PlantConfig,
    body_derivative,
    momentum_from_velocity,
    momentum_terms,
    plant_model,
    servo_derivative,
    step,
    velocity_from_momentum,
)
from sitl_plant.servos import pwm_to_command
from sitl_plant.state import PlantState


@numba.njit
def _decay(x, _u):
    return -x


@numba.njit
def _sine(x, u):
    return np.sin(x) * u


def test_rk4_is_fourth_order() -> None:
    rk4_step = rk4_step_for(_decay)
    errors = []
    for n in (10, 20):
        x = np.array([1.0])
        for _ in range(n):
            x = rk4_step(x, 0.0, 1.0 / n)
        errors.append(abs(x[0] - math.exp(-1.0)))
    assert 14.0 < errors[0] / errors[1] < 18.0


@pytest.mark.parametrize("model", ["full", "paper"])
def test_cascade_equals_coupled_rk4(model) -> None:
    """plant.step (servo stages first, then body) = RK4 of the coupled [η, P, foils, θ, θ̇]."""
    cfg = PlantConfig().with_model(model)
    m = plant_model(cfg)
    pwm = np.array([1700, 1450, 1650, 1600, 1900, 1100, 2100, 1550, 1450], float)
    cmd = pwm_to_command(pwm, m.servo)
    s0 = PlantState.initial(u_mps=0.2, theta_rad=tuple(np.radians([5, 0, 3, 2, 10, -5, 8, 0, 0])))
    s0 = step(s0, pwm, 0.02, cfg)  # joints moving, foils carrying circulation

    def terms_at(x):
        servo = x[18:]
        kin = link_kinematics(servo[None, :9].copy(), servo[None, 9:].copy(), m.km)
        return kin, momentum_terms(kin, m.rb, m.chain, m.world)

    def coupled(x):
        kin, terms = terms_at(x)
        body = body_derivative(x[:18], BodyStage(kin, 0, terms, m.hm, m.rb, m.world))
        return np.concatenate((body, servo_derivative(x[18:].copy(), (cmd, m.servo))))

    def rk4(x, h):  # the textbook step, written out here independently of integrator.py
        k1 = coupled(x)
        k2 = coupled(x + 0.5 * h * k1)
        k3 = coupled(x + 0.5 * h * k2)
        k4 = coupled(x + h * k3)
        return x + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)

    servo0 = np.concatenate((s0.theta_rad, s0.theta_dot_radps))
    x_ref = np.concatenate((s0.eta, np.zeros(3), s0.foil_states, servo0))
    x_ref[3:6] = momentum_from_velocity(s0.eta, s0.nu, terms_at(x_ref)[1], 0, m.world)
    n_sub = math.ceil(0.02 / cfg.max_substep_s)
    for _ in range(n_sub):
        x_ref = rk4(x_ref, 0.02 / n_sub)
    s1 = step(s0, pwm, 0.02, cfg)
    nu_ref = velocity_from_momentum(x_ref, terms_at(x_ref)[1], 0, m.world)
    np.testing.assert_allclose(s1.eta, x_ref[:3], atol=1e-14)
    np.testing.assert_allclose(s1.nu, nu_ref, atol=1e-13)
    np.testing.assert_allclose(s1.foil_states, x_ref[6:18], atol=1e-13)
    np.testing.assert_allclose(s1.theta_rad, x_ref[18:27], atol=1e-14)
    np.testing.assert_allclose(s1.theta_dot_radps, x_ref[27:], atol=1e-12)


def test_rk4_stages_matches_rk4_step() -> None:
    x = np.array([0.3, -1.0])
    x1, xs, ks = rk4_stages_for(_sine)(x, 2.0, 0.1)
    np.testing.assert_array_equal(x1, rk4_step_for(_sine)(x, 2.0, 0.1))
    assert xs.shape == ks.shape == (4, 2)
    np.testing.assert_array_equal(xs[0], x)
    np.testing.assert_array_equal(ks[0], _sine(x, 2.0))
