"""Stage 4 — rigid body: Lamb's k-factors, eq. (4), Kirchhoff's equations, the two models."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sitl_plant.geometry import default_geometry
from sitl_plant.plant import PlantConfig
from sitl_plant.rigid_body import (
    RigidBodyConfig,
    build_rigid_body_model,
    displaced_mass_kg,
    eta_dot,
    lamb_k_factors,
    momentum_dot,
)

G = default_geometry()
PAPER = build_rigid_body_model(G, RigidBodyConfig(model="paper"), 1000.0)
PAPER_CORIOLIS = build_rigid_body_model(G, RigidBodyConfig(model="paper", coriolis=True), 1000.0)
FULL = build_rigid_body_model(G, RigidBodyConfig(), 1000.0)
speeds = st.floats(-1.0, 1.0)


def test_lamb_k_factors_of_the_equivalent_spheroid() -> None:
    k = lamb_k_factors(0.379, 0.067)  # FIELD-NOTES: k1 ≈ 0.05, k2 ≈ 0.91, k' ≈ 0.74
    assert math.isclose(k.k1, 0.05, abs_tol=0.005)
    assert math.isclose(k.k2, 0.91, abs_tol=0.01)
    assert math.isclose(k.k_prime, 0.74, abs_tol=0.01)


def test_sphere_limit() -> None:
    """A sphere's added mass is half the displaced mass: k1 = k2 → 0.5, k' → 0."""
    k = lamb_k_factors(1.0, 0.9999)
    assert math.isclose(k.k1, 0.5, abs_tol=1e-3) and math.isclose(k.k2, 0.5, abs_tol=1e-3)
    assert k.k_prime < 1e-3


def test_paper_mass_matrix_is_eq4_with_the_displaced_water_mass() -> None:
    m_d = displaced_mass_kg(G, 1000.0)
    assert math.isclose(m_d, 7.127, abs_tol=0.01)
    k = lamb_k_factors(G.spheroid_a_m, G.spheroid_b_m)
    assert math.isclose(PAPER.m_diag[0], 6.0 + k.k1 * m_d)
    assert math.isclose(PAPER.m_diag[1], 6.0 + k.k2 * m_d)
    assert not PAPER.coriolis and not PAPER.articulated


def test_the_models_and_their_switches() -> None:
    assert FULL.articulated and FULL.coriolis
    assert PAPER_CORIOLIS.coriolis and not PAPER_CORIOLIS.articulated
    assert PlantConfig().model == "full" and PlantConfig().with_model("paper").model == "paper"
    try:
        RigidBodyConfig(model="webots")
    except ValueError as exc:
        assert "full" in str(exc)
    else:
        raise AssertionError("an unknown model must be refused")


def test_eta_dot_rotates_body_velocity_into_ned() -> None:
    xd, yd, psid = eta_dot(math.pi / 2, 1.0, 0.0, 0.2)  # heading east, surging
    assert math.isclose(xd, 0.0, abs_tol=1e-15) and math.isclose(yd, 1.0) and psid == 0.2


@settings(deadline=None)  # the first call loads the compiled code (sitl_plant/compiled.py)
@given(speeds, speeds, st.floats(-2.0, 2.0))
def test_kirchhoff_for_the_straight_body_is_fossens_coriolis_with_the_munk_moment(u, v, r):
    """b = 0, M diagonal: Ṗ = τ + [r p_y, −r p_x, v p_x − u p_y] is exactly
    M ν̇ + C_RB(ν)ν + C_A(ν)ν = τ, C_A ν = [−A22 v r, A11 u r, (A22 − A11) u v] (Fossen 2021)."""
    m11, m22, _ = PAPER.m_diag
    a11, a22, _ = PAPER.a_diag
    m = PAPER.m_kg
    p = (m11 * u, m22 * v, PAPER.m_diag[2] * r)
    pdot = momentum_dot(p, (u, v, r), (0.0, 0.0, 0.0), (0.0, 0.0), PAPER_CORIOLIS)
    c_rb = (-m * r * v, m * r * u, 0.0)
    c_a = (-a22 * v * r, a11 * u * r, (a22 - a11) * u * v)
    for k in range(3):
        assert math.isclose(pdot[k], -(c_rb[k] + c_a[k]), rel_tol=1e-12, abs_tol=1e-14)


@settings(deadline=None)  # the first call loads the compiled code (sitl_plant/compiled.py)
@given(speeds, speeds, st.floats(-2.0, 2.0), speeds, speeds, st.floats(-1.0, 1.0))
def test_coriolis_terms_do_no_work(u, v, r, px, py, hz) -> None:
    """ν_r · (Kirchhoff's terms) = 0 for any momentum: they turn it, never feed it."""
    pdot = momentum_dot((px, py, hz), (u, v, r), (0.0, 0.0, 0.0), (0.0, 0.0), FULL)
    assert abs(u * pdot[0] + v * pdot[1] + r * pdot[2]) < 1e-12


def test_without_coriolis_the_paper_model_is_fossens_relative_velocity_form() -> None:
    """C = 0 with a current: M ν̇ = τ + M_A ν̇_c, ν̇_c = [r v_c, −r u_c, 0] (old eq. 2)."""
    tau = (0.3, -0.2, 0.05)
    uc, vc, r = 0.04, -0.03, 0.5
    pdot = momentum_dot((1.0, 2.0, 0.1), (0.2, 0.1, r), tau, (uc, vc), PAPER)
    nu_c_dot = (r * vc, -r * uc, 0.0)
    # ν̇_r = M⁻¹ Ṗ, ν̇ = ν̇_r + ν̇_c  ⇒  M ν̇ = Ṗ + M ν̇_c
    lhs = [PAPER.m_diag[k] * (pdot[k] / PAPER.m_diag[k] + nu_c_dot[k]) for k in range(3)]
    rhs = [tau[k] + PAPER.a_diag[k] * nu_c_dot[k] for k in range(3)]
    np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-15)
