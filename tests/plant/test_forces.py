"""Stage 3 — link forces: no force at rest, dissipative drag, the one friction, eq. (6)."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sitl_plant.forces import (
    K_T,
    dropped_wrench,
    helmbold_lift_slope,
    hoerner_form_factor,
    hull_friction_coefficient,
    initial_foil_states,
    ittc57_friction,
    link_forces,
    point_forces_b,
    settled_foil_states,
)
from sitl_plant.kinematics import link_kinematics, point_velocity_b
from sitl_plant.plant import PlantConfig, plant_model

M = plant_model(PlantConfig())
angles = st.lists(st.floats(-1.3, 1.3), min_size=9, max_size=9)


def _kin(theta, rate=None):
    rate = np.zeros(9) if rate is None else np.asarray(rate)
    return link_kinematics(np.asarray(theta)[None, :], rate[None, :], M.km)


def _tau(kin, nu_r):
    """τ with the foils' states settled for this flow (quasi-steady limit)."""
    v_l = (kin.v_joint_l[0] + kin.g_l[0] @ nu_r).tolist()
    rates = tuple(
        float(kin.omega_joint_l[0, k, 1] + kin.ez_l[0, k, 1] * nu_r[2]) for k in (7, 8, 9)
    )
    return link_forces(kin, 0, nu_r, settled_foil_states(v_l, rates, M.hm), M.hm)[0]


@settings(deadline=None)  # the first call loads the compiled code (sitl_plant/compiled.py)
@given(angles)
def test_still_body_and_still_joints_feel_no_force(theta) -> None:
    tau, rates = link_forces(_kin(theta), 0, np.zeros(3), initial_foil_states(3), M.hm)
    assert np.all(tau == 0.0) and np.all(np.asarray(rates) == 0.0)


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
    tau = _tau(kin, nu_r)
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
    np.testing.assert_allclose(_tau(kin, nu_r), expected, rtol=1e-12, atol=1e-15)
    z, k, m = dropped_wrench(kin, 0, nu_r, M.hm)
    assert abs(z) > 1e-4  # pitching tail makes heave force, which the 3-DOF model drops
    assert math.isfinite(k) and math.isfinite(m)


def test_surge_drag_of_the_straight_body() -> None:
    """Gliding straight: only drag, X ≈ −c u², with C_D on frontal area ≈ 0.1–0.2."""
    kin = _kin(np.zeros(9))
    x = _tau(kin, np.array([0.5, 0.0, 0.0]))
    frontal = math.pi * 0.066 * 0.068
    cd = -x[0] / (0.5 * 1000 * 0.25 * frontal)
    assert 0.08 < cd < 0.25 and abs(x[1]) < 1e-12 and abs(x[2]) < 1e-12


def test_helmbold_limits() -> None:
    assert math.isclose(helmbold_lift_slope(1e-4), math.pi * 1e-4 / 2, rel_tol=1e-3)
    assert math.isclose(helmbold_lift_slope(1e5), 2 * math.pi, rel_tol=1e-3)
    assert 3.0 < helmbold_lift_slope(3.2) < 3.8


def test_friction_is_ittc57_on_the_hull_reynolds_number_with_hoerners_form_factor() -> None:
    """The one friction model: C_f(Re_L) × (1 + k) on the wetted area, nothing else."""
    assert math.isclose(hoerner_form_factor(0.134 / 0.758), 1.15, abs_tol=0.001)  # docs/plant.md
    for u in (0.2, 0.5, 1.0):
        re = u * 0.758 / 1.0034e-6
        assert math.isclose(hull_friction_coefficient(u, M.hm), ittc57_friction(re), rel_tol=1e-12)
    # nearly at rest the turbulent line is held at Re = 1e5 instead of growing without bound
    assert hull_friction_coefficient(0.01, M.hm) == ittc57_friction(1e5)
    # gliding straight, the tangential force is exactly ½ρ C_f (1+k) S_wet u²
    kin = _kin(np.zeros(9))
    u = 0.4
    f = point_forces_b(kin, 0, np.array([u, 0.0, 0.0]), M.hm)
    wet = sum(M.hm.k_seg[:, K_T])  # ½ρ(1+k)S_wet summed over the hull
    hull_x = float(f[:8, 0].sum())
    assert math.isclose(hull_x, -hull_friction_coefficient(u, M.hm) * wet * u * u, rel_tol=1e-9)


def test_no_linear_damping_is_left_in_the_rigid_body() -> None:
    """Friction was counted twice (issue 12): the rigid body has no damping of its own."""
    from sitl_plant.rigid_body import RigidBodyModel

    assert not any("damp" in f or f.startswith("d_") for f in RigidBodyModel._fields)


def test_heaving_fluke_makes_thrust() -> None:
    """Knoller–Betz: a foil heaving across the stream is pushed forward."""
    theta = np.zeros(9)
    rate = np.zeros(9)
    rate[6] = 1.5  # J7 swings the fluke down: 14° incidence, attached flow
    kin = _kin(theta, rate)
    f = point_forces_b(kin, 0, np.array([0.5, 0.0, 0.0]), M.hm)
    assert f[8, 0] > 0.0
