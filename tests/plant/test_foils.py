"""Unsteady foils: the static polar, Wagner's lag, Theodorsen's C(k), dynamic stall."""

import math

import numpy as np
import pytest
from scipy.special import hankel2

from sitl_plant.foils import (
    FoilDynamicsConfig,
    attached_fraction,
    coefficients,
    foil_step,
    fold_angle,
    static_states,
)
from sitl_plant.forces import foil_coefficients
from sitl_plant.plant import PlantConfig, plant_model

FLUKE = foil_coefficients(plant_model(PlantConfig()).hm, 0)
CFG = FoilDynamicsConfig()
U = 0.4  # [m/s] flow speed over the fluke
SEMI = FLUKE.half_chord_m


def _static(alpha):
    return coefficients(alpha, attached_fraction(alpha, FLUKE), FLUKE)


def test_static_polar_is_odd_positive_drag_stalls_and_is_a_plate_broadside() -> None:
    a = FLUKE.lift_slope
    for deg in (3, 10, 25, 60, 89):
        cl_p, cd_p = _static(math.radians(deg))
        cl_m, cd_m = _static(math.radians(-deg))
        assert math.isclose(cl_p, -cl_m) and math.isclose(cd_p, cd_m) and cd_p > 0
    assert math.isclose(_static(math.radians(10))[0], a * math.radians(10), rel_tol=0.02)
    assert _static(math.radians(30))[0] < 0.7 * _static(math.radians(18))[0]  # stall
    cd_90 = _static(math.radians(90))[1]
    assert math.isclose(cd_90, FLUKE.cd0 + FLUKE.cn90, rel_tol=1e-6)


def test_angles_fold_into_a_half_turn() -> None:
    """A thin plate with the flow reversed is the same plate: α ∈ [−π/2, π/2]."""
    assert math.isclose(fold_angle(0.5, -1.0), math.atan(0.5))
    assert math.isclose(fold_angle(-0.5, 1.0), math.atan(0.5))  # reversed flow, same angle
    assert fold_angle(1.0, 0.0) == math.pi / 2 and fold_angle(0.0, 0.0) == 0.0


