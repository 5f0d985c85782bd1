"""Stage 4 — rigid body: the 3-DOF Fossen model of the paper (eq. 1–5), in two forms.

Both are written in the body's generalised momentum P = [p_x, p_y, h_z] (linear momentum in
{b} and angular momentum about the body origin, of the robot and the water it carries
along), measured in the frame that moves with the (uniform, NED-constant) current — an
inertial frame — so that ν_r = ν − ν_c, the velocity relative to the water, is what
everything responds to:

    η̇ = J(ψ) ν                                               eq. (1), J from eq. (3)
    P = M ν_r + b,       ν_r = M⁻¹ (P − b)

**full** (the default): the articulated body of inertia.py — M = M(θ) follows the bend
(rigid links, centre of mass, I_zz, and the added mass of every strip and foil in its own
direction), b = b(θ, θ̇) is the momentum of the joint motion — with Kirchhoff's equations
(Lamb 1932 §124; Fossen 2021 §6.3 for the rigid-body and added-mass Coriolis–centripetal
terms, Munk moment included; Kanso et al. 2005, J. Nonlinear Sci. 15, for articulated
bodies with prescribed shape changes):

    ṗ_x = X + r p_y,    ṗ_y = Y − r p_x,    ḣ_z = N + v_r p_x − u_r p_y

With a straight body (b = 0, M diagonal) these are exactly M ν̇_r + C_RB ν_r + C_A ν_r = τ;
with joints moving, a change of b is the head's recoil; with ρ = 0 and τ = 0 the momentum of
the chain is conserved, so its centre of mass stays put (tests/plant/test_recoil.py). The
reactive forces of the strips are never applied explicitly: they are in M(θ) and b, which
keeps the integration stable however large they are.

**paper** (`--model paper`): eq. (1)–(5) as the paper writes them — the straight body's
constant M = diag(m − X_u̇, m − Y_v̇, I_zz − N_ṙ) from Lamb's k-factors of the equivalent
prolate spheroid (eq. 4), b = 0, and the Coriolis matrix ignored (§III-A):

    M ν̇ = τ + M_A ν̇_c          (Fossen's relative-velocity form with C = 0)

written here as Ṗ = τ − M_RB ν̇_c, ν̇_c = [r v_c, −r u_c, 0] (the current seen from the
turning body). Eq. (5)'s damping D(ν)ν is the hull's drag, which both models take from the
per-link forces of eq. (6) (stage 3) — friction is counted once, there.

Lamb's k-factors (paper model; and the sway correction of the strips in the full one):
−X_u̇ = k₁ m_d, −Y_v̇ = k₂ m_d, −N_ṙ = k′ m_d (a² + b²)/5, with m_d = (4/3)πρab² the water
the spheroid displaces (7.13 kg) — the k-factors multiply the displaced water, not the
robot's 6 kg (Fossen 2021; his MSS `imlay61`/REMUS models do the same).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from sitl_plant.compiled import jit_inline
from sitl_plant.geometry import Geometry
from sitl_plant.inertia import displaced_mass_kg, lamb_k_factors

#: The rigid-body models: the planar full and paper ones (this module), and the articulated
#: body in six degrees of freedom (six_dof.py), which has its own state and step.
PLANAR_MODELS = ("full", "paper")
SIX_DOF = "6dof"
PLANT_MODELS = (*PLANAR_MODELS, SIX_DOF)


@dataclass(frozen=True)
class RigidBodyConfig:
    """Which rigid-body model, and the paper model's yaw inertia."""

    model: str = "full"  # "full" (articulated, Coriolis) | "paper" (eq. 1–5 as written)
    # Coriolis–centripetal terms; None: the model's own choice (full: on, paper: off). Set
    # it to see one assumption at a time (e.g. the paper's straight body with Coriolis).
    coriolis: bool | None = None
    # The paper model's yaw moment of inertia [kg·m²]; None: a uniform solid spheroid of the
    # robot's mass, I_zz = m (a² + b²)/5 = 0.178 kg·m².
    i_zz_kg_m2: float | None = None
    # 6-DOF model only (six_dof.py, restoring.py): the acceleration of gravity [m/s²], the
    # standard 9.80665 (CGPM 1901; what the IMU's HIL_SENSOR reads at rest, hil.py); 0 for
    # the vacuum tests
    gravity_mps2: float = 9.80665
    # 6-DOF only: every link's mass lowered by this much below its centre of volume [m] (BG:
    # ballast); the vehicle file's CG is its CB (uniform density), so 0 unless a trim asks
    ballast_below_m: float = 0.0

    def __post_init__(self) -> None:
        if self.model not in PLANT_MODELS:
            raise ValueError(f"plant model must be one of {PLANT_MODELS}, got {self.model!r}")
        if not (self.gravity_mps2 >= 0.0 and math.isfinite(self.ballast_below_m)):
            raise ValueError("gravity must be ≥ 0 and the ballast offset finite")

    @property
    def articulated(self) -> bool:
        """True for the full model: M(θ) and b(θ, θ̇) of the chain."""
        return self.model == "full"

    @property
    def with_coriolis(self) -> bool:
        """Whether Kirchhoff's ω×P and v×P terms act."""
        return self.articulated if self.coriolis is None else self.coriolis


