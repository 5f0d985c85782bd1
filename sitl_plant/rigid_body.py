"""Stage 4 — rigid body: the 3-DOF Fossen model of the paper (eq. 1–5).

    η̇ = J(ψ) ν                                            eq. (1), J from eq. (3)
    M ν̇ + C(ν_r) ν_r + D ν_r = τ + M_A ν̇_c                eq. (2), relative-velocity form

with η = [x_n, y_n, ψ], ν = [u, v, r] over ground, ν_r = ν − ν_c relative to the water and
ν_c the (uniform, NED-constant) current in {b}, whose body-frame derivative
ν̇_c = [r v_c, −r u_c, 0] comes from the rotation of {b} (Fossen 2021, ch. 10).

M (eq. 4) = M_RB + M_A = diag(m − X_u̇, m − Y_v̇, I_zz − N_ṙ). The added mass M_A comes from
Lamb's k-factors of the equivalent prolate spheroid (a = L/2, b = (W+H)/4):

    −X_u̇ = k₁ m_d,   −Y_v̇ = k₂ m_d,   −N_ṙ = k' I_d,
    m_d = (4/3) π ρ a b²  (mass of the water the spheroid displaces, 7.13 kg),
    I_d = m_d (a² + b²) / 5 (that water's moment of inertia about the minor axis).

The k-factors multiply the DISPLACED WATER mass m_d, not the robot's 6 kg: added mass is
a property of the water pushed aside by the shape (Fossen 2021, Handbook of Marine Craft
Hydrodynamics and Motion Control, 2nd ed., Lamb's k-factors for a prolate spheroid; his
MSS `imlay61`/REMUS models do the same).

D (eq. 5) = −diag(X_u, Y_v, N_r): the linear, low-speed part only. The quadratic drag of
the hull and the fins is in τ, computed per link (stage 3), so it is not repeated here.
C(ν) is off by default, as in the paper; `coriolis=True` adds the rigid-body and added-mass
Coriolis–centripetal terms (CG at the origin):

    C_RB(ν) ν   = [−m r v,  m r u,  0]
    C_A(ν_r) ν_r = [−A₂₂ v_r r,  A₁₁ u_r r,  (A₂₂ − A₁₁) u_r v_r]   (Munk moment)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from sitl_plant.geometry import Geometry


class LambFactors(NamedTuple):
    """Lamb's added-mass coefficients of a prolate spheroid [-]."""

    k1: float  # axial (surge)
    k2: float  # transverse (sway/heave)
    k_prime: float  # rotation about a minor axis (yaw/pitch)


def lamb_k_factors(a_m: float, b_m: float) -> LambFactors:
    """Lamb, Hydrodynamics (1932), in Fossen's (2021) notation; requires a > b > 0 (prolate)."""
    if not a_m > b_m > 0.0:
        raise ValueError("Lamb's prolate-spheroid factors need a > b > 0")
    e = math.sqrt(1.0 - (b_m / a_m) ** 2)
    log_term = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e * e) / e**3 * (0.5 * log_term - e)
    beta0 = 1.0 / (e * e) - (1.0 - e * e) / (2.0 * e**3) * log_term
    k1 = alpha0 / (2.0 - alpha0)
    k2 = beta0 / (2.0 - beta0)
    k_prime = (
        e**4 * (beta0 - alpha0) / ((2.0 - e * e) * (2.0 * e * e - (2.0 - e * e) * (beta0 - alpha0)))
    )
    return LambFactors(k1, k2, k_prime)


@dataclass(frozen=True)
class RigidBodyConfig:
    """Inertia and damping of the 3-DOF body."""

    # Yaw moment of inertia [kg·m²]; chosen: a uniform solid spheroid of the robot's mass,
    # I_zz = m (a² + b²)/5 = 0.178 kg·m². None → computed from the geometry.
    i_zz_kg_m2: float | None = None
    # Linear damping (eq. 5) [N·s/m, N·s/m, N·m·s]: laminar (Blasius) skin friction
    # C_f = 1.328/√Re linearised at 0.1 m/s over the spheroid's 0.254 m² wetted area,
    # ½ρ C_f S U = 0.061 N·s/m, applied to surge and sway; for yaw the same per-length
    # friction over the length, × L²/12. It only matters below ~0.05 m/s, where the
    # quadratic link drag vanishes; at the gait speeds it is < 2 % of the drag.
    x_u: float = -0.061
    y_v: float = -0.061
    n_r: float = -0.0029
    coriolis: bool = False  # include C(ν)ν (eq. 2); the paper ignores it (§III-A)


