"""Stage 3 — link forces: viscous and lifting forces per link, summed into τ (eq. 6).

The reactive (added-mass) forces are not here: they are the water's share of the body's
momentum (inertia.py, rigid_body.py). What acts here is what the water does beyond ideal
flow: friction, cross-flow drag, and the foils' circulatory lift and drag.

Hull segments (head, links 1–6, peduncle), in the segment's own frame with relative
velocity v = (v_t, v_y, v_z) through the water (cross-flow principle, Hoerner 1965;
Fossen 2021 uses the same strip idea for cross-flow drag):

    F_t = −½ ρ C_f(Re) (1 + k) S_wet |v_t| v_t    skin friction + form drag, the ONLY friction
    F_y = −½ ρ C_n A_lat  |v_n| v_y                normal (cross-flow) drag, |v_n| = √(v_y²+v_z²)
    F_z = −½ ρ C_n A_plan |v_n| v_z

    C_f = 0.075 / (log₁₀ Re − 2)²   (ITTC-1957),  Re = |u_r| L / ν   (the hull's, one for all)
    1 + k = 1 + 1.5 (d/l)^1.5 + 7 (d/l)³   (Hoerner's streamlined-body form factor, 1.15)

Foils (the dolphin's fluke and 2 flippers; a fish's caudal fin): unsteady lift and drag at
the quarter chord, foils.py, each with its own planform and polar from the vehicle file.

Summation (eq. 6) over all points with their moment arms p = (x, y, z) in {b}:

    τ = [X, Y, N] = [Σ F_x,  Σ F_y,  Σ (x F_y − y F_x)] = Σ G_iᵀ F_l,i   (kinematics.py)

The per-point laws run as a scalar loop over the points, compiled with the rest of the
step (compiled.py); the number of segments and foils is the length of their arrays.

What the 3-DOF model drops (kept only as diagnostics in `dropped_wrench`):
    Z = Σ F_z (heave: the fluke's and flippers' lift and the vertical cross-flow drag),
    K = Σ (y F_z − z F_y) (roll), M = Σ (z F_x − x F_z) (pitch).
With still joints and the foils' states settled, every force opposes or is perpendicular to
its point's velocity through the water, so the hydrodynamic power τ·ν_r is never positive.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from sitl_plant.compiled import jit_inline
from sitl_plant.foils import (
    N_FOIL_STATES,
    FoilCoefficients,
    FoilDynamicsConfig,
    foil_step,
    fold_angle,
    static_states,
)
from sitl_plant.geometry import Geometry, body_segments, helmbold_lift_slope
from sitl_plant.kinematics import (
    HORIZONTAL_AXES,
    VERTICAL_AXES,
    LinkKinematics,
    link_velocity_l,
)


@jit_inline
def ittc57_friction(reynolds: float) -> float:
    """ITTC-1957 model–ship correlation line C_f = 0.075 / (log10 Re − 2)² [-]."""
    return 0.075 / (math.log10(reynolds) - 2.0) ** 2


def hoerner_form_factor(d_over_l: float) -> float:
    """Streamlined-body form factor 1 + k = 1 + 1.5 (d/l)^1.5 + 7 (d/l)³ (Hoerner 1965)."""
    return 1.0 + 1.5 * d_over_l**1.5 + 7.0 * d_over_l**3


@dataclass(frozen=True)
class HydroConfig:
    """The water's and the models' constants; the vehicle's own coefficients (hull C_n, form
    factor, every foil's planform and polar) are in its file (`Geometry`). Textbook
    (½-including) coefficients."""

    # Kinematic viscosity of the pool's fresh water [m²/s]: 1.0034e-6 at 20 °C (ITTC
    # 7.5-02-01-03, fresh water properties).
    kinematic_viscosity_m2_s: float = 1.0034e-6
    # ITTC-1957 is a turbulent-flow line; below this hull Reynolds number (|u_r| < 0.13 m/s,
    # nearly at rest) the coefficient is held at its value there instead of growing.
    reynolds_min: float = 1.0e5
    foil_dynamics: FoilDynamicsConfig = field(default_factory=FoilDynamicsConfig)


K_T, K_Y, K_Z = 0, 1, 2  # the columns of HydroModel.k_seg


class HydroModel(NamedTuple):
    """Constant per-point coefficients (½ ρ × coefficient × area) [kg/m]: arrays, one entry
    per hull segment (S) or per foil (F), so that any vehicle runs on one compiled step."""

    # (S, 3) per hull segment: ½ρ (1 + k) S_wet (× C_f(Re) per stage), ½ρ C_n A_lat,
    # ½ρ C_n A_plan (columns K_T, K_Y, K_Z). One table, not three arrays, and likewise for
    # the foils: the compiled step counts a reference to every array of the model it
    # passes, twelve force evaluations a step (the vehicle files' step was 12 % slower
    # than the fixed-size one before they were packed).
    k_seg: np.ndarray
    # (F, 8) every foil's FoilCoefficients, in that named tuple's order (`foil_coefficients`)
    foil_table: np.ndarray
    foil_axes: np.ndarray  # (F, 2) per foil: the frame it rides on, that frame's span column
    length_over_nu: float  # L/ν: Re = |u_r| L/ν [s/m]
    reynolds_min: float
    foil_dynamics: FoilDynamicsConfig


def build_hydro_model(geom: Geometry, cfg: HydroConfig, rho_kg_m3: float) -> HydroModel:
    """Precompute the per-point coefficients from the geometry table and water density."""
    segs = body_segments(geom)
    half_rho = 0.5 * rho_kg_m3
    form = (
        hoerner_form_factor(2.0 * geom.spheroid_b_m / geom.length_m)
        if geom.form_factor is None
        else geom.form_factor
    )
    foils = [
        FoilCoefficients(
            k_foil=half_rho * f.area_m2,
            half_chord_m=0.5 * f.chord_m,
            lift_slope=f.lift_slope_per_rad,
            induced=1.0 / (math.pi * f.span_efficiency * f.aspect_ratio),
            alpha_stall_rad=f.stall_rad,
            blend_m=f.blend_per_rad,
            cd0=f.cd0,
            cn90=f.cn90,
        )
        for f in geom.foils
    ]
    cn = [link.cross_flow_cn for link in geom.links]

    arrays = HydroModel(
        k_seg=np.array(
            [
                (
                    half_rho * form * s.wetted_area_m2,
                    half_rho * c * s.lateral_area_m2,
                    half_rho * c * s.plan_area_m2,
                )
                for c, s in zip(cn, segs, strict=True)
            ]
        ).reshape(-1, 3),
        foil_table=np.array(foils, dtype=float).reshape(-1, len(FoilCoefficients._fields)),
        foil_axes=np.array(
            [
                (f.frame, (VERTICAL_AXES if f.vertical else HORIZONTAL_AXES)[1][0])
                for f in geom.foils
            ],
            dtype=np.intp,
        ).reshape(-1, 2),
        length_over_nu=geom.length_m / cfg.kinematic_viscosity_m2_s,
        reynolds_min=cfg.reynolds_min,
        foil_dynamics=cfg.foil_dynamics,
    )
    for arr in arrays:
        if isinstance(arr, np.ndarray):
            arr.setflags(write=False)
    return arrays


@jit_inline
def foil_coefficients(hm: HydroModel, j: int) -> FoilCoefficients:
    """Foil j's constants as the named tuple foils.py takes."""
    t = hm.foil_table  # element by element: a row view would be one more counted array
    return FoilCoefficients(t[j, 0], t[j, 1], t[j, 2], t[j, 3], t[j, 4], t[j, 5], t[j, 6], t[j, 7])


