"""Stage 3 — link forces: quasi-steady hydrodynamics per link, summed into τ (eq. 6).

Hull segments (head, links 1–6, peduncle), in the segment's own frame with relative
velocity v = (v_t, v_y, v_z) through the water (cross-flow principle, Hoerner 1965;
Fossen 2021 uses the same strip idea for cross-flow drag):

    F_t = −½ ρ C_t S_wet |v_t| v_t                  tangential skin friction + form drag
    F_y = −½ ρ C_n A_lat  |v_n| v_y                 normal (cross-flow) drag, |v_n| = √(v_y²+v_z²)
    F_z = −½ ρ C_n A_plan |v_n| v_z

Foils (fluke, 2 flippers), in the foil's frame (x chord forward, y span, z normal), with the
water's velocity relative to the foil w = −v (span-wise component ignored):

    α = atan2(w_z, −w_x),   q = ½ ρ |w|²
    L = q S C_L(α) · (w_z, −w_x)/|w|   (⊥ w)      D = q S C_D(α) · (w_x, w_z)/|w|   (∥ w)
    C_L = (1−σ) a α + σ C_N90 sin α cos α,   C_D = C_D0 + (1−σ) (aα)²/(π e AR) + σ C_N90 sin²α
    a = 2π AR / (2 + √(AR² + 4))   (Helmbold's low-aspect-ratio lift slope)
    σ(α) = 1 / (1 + exp(−M(|α| − α_stall)))   (blend attached ↔ flat plate, Beard & McLain
                                                2012 §4.2 use the same construction)

Summation (eq. 6) over all 11 points with their moment arms p = (x, y, z) in {b}:

    τ = [X, Y, N] = [Σ F_x,  Σ F_y,  Σ (x F_y − y F_x)] = Σ G_iᵀ F_l,i   (kinematics.py)

The per-point laws run as a scalar loop over the 11 points: for arrays this small, numpy's
per-call overhead dominates (measured here: 34 µs vectorised vs 5.5 µs scalar per call).

What the 3-DOF model drops (kept only as diagnostics in `dropped_wrench`):
    Z = Σ F_z (heave: the fluke's and flippers' lift and the vertical cross-flow drag),
    K = Σ (y F_z − z F_y) (roll), M = Σ (z F_x − x F_z) (pitch).
Also not modelled: added-mass (reactive) forces of the moving links, the 3/4-chord
pitch-rate correction, unsteady (Wagner/Theodorsen) lift, and the recoil of the head from
the links' own inertia. Every force opposes or is perpendicular to its point's velocity
through the water, so with still joints the hydrodynamic power τ·ν_r is never positive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from sitl_plant.geometry import Geometry, body_segments
from sitl_plant.kinematics import N_POINTS, N_SEGMENTS, LinkKinematics


def helmbold_lift_slope(aspect_ratio: float) -> float:
    """Lift-curve slope dC_L/dα [1/rad] of a finite wing, Helmbold's equation.

    Valid from AR → 0 (slope → πAR/2, slender-wing theory) to AR → ∞ (→ 2π).
    """
    return 2.0 * math.pi * aspect_ratio / (2.0 + math.sqrt(aspect_ratio**2 + 4.0))


def ittc57_friction(reynolds: float) -> float:
    """ITTC-1957 model–ship correlation line C_f = 0.075 / (log10 Re − 2)² [-]."""
    return 0.075 / (math.log10(reynolds) - 2.0) ** 2


@dataclass(frozen=True)
class HydroConfig:
    """Hydrodynamic coefficients. These are textbook (½-including) coefficients."""

    # Hull cross-flow drag coefficient [-]; Hoerner (1965): circular cylinder in
    # subcritical cross-flow (Re_d ≈ 1e3–2e5) C_D ≈ 1.0–1.2. Our Re_d = v_n·d/ν ≈ 1e4.
    c_n: float = 1.1
    # Hull tangential coefficient on the wetted area [-]: ITTC-1957 C_f at
    # Re = 0.3 m/s · 0.758 m / 1e-6 m²/s = 2.3e5 (C_f = 0.0066), times Hoerner's
    # streamlined-body form factor 1 + 1.5 (d/l)^1.5 + 7 (d/l)^3 = 1.15 with d/l = 0.177.
    # Checked against the formula in tests/plant/test_forces.py.
    c_t: float = 0.0076
    # Foil zero-lift drag [-]; chosen: thin sections at chord Re ≈ 2–4e4 have profile drag
    # 0.015–0.03 (low-Re section data, e.g. NACA 0012 below Re 1e5).
    foil_cd0: float = 0.02
    foil_oswald_e: float = 0.9  # span efficiency [-]; chosen (tapered, near elliptic)
    # Stall angle [deg]; chosen: low-AR (2–3) wings stall late, 18–25°, lift peaks there.
    foil_alpha_stall_deg: float = 20.0
    foil_blend_m_per_rad: float = 30.0  # stall blend sharpness M [1/rad]; chosen (±4° wide)
    # Normal-force coefficient of the stalled foil as a flat plate [-]; Hoerner (1965)
    # plates of AR 1–5 normal to the flow, C_D ≈ 1.17–1.2.
    foil_cn90: float = 1.2


class HydroModel(NamedTuple):
    """Constant per-point coefficients (½ ρ × coefficient × area) [kg/m], as Python floats."""

    k_t: tuple[float, ...]  # (8) ½ρ C_t S_wet of the hull segments
    k_y: tuple[float, ...]  # (8) ½ρ C_n A_lat
    k_z: tuple[float, ...]  # (8) ½ρ C_n A_plan
    k_foil: tuple[float, ...]  # (3) ½ρ S of fluke, left and right flipper
    lift_slope: tuple[float, ...]  # (3) a [1/rad]
    induced: tuple[float, ...]  # (3) 1/(π e AR)
    alpha_stall_rad: float
    blend_m: float
    cd0: float
    cn90: float


def build_hydro_model(geom: Geometry, cfg: HydroConfig, rho_kg_m3: float) -> HydroModel:
    """Precompute the per-point coefficients from the geometry table and water density."""
    segs = body_segments(geom)
    half_rho = 0.5 * rho_kg_m3
    ar = (geom.fluke_aspect_ratio, geom.flipper_aspect_ratio, geom.flipper_aspect_ratio)
    area = (geom.fluke_area_m2, geom.flipper_area_m2, geom.flipper_area_m2)
    return HydroModel(
        k_t=tuple(half_rho * cfg.c_t * s.wetted_area_m2 for s in segs),
        k_y=tuple(half_rho * cfg.c_n * s.lateral_area_m2 for s in segs),
        k_z=tuple(half_rho * cfg.c_n * s.plan_area_m2 for s in segs),
        k_foil=tuple(half_rho * a for a in area),
        lift_slope=tuple(helmbold_lift_slope(a) for a in ar),
        induced=tuple(1.0 / (math.pi * cfg.foil_oswald_e * a) for a in ar),
        alpha_stall_rad=math.radians(cfg.foil_alpha_stall_deg),
        blend_m=cfg.foil_blend_m_per_rad,
        cd0=cfg.foil_cd0,
        cn90=cfg.foil_cn90,
    )


def foil_coefficients(
    alpha_rad: float, lift_slope: float, induced: float, hm: HydroModel
) -> tuple[float, float]:
    """C_L(α), C_D(α): attached flow (slope a, induced drag) blended into a flat plate."""
    x = -hm.blend_m * (abs(alpha_rad) - hm.alpha_stall_rad)
    sigma = 1.0 / (1.0 + math.exp(x)) if x < 700.0 else 0.0
    cl_att = lift_slope * alpha_rad
    sa = math.sin(alpha_rad)
    cl = (1.0 - sigma) * cl_att + sigma * hm.cn90 * sa * math.cos(alpha_rad)
    cd = hm.cd0 + (1.0 - sigma) * cl_att * cl_att * induced + sigma * hm.cn90 * sa * sa
    return cl, cd


def link_forces_l(v_l: list[float], hm: HydroModel) -> list[float]:
    """Force on each point in its own link frame, flat (33) [N], from v_l flat (33) [m/s]."""
    out: list[float] = []
    sqrt = math.sqrt
    for i in range(N_SEGMENTS):
        vt, vy, vz = v_l[3 * i], v_l[3 * i + 1], v_l[3 * i + 2]
        vn = sqrt(vy * vy + vz * vz)
        out += (-hm.k_t[i] * abs(vt) * vt, -hm.k_y[i] * vn * vy, -hm.k_z[i] * vn * vz)
    for j in range(N_POINTS - N_SEGMENTS):
        base = 3 * (N_SEGMENTS + j)
        wx = -v_l[base]
        wz = -v_l[base + 2]
        alpha = math.atan2(wz, -wx)
        cl, cd = foil_coefficients(alpha, hm.lift_slope[j], hm.induced[j], hm)
        kw = hm.k_foil[j] * sqrt(wx * wx + wz * wz)  # ½ρS|w|: F = kw (C_L ⊥w + C_D ∥w)
        out += (kw * (cl * wz + cd * wx), 0.0, kw * (cd * wz - cl * wx))
    return out


def link_forces(kin: LinkKinematics, stage: int, nu_r: np.ndarray, hm: HydroModel) -> np.ndarray:
    """Stage 3: τ_b = [X N, Y N, N N·m] from the per-link quasi-steady forces (eq. 6)."""
    v_l = (kin.v_joint_l[stage] + kin.g_l[stage] @ nu_r).tolist()
    tau_b: np.ndarray = kin.g_l_t[stage] @ link_forces_l(v_l, hm)
    return tau_b


def point_forces_b(kin: LinkKinematics, stage: int, nu_r: np.ndarray, hm: HydroModel) -> np.ndarray:
    """The per-point forces in {b}, (11, 3) [N] (diagnostics and tests)."""
    v_l = (kin.v_joint_l[stage] + kin.g_l[stage] @ nu_r).tolist()
    f_l = np.array(link_forces_l(v_l, hm)).reshape(N_POINTS, 3)
    f_b: np.ndarray = np.einsum("nij,nj->ni", kin.r_b[stage], f_l)
    return f_b


class DroppedWrench(NamedTuple):
    """The out-of-plane components of the link forces that the 3-DOF model drops."""

    z_n: float  # heave force Z [N], +down
    k_nm: float  # roll moment K [N·m]
    m_nm: float  # pitch moment M [N·m]


def dropped_wrench(
    kin: LinkKinematics, stage: int, nu_r: np.ndarray, hm: HydroModel
) -> DroppedWrench:
    """Z, K, M of the same forces (diagnostics; not fed to the rigid body)."""
    f = point_forces_b(kin, stage, nu_r, hm)
    p = kin.p_b[stage]
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    return DroppedWrench(
        float(f[:, 2].sum()),
        float(np.dot(y, f[:, 2]) - np.dot(z, f[:, 1])),
        float(np.dot(z, f[:, 0]) - np.dot(x, f[:, 2])),
    )


__all__ = [
    "DroppedWrench",
    "HydroConfig",
    "HydroModel",
    "build_hydro_model",
    "dropped_wrench",
    "foil_coefficients",
    "helmbold_lift_slope",
    "ittc57_friction",
    "link_forces",
    "link_forces_l",
    "point_forces_b",
]