class RigidBodyModel(NamedTuple):
    """Constant matrices of eq. (2), diagonal entries only (the body is symmetric)."""

    m_kg: float  # rigid-body mass m [kg]
    m_diag: tuple[float, float, float]  # diag M = M_RB + M_A [kg, kg, kg·m²]
    a_diag: tuple[float, float, float]  # diag M_A = [−X_u̇, −Y_v̇, −N_ṙ]
    d_diag: tuple[float, float, float]  # diag D = [−X_u, −Y_v, −N_r] (≥ 0)
    coriolis: bool


def displaced_mass_kg(geom: Geometry, rho_kg_m3: float) -> float:
    """m_d = (4/3) π ρ a b², the water displaced by the equivalent spheroid [kg]."""
    return 4.0 / 3.0 * math.pi * rho_kg_m3 * geom.spheroid_a_m * geom.spheroid_b_m**2


def build_rigid_body_model(
    geom: Geometry, cfg: RigidBodyConfig, rho_kg_m3: float
) -> RigidBodyModel:
    """Eq. (4) and (5) from the geometry, Lamb's k-factors and the damping table."""
    a, b = geom.spheroid_a_m, geom.spheroid_b_m
    k = lamb_k_factors(a, b)
    m_d = displaced_mass_kg(geom, rho_kg_m3)
    i_d = m_d * (a * a + b * b) / 5.0
    m = geom.mass_kg
    i_zz = cfg.i_zz_kg_m2 if cfg.i_zz_kg_m2 is not None else m * (a * a + b * b) / 5.0
    a_diag = (k.k1 * m_d, k.k2 * m_d, k.k_prime * i_d)
    m_diag = (m + a_diag[0], m + a_diag[1], i_zz + a_diag[2])
    d_diag = (-cfg.x_u, -cfg.y_v, -cfg.n_r)
    if min(d_diag) < 0.0:
        raise ValueError("damping derivatives X_u, Y_v, N_r must be ≤ 0 (dissipative)")
    return RigidBodyModel(m, m_diag, a_diag, d_diag, cfg.coriolis)


def eta_dot(psi_rad: float, u: float, v: float, r: float) -> tuple[float, float, float]:
    """Eq. (1), (3): η̇ = J(ψ) ν → (ẋ_n m/s, ẏ_n m/s, ψ̇ rad/s)."""
    c = math.cos(psi_rad)
    s = math.sin(psi_rad)
    return (c * u - s * v, s * u + c * v, r)


def nu_dot(
    nu: tuple[float, float, float],
    tau_b: tuple[float, float, float],
    v_current_b: tuple[float, float],
    rb: RigidBodyModel,
) -> tuple[float, float, float]:
    """Eq. (2) solved for ν̇ (M is diagonal) → (u̇ m/s², v̇ m/s², ṙ rad/s²).

    nu = (u, v, r) over ground; tau_b = (X, Y, N) from eq. (6); v_current_b = (u_c, v_c).
    """
    u, v, r = nu
    uc, vc = v_current_b
    ur, vr = u - uc, v - vc
    d0, d1, d2 = rb.d_diag
    a11, a22 = rb.a_diag[0], rb.a_diag[1]
    fx = tau_b[0] - d0 * ur + a11 * (r * vc)  # + M_A ν̇_c, ν̇_c = [r v_c, −r u_c, 0]
    fy = tau_b[1] - d1 * vr - a22 * (r * uc)
    fn = tau_b[2] - d2 * r
    if rb.coriolis:
        m = rb.m_kg
        fx -= -m * r * v - a22 * vr * r
        fy -= m * r * u + a11 * ur * r
        fn -= (a22 - a11) * ur * vr
    m0, m1, m2 = rb.m_diag
    return (fx / m0, fy / m1, fn / m2)