def n_segments(hm: HydroModel) -> int:
    return int(hm.k_seg.shape[0])


def n_foils(hm: HydroModel) -> int:
    return int(hm.foil_table.shape[0])


@jit_inline
def hull_friction_coefficient(u_r_mps: float, hm: HydroModel) -> float:
    """C_f of the hull at its surge speed through the water (ITTC-1957 on Re_L) [-]."""
    return ittc57_friction(max(abs(u_r_mps) * hm.length_over_nu, hm.reynolds_min))


def initial_foil_states(count: int) -> np.ndarray:
    """States (4·count,) of foils at rest in still water: no circulation, attached flow."""
    return np.array((0.0, 0.0, 0.0, 1.0) * count)


@jit_inline
def foil_pitch_rates(kin: LinkKinematics, stage: int, r_radps: float, hm: HydroModel) -> np.ndarray:
    """Ω about each foil's span (its frame's joints + the body's yaw rate seen in it) (F,)
    [rad/s]."""
    w, ez = kin.omega_joint_l, kin.ez_l
    axes = hm.foil_axes
    count = axes.shape[0]
    rates = np.empty(count)
    for j in range(count):
        frame, axis = axes[j, 0], axes[j, 1]
        rates[j] = w[stage, frame, axis] + ez[stage, frame, axis] * r_radps
    return rates


