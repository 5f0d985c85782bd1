"""Stage 3 — link forces: no force at rest, dissipative drag, foil laws, eq. (6)."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sitl_plant.forces import (
    HydroConfig,
    dropped_wrench,
    foil_coefficients,
    helmbold_lift_slope,
    ittc57_friction,
    link_forces,
    point_forces_b,
)
from sitl_plant.kinematics import link_kinematics, point_velocity_b
from sitl_plant.plant import PlantConfig, plant_model

M = plant_model(PlantConfig())
angles = st.lists(st.floats(-1.3, 1.3), min_size=9, max_size=9)


def _kin(theta, rate=None):
    rate = np.zeros(9) if rate is None else np.asarray(rate)
    return link_kinematics(np.asarray(theta)[None, :], rate[None, :], M.km)


@given(angles)
def test_still_body_and_still_joints_feel_no_force(theta) -> None:
    tau = link_forces(_kin(theta), 0, np.zeros(3), M.hm)
    assert np.all(tau == 0.0)


@settings(max_examples=200, deadline=None)
@given(
    angles,
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(-3.0, 3.0),
)
def test_drag_never_adds_energy_with_still_joints(theta, u, v, r) -> None:
    """Power of the hydrodynamic forces on a body moving with no joint motion is ≤ 0."""
    nu_r = np.array([u, v, r])
    kin = _kin(theta)
    tau = link_forces(kin, 0, nu_r, M.hm)
    power = float(tau @ nu_r)
    # the same power from the per-point forces and velocities (all 3 components)
    p_points = float(np.sum(point_forces_b(kin, 0, nu_r, M.hm) * point_velocity_b(kin, 0, nu_r)))
    assert power <= 1e-12
    assert math.isclose(power, p_points, rel_tol=1e-9, abs_tol=1e-12)


def test_eq6_sums_forces_with_their_moment_arms() -> None:
    theta = np.radians([10, 5, -20, 15, 30, -10, 40, 5, -5])
    rate = np.array([0.5, -0.3, 0.2, 0.1, 1.0, -1.5, 2.0, 0.0, 0.0])
    kin = _kin(theta, rate)
    nu_r = np.array([0.2, 0.05, 0.3])
    f = point_forces_b(kin, 0, nu_r, M.hm)
    p = kin.p_b[0]
    expected = [f[:, 0].sum(), f[:, 1].sum(), float(np.sum(p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0]))]
    np.testing.assert_allclose(link_forces(kin, 0, nu_r, M.hm), expected, rtol=1e-12, atol=1e-15)
    z, k, m = dropped_wrench(kin, 0, nu_r, M.hm)
    assert abs(z) > 1e-4  # pitching tail makes heave force, which the 3-DOF model drops
    assert math.isfinite(k) and math.isfinite(m)


def test_surge_drag_of_the_straight_body() -> None:
    """Gliding straight: only drag, X ≈ −c u², with C_D on frontal area ≈ 0.1–0.2."""
    kin = _kin(np.zeros(9))
    x = link_forces(kin, 0, np.array([0.5, 0.0, 0.0]), M.hm)
    frontal = math.pi * 0.066 * 0.068
    cd = -x[0] / (0.5 * 1000 * 0.25 * frontal)
    assert 0.08 < cd < 0.25 and abs(x[1]) < 1e-12 and abs(x[2]) < 1e-12


def test_helmbold_limits() -> None:
    assert math.isclose(helmbold_lift_slope(1e-4), math.pi * 1e-4 / 2, rel_tol=1e-3)
    assert math.isclose(helmbold_lift_slope(1e5), 2 * math.pi, rel_tol=1e-3)
    assert 3.0 < helmbold_lift_slope(3.2) < 3.8


def test_tangential_coefficient_matches_its_derivation() -> None:
    d_over_l = 0.134 / 0.758
    form = 1 + 1.5 * d_over_l**1.5 + 7 * d_over_l**3
    derived = ittc57_friction(0.3 * 0.758 / 1e-6) * form
    assert math.isclose(HydroConfig().c_t, derived, rel_tol=0.02)


def test_foil_coefficients_are_odd_lift_positive_drag_and_stall() -> None:
    hm = M.hm
    a, ind = hm.lift_slope[0], hm.induced[0]
    for deg in (3, 10, 25, 60, 120, 170):
        cl_p, cd_p = foil_coefficients(math.radians(deg), a, ind, hm)
        cl_m, cd_m = foil_coefficients(math.radians(-deg), a, ind, hm)
        assert math.isclose(cl_p, -cl_m) and math.isclose(cd_p, cd_m) and cd_p > 0
    cl_10 = foil_coefficients(math.radians(10), a, ind, hm)[0]
    assert math.isclose(cl_10, a * math.radians(10), rel_tol=0.02)  # attached: slope a
    cl_18 = foil_coefficients(math.radians(18), a, ind, hm)[0]
    cl_30 = foil_coefficients(math.radians(30), a, ind, hm)[0]
    assert cl_30 < 0.7 * cl_18  # stall
    cd_90 = foil_coefficients(math.radians(90), a, ind, hm)[1]
    assert math.isclose(cd_90, hm.cd0 + hm.cn90, rel_tol=1e-6)  # flat plate broadside


def test_heaving_fluke_makes_thrust() -> None:
    """Knoller–Betz: a foil heaving across the stream is pushed forward."""
    theta = np.zeros(9)
    rate = np.zeros(9)
    rate[6] = 1.5  # J7 swings the fluke down: 14° incidence, attached flow
    kin = _kin(theta, rate)
    f = point_forces_b(kin, 0, np.array([0.5, 0.0, 0.0]), M.hm)
    assert f[8, 0] > 0.0