class RigidBodyModel(NamedTuple):
    """Constants of stage 4, derived once."""

    articulated: bool
    coriolis: bool
    m_kg: float  # the robot's mass m [kg]
    m_diag: tuple[float, float, float]  # paper model: diag M = M_RB + M_A [kg, kg, kg·m²]
    a_diag: tuple[float, float, float]  # paper model: diag M_A = [−X_u̇, −Y_v̇, −N_ṙ]


def build_rigid_body_model(
    geom: Geometry, cfg: RigidBodyConfig, rho_kg_m3: float
) -> RigidBodyModel:
    """Eq. (4) from the geometry and Lamb's k-factors. (The full model's chain is
    `inertia.build_chain_inertia`.)"""
    a, b = geom.spheroid_a_m, geom.spheroid_b_m
    k1, k2, k_prime = lamb_k_factors(a, b)
    m_d = displaced_mass_kg(geom, rho_kg_m3)
    i_d = m_d * (a * a + b * b) / 5.0
    m = geom.mass_kg
    i_zz = cfg.i_zz_kg_m2 if cfg.i_zz_kg_m2 is not None else m * (a * a + b * b) / 5.0
    a_diag = (k1 * m_d, k2 * m_d, k_prime * i_d)
    m_diag = (m + a_diag[0], m + a_diag[1], i_zz + a_diag[2])
    return RigidBodyModel(cfg.articulated, cfg.with_coriolis, m, m_diag, a_diag)


@jit_inline
def eta_dot(psi_rad: float, u: float, v: float, r: float) -> tuple[float, float, float]:
    """Eq. (1), (3): η̇ = J(ψ) ν → (ẋ_n m/s, ẏ_n m/s, ψ̇ rad/s)."""
    c = math.cos(psi_rad)
    s = math.sin(psi_rad)
    return (c * u - s * v, s * u + c * v, r)


@jit_inline
def momentum_dot(
    p: tuple[float, float, float],
    nu_r: tuple[float, float, float],
    tau_b: tuple[float, float, float],
    v_current_b: tuple[float, float],
    rb: RigidBodyModel,
    m_rb_nu_c_dot: tuple[float, float, float] | None = None,
) -> tuple[float, float, float]:
    """Ṗ = (ṗ_x N, ṗ_y N, ḣ_z N·m) from P, ν_r = (u_r, v_r, r), τ (eq. 6) and the current.

    With Coriolis: Kirchhoff's equations. Without: Ṗ = τ − M_RB ν̇_c, where M_RB ν̇_c is
    `m_rb_nu_c_dot` if given (the articulated body's rigid mass matrix times ν̇_c), else
    the straight body's m ν̇_c.
    """
    x, y, n = tau_b
    if rb.coriolis:
        u_r, v_r, r = nu_r
        return (x + r * p[1], y - r * p[0], n + v_r * p[0] - u_r * p[1])
    uc, vc = v_current_b
    if uc == 0.0 and vc == 0.0:
        return (x, y, n)
    if m_rb_nu_c_dot is None:
        r = nu_r[2]
        m = rb.m_kg
        straight = (m * r * vc, -m * r * uc, 0.0)
        return (x - straight[0], y - straight[1], n - straight[2])
    return (x - m_rb_nu_c_dot[0], y - m_rb_nu_c_dot[1], n - m_rb_nu_c_dot[2])


def straight_body_terms(rb: RigidBodyModel) -> tuple[np.ndarray, np.ndarray]:
    """The paper model's M⁻¹ (3, 3) and M (3, 3): constant, diagonal (eq. 4)."""
    m = np.diag(rb.m_diag)
    return np.diag(1.0 / np.asarray(rb.m_diag)), m


__all__ = [
    "PLANAR_MODELS",
    "PLANT_MODELS",
    "SIX_DOF",
    "RigidBodyConfig",
    "RigidBodyModel",
    "build_rigid_body_model",
    "displaced_mass_kg",
    "eta_dot",
    "lamb_k_factors",
    "momentum_dot",
    "straight_body_terms",
]