@jit_inline  # inlined into the step's 12 force evaluations: a call would count a reference
def link_forces_l(  # to each of the model's arrays, and pass them all, every time
    v_l: np.ndarray,
    pitch_rates: np.ndarray,
    foil_states: np.ndarray,
    c_f: float,
    hm: HydroModel,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-point forces in their link frames, flat (3P,) [N], and the foil states' rates (4F,).

    v_l: velocities of the P points through the water in their link frames, flat (3P,);
    pitch_rates: Ω about the F foils' spans; foil_states: (4F,) = 4 per foil; c_f: hull
    friction.
    """
    k = hm.k_seg
    n_seg = k.shape[0]
    count = hm.foil_table.shape[0]
    out = np.empty(3 * (n_seg + count))
    for i in range(n_seg):
        vt, vy, vz = v_l[3 * i], v_l[3 * i + 1], v_l[3 * i + 2]
        vn = math.sqrt(vy * vy + vz * vz)
        out[3 * i] = -c_f * k[i, K_T] * abs(vt) * vt
        out[3 * i + 1] = -k[i, K_Y] * vn * vy
        out[3 * i + 2] = -k[i, K_Z] * vn * vz
    rates = np.empty(N_FOIL_STATES * count)
    for j in range(count):
        base = 3 * (n_seg + j)
        first = N_FOIL_STATES * j
        force, dstates = foil_step(
            (v_l[base], v_l[base + 1], v_l[base + 2]),
            pitch_rates[j],
            (
                foil_states[first],
                foil_states[first + 1],
                foil_states[first + 2],
                foil_states[first + 3],
            ),
            foil_coefficients(hm, j),
            hm.foil_dynamics,
        )
        for a in range(3):
            out[base + a] = force[a]
        for a in range(N_FOIL_STATES):
            rates[first + a] = dstates[a]
    return out, rates


@jit_inline
def link_forces(
    kin: LinkKinematics,
    stage: int,
    nu_r: np.ndarray,
    foil_states: np.ndarray,
    hm: HydroModel,
) -> tuple[np.ndarray, np.ndarray]:
    """Stage 3: τ_b = [X N, Y N, N N·m] (eq. 6) and the foil states' rates (4F,)."""
    v_l = link_velocity_l(kin, stage, nu_r)
    c_f = hull_friction_coefficient(nu_r[0], hm)
    pitch_rates = foil_pitch_rates(kin, stage, nu_r[2], hm)
    f_l, rates = link_forces_l(v_l, pitch_rates, foil_states, c_f, hm)
    g_t = kin.g_l_t[stage]
    x_n = y_n = n_nm = 0.0  # τ = Gᵀ F
    for row in range(f_l.shape[0]):
        x_n += g_t[0, row] * f_l[row]
        y_n += g_t[1, row] * f_l[row]
        n_nm += g_t[2, row] * f_l[row]
    return np.array((x_n, y_n, n_nm)), rates


def point_forces_b(
    kin: LinkKinematics,
    stage: int,
    nu_r: np.ndarray,
    hm: HydroModel,
    foil_states: np.ndarray | None = None,
) -> np.ndarray:
    """The per-point forces in {b}, (P, 3) [N] (diagnostics and tests).

    foil_states None: the foils' states settled at their static values for this flow.
    """
    nu_r = np.asarray(nu_r, dtype=np.float64)
    v_l = link_velocity_l(kin, stage, nu_r)
    rates = foil_pitch_rates(kin, stage, float(nu_r[2]), hm)
    if foil_states is None:
        foil_states = settled_foil_states(v_l, rates, hm)
    c_f = hull_friction_coefficient(float(nu_r[0]), hm)
    f_l = link_forces_l(v_l, rates, np.asarray(foil_states, dtype=np.float64), c_f, hm)[0]
    f_b: np.ndarray = np.einsum("nij,nj->ni", kin.r_b[stage], f_l.reshape(-1, 3))
    return f_b


def settled_foil_states(
    v_l: np.ndarray | Sequence[float], pitch_rates: np.ndarray | Sequence[float], hm: HydroModel
) -> np.ndarray:
    """The foils' states (4F,) in a steady flow with these velocities (what they relax to)."""
    out: list[float] = []
    n_seg = n_segments(hm)
    for j in range(n_foils(hm)):
        base = 3 * (n_seg + j)
        wx, wz = -float(v_l[base]), -float(v_l[base + 2])
        fc = foil_coefficients(hm, j)
        alpha_34 = fold_angle(wz - fc.half_chord_m * float(pitch_rates[j]), wx)
        out += static_states(alpha_34, fc, hm.foil_dynamics)
    return np.array(out)


class DroppedWrench(NamedTuple):
    """The out-of-plane components of the link forces that the 3-DOF model drops."""

    z_n: float  # heave force Z [N], +down
    k_nm: float  # roll moment K [N·m]
    m_nm: float  # pitch moment M [N·m]


def dropped_wrench(
    kin: LinkKinematics,
    stage: int,
    nu_r: np.ndarray,
    hm: HydroModel,
    foil_states: np.ndarray | None = None,
) -> DroppedWrench:
    """Z, K, M of the same forces (diagnostics; not fed to the rigid body)."""
    f = point_forces_b(kin, stage, nu_r, hm, foil_states)
    p = kin.p_b[stage]
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    return DroppedWrench(
        float(f[:, 2].sum()),
        float(np.dot(y, f[:, 2]) - np.dot(z, f[:, 1])),
        float(np.dot(z, f[:, 0]) - np.dot(x, f[:, 2])),
    )


__all__ = [
    "K_T",
    "K_Y",
    "K_Z",
    "DroppedWrench",
    "HydroConfig",
    "HydroModel",
    "build_hydro_model",
    "dropped_wrench",
    "foil_coefficients",
    "foil_pitch_rates",
    "helmbold_lift_slope",
    "hoerner_form_factor",
    "hull_friction_coefficient",
    "initial_foil_states",
    "ittc57_friction",
    "link_forces",
    "link_forces_l",
    "n_foils",
    "n_segments",
    "point_forces_b",
    "settled_foil_states",
]
