"""Stage 4 — rigid body: Lamb's k-factors, M, D, Coriolis, eq. (1)–(3)."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from sitl_plant.geometry import Geometry
from sitl_plant.rigid_body import (
    RigidBodyConfig,
    build_rigid_body_model,
    displaced_mass_kg,
    eta_dot,
    lamb_k_factors,
    nu_dot,
)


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


def test_mass_matrix_uses_the_displaced_water_mass() -> None:
    g = Geometry()
    rb = build_rigid_body_model(g, RigidBodyConfig(), 1000.0)
    m_d = displaced_mass_kg(g, 1000.0)
    assert math.isclose(m_d, 7.127, abs_tol=0.01)
    k = lamb_k_factors(g.spheroid_a_m, g.spheroid_b_m)
    assert math.isclose(rb.m_diag[0], 6.0 + k.k1 * m_d)
    assert math.isclose(rb.m_diag[1], 6.0 + k.k2 * m_d)


def test_eta_dot_rotates_body_velocity_into_ned() -> None:
    xd, yd, psid = eta_dot(math.pi / 2, 1.0, 0.0, 0.2)  # heading east, surging
    assert math.isclose(xd, 0.0, abs_tol=1e-15) and math.isclose(yd, 1.0) and psid == 0.2


@given(st.floats(-1, 1), st.floats(-1, 1), st.floats(-2, 2))
def test_coriolis_does_no_work(u, v, r) -> None:
    g = Geometry()
    on = build_rigid_body_model(g, RigidBodyConfig(coriolis=True, x_u=0, y_v=0, n_r=0), 1000.0)
    acc = np.array(nu_dot((u, v, r), (0.0, 0.0, 0.0), (0.0, 0.0), on))
    kinetic_rate = float(np.dot(np.array(on.m_diag) * acc, [u, v, r]))
    assert abs(kinetic_rate) < 1e-12


def test_linear_damping_decelerates() -> None:
    rb = build_rigid_body_model(Geometry(), RigidBodyConfig(), 1000.0)
    du, dv, dr = nu_dot((0.1, -0.1, 0.2), (0.0, 0.0, 0.0), (0.0, 0.0), rb)
    assert du < 0 < dv and dr < 0