def _integrate(alpha_of_t, t_end, h=1e-4, states=None, cfg=CFG):
    """RK4 of the foil states in a flow of speed U at angle α(t) (no pitch rate)."""
    x = np.array(states if states is not None else (0.0, 0.0, 0.0, 1.0))
    out = []

    def rates(t, x):
        a = alpha_of_t(t)
        v_ac = (U * math.cos(a), 0.0, -U * math.sin(a))  # the water comes at α from ahead
        return np.array(foil_step(v_ac, 0.0, tuple(x), FLUKE, cfg)[1])

    t = 0.0
    while t < t_end - 1e-12:
        k1 = rates(t, x)
        k2 = rates(t + h / 2, x + h / 2 * k1)
        k3 = rates(t + h / 2, x + h / 2 * k2)
        k4 = rates(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
        out.append((t, *x))
    return np.array(out)


def _alpha_e(rows, alpha):
    a1, a2 = CFG.wagner_a1, CFG.wagner_a2
    return (1 - a1 - a2) * alpha + rows[:, 1] + rows[:, 2]


def test_a_step_in_incidence_builds_up_circulation_as_wagners_function() -> None:
    """Indicial response: α_E(s)/α = φ(s) = 1 − 0.165e^(−0.0455s) − 0.335e^(−0.3s), s = Ut/b:
    half the lift at once, the rest as the starting vortex moves away."""
    alpha = math.radians(4.0)
    rows = _integrate(lambda _t: alpha, 1.0)
    s = U * rows[:, 0] / SEMI
    phi = 1 - 0.165 * np.exp(-0.0455 * s) - 0.335 * np.exp(-0.3 * s)
    np.testing.assert_allclose(_alpha_e(rows, alpha) / alpha, phi, rtol=1e-9)
    assert math.isclose(_alpha_e(rows[:1], alpha)[0] / alpha, 0.5, abs_tol=0.01)


@pytest.mark.parametrize("k", [0.1, 0.3, 0.5, 1.0])
def test_oscillating_incidence_lags_as_theodorsens_function(k) -> None:
    """At reduced frequency k the circulatory response to α = α₀ sin ωt has the magnitude of
    Theodorsen's C(k) = H₁⁽²⁾/(H₁⁽²⁾ + iH₀⁽²⁾) (exact, Bessel functions) within 3 %: the lag is
    the one the fluke's k ≈ 0.3–0.4 calls for (quasi-steady would be 1)."""
    omega = k * U / SEMI
    alpha0 = math.radians(3.0)
    period = 2 * math.pi / omega
    rows = _integrate(lambda t: alpha0 * math.sin(omega * t), 25 * period, h=period / 400)
    last = rows[rows[:, 0] > 20 * period]
    ae = _alpha_e(last, 0.0) + (1 - CFG.wagner_a1 - CFG.wagner_a2) * alpha0 * np.sin(
        omega * last[:, 0]
    )
    magnitude = 0.5 * float(np.ptp(ae)) / alpha0
    c_k = hankel2(1, k) / (hankel2(1, k) + 1j * hankel2(0, k))
    assert math.isclose(magnitude, abs(c_k), rel_tol=0.03), (magnitude, abs(c_k))


def test_a_fast_ramp_past_the_static_stall_keeps_its_lift_longer() -> None:
    """Dynamic stall: ramped at α̇c/(2U) = 0.02 to 40°, the lift overshoots the static maximum
    (the separation lags behind α); ramped slowly it follows the static polar."""
    static_max = max(_static(math.radians(d))[0] for d in np.arange(0, 40, 0.25))

    def ramp(rate_nd):
        alpha_dot = rate_nd * 2 * U / (2 * SEMI)
        t_end = math.radians(40) / alpha_dot
        rows = _integrate(lambda t: min(alpha_dot * t, math.radians(40)), t_end, h=t_end / 4000)
        alpha = np.minimum(alpha_dot * rows[:, 0], math.radians(40))
        ae = _alpha_e(rows, alpha)
        cl = np.array([coefficients(a, x4, FLUKE)[0] for a, x4 in zip(ae, rows[:, 4], strict=True)])
        return cl, alpha

    fast, _ = ramp(0.02)
    assert fast.max() > 1.2 * static_max
    slow, alpha = ramp(2e-4)
    static = np.array([_static(a)[0] for a in alpha])
    assert float(np.max(np.abs(slow - static))) < 0.03 * static_max


def test_the_states_settle_to_the_static_polar_and_hold_without_flow() -> None:
    alpha = math.radians(25.0)
    settled = static_states(alpha, FLUKE, CFG)
    v_ac = (U * math.cos(alpha), 0.0, -U * math.sin(alpha))
    force, rates = foil_step(v_ac, 0.0, settled, FLUKE, CFG)
    np.testing.assert_allclose(rates, 0.0, atol=1e-12)
    qs_force, _ = foil_step(v_ac, 0.0, settled, FLUKE, FoilDynamicsConfig(unsteady=False))
    np.testing.assert_allclose(force, qs_force, rtol=1e-12, atol=1e-15)
    _, rates = foil_step((0.0, 0.0, 0.0), 0.0, (0.1, 0.2, 0.3, 0.4), FLUKE, CFG)
    assert rates == (0.0, 0.0, 0.0, 0.0)


def test_pitch_rate_acts_as_incidence_at_the_three_quarter_chord() -> None:
    """A foil pitching nose-up (Ω_y > 0 about its span, x forward, z down) at zero incidence
    builds circulation as a foil held nose-up does: its 3/4 chord moves down through the
    water. (The angle's sign convention: α > 0 when the water comes from the foil's −z side.)"""
    settled = static_states(0.0, FLUKE, CFG)
    _, pitching_up = foil_step((U, 0.0, 0.0), 2.0, settled, FLUKE, CFG)
    nose_up = math.radians(3.0)  # the water meets it from below: it moves up relative to it
    _, held_up = foil_step(
        (U * math.cos(nose_up), 0.0, U * math.sin(nose_up)), 0.0, settled, FLUKE, CFG
    )
    assert pitching_up[0] != 0.0 and math.copysign(1, pitching_up[0]) == math.copysign(
        1, held_up[0]
    )
    _, pitching_down = foil_step((U, 0.0, 0.0), -2.0, settled, FLUKE, CFG)
    assert math.isclose(pitching_down[0], -pitching_up[0])
