"""Restoring forces of the 6-DOF plant, and the pool's free surface and floor.

**Weight.** Each rigid body k of the chain (inertia.py: the head and the hull links; the
fins' own mass is neglected there) weighs m_k g at its centre of gravity: on its axis at its
centre of mass x_k (`ChainInertia.com_x_m`, from the vehicle file's masses — uniform density
for the dolphin, so it is the link's centre of volume), lowered by `ballast_below_m` along
the link's own z when a trim asks for it (`RigidBodyConfig.ballast_below_m`; the file's CG
is its CB, so 0 by default).

**Buoyancy.** Each hull link's volume is cut into `N_BUOYANCY_SLICES` (200) elliptic slices (the
hull's half-width w(s) and half-height h(s), midpoint rule); slice i of volume dV_i floats
with ρ g dV_i f_i at its centre, f_i its submerged fraction. Fully under water the forces of
a link sum to its buoyancy at its centre of volume. With the free surface at z = 0 (NED,
+ down), a slice whose centre is at depth z_i and whose section reaches H_i above and below
it, H_i = √((w_i e_y·d)² + (h_i e_z·d)²) (d: the vertical in the slice's frame; an ellipse
cut by a line keeps the area fraction of the unit disk it maps to), is submerged by

    f(ζ) = (π/2 + asin ζ + ζ √(1 − ζ²)) / π,    ζ = clip(z_i / H_i, −1, 1)

(the circular segment). Its buoyancy acts at the slice's centre: for a circular section
the segment's centroid is on the vertical through it, so the moment is exact; for an
elliptic section heeled in roll the small sideways shift of the centroid (the waterplane's
roll stiffness of a surfaced hull) is not modelled.

**What else the surface does** (six_dof.py): a hull segment's hydrodynamic forces (friction,
cross-flow drag) are scaled by its submerged volume fraction, and a foil's by a fraction
ramped over ± its semi-chord about the surface — no force on the dry part. The added mass
stays that of the deep body (near the surface it is smaller: not modelled), and there are no
waves (no wave-making resistance, no wave forces).

**The floor** at the pool's depth (0.45 m, world.py) is a contact like the walls: after every
substep the outline points (nose, joints, tail tip, fins' tips) are moved back above it and
the velocity into it is removed (`six_dof_kernel.contact`). Floor and walls act together,
in the pool (`WorldConfig.walls`); open water has neither.
"""

from __future__ import annotations

import itertools
import math
from typing import NamedTuple

import numpy as np

from sitl_plant.geometry import Geometry, body_segments, segment_edges
from sitl_plant.inertia import N_SLICES, ChainInertia

#: Slices per hull link for the buoyancy: the mass's own (inertia.py, midpoint rule), so that
#: the buoyancy's volume and centroid are the mass's to rounding — a neutral trim is neutral
#: to the last digit (fewer slices leave CB and CG some µm apart, enough for a slow pitch)
N_BUOYANCY_SLICES = N_SLICES


class RestoringModel(NamedTuple):
    """Constants of the restoring forces, derived once."""

    gravity_mps2: float
    rho_kg_m3: float
    mass_kg: np.ndarray  # (K,) each body's rigid mass [kg]
    cg_local: np.ndarray  # (K, 3) its centre of gravity from its reference point, own axes [m]
    slice_frame: np.ndarray  # (N,) the body (frame) each buoyancy slice belongs to
    slice_x_m: np.ndarray  # (N,) its position along the link axis from the reference point [m]
    slice_volume_m3: np.ndarray  # (N,)
    slice_half_width_m: np.ndarray  # (N,)
    slice_half_height_m: np.ndarray  # (N,)
    segment_volume_m3: np.ndarray  # (S,) each hull segment's volume (segment k = frame k)


def build_restoring_model(
    geom: Geometry,
    chain: ChainInertia,
    rho_kg_m3: float,
    gravity_mps2: float,
    ballast_below_m: float,
) -> RestoringModel:
    """Weights from the chain's masses, buoyancy slices from the hull's shape."""
    segs = body_segments(geom)
    frames, xs, vols, hws, hhs, seg_vol = [], [], [], [], [], []
    for k, (s0, s1) in enumerate(itertools.pairwise(segment_edges(geom))):
        ds = (s1 - s0) / N_BUOYANCY_SLICES
        s = s0 + ds * (np.arange(N_BUOYANCY_SLICES) + 0.5)
        hw, hh = geom.half_widths(s), geom.half_heights(s)
        dv = math.pi * hw * hh * ds
        frames.append(np.full(N_BUOYANCY_SLICES, k))
        xs.append(segs[k].centroid_m - s)
        vols.append(dv)
        hws.append(hw)
        hhs.append(hh)
        seg_vol.append(float(dv.sum()))
    cg = np.zeros((chain.mass_kg.shape[0], 3))
    cg[:, 0] = chain.com_x_m
    cg[:, 2] = np.where(chain.mass_kg > 0.0, ballast_below_m, 0.0)
    return RestoringModel(
        gravity_mps2=gravity_mps2,
        rho_kg_m3=rho_kg_m3,
        mass_kg=np.asarray(chain.mass_kg, dtype=float),
        cg_local=cg,
        slice_frame=np.concatenate(frames).astype(np.intp),
        slice_x_m=np.concatenate(xs),
        slice_volume_m3=np.concatenate(vols),
        slice_half_width_m=np.concatenate(hws),
        slice_half_height_m=np.concatenate(hhs),
        segment_volume_m3=np.array(seg_vol),
    )


def submerged_fraction(zeta: np.ndarray) -> np.ndarray:
    """f(ζ): the fraction of the unit disk below a line ζ radii above its centre [-]."""
    z = np.clip(zeta, -1.0, 1.0)
    out: np.ndarray = (0.5 * math.pi + np.arcsin(z) + z * np.sqrt(1.0 - z * z)) / math.pi
    return out


class SliceGeometry(NamedTuple):
    """The buoyancy slices in {b} for one joint configuration (joint-only, per RK4 stage),
    or for a batch of them (a leading axis on each array)."""

    p_b: np.ndarray  # (N, 3) slice centres in {b} [m]
    y_axis_b: np.ndarray  # (N, 3) the slice's link y axis in {b}
    z_axis_b: np.ndarray  # (N, 3) … and its z axis
    cg_b: np.ndarray  # (K, 3) the bodies' centres of gravity in {b} [m]


def slice_geometry(ref_p_b: np.ndarray, frames: np.ndarray, rm: RestoringModel) -> SliceGeometry:
    """Slices and CGs in {b} from every body's reference point (…, K, 3) and frame
    (…, K, 3, 3) (the hull links' first: slice frames index them); leading axes batch."""
    k = rm.slice_frame
    axes = [frames[..., a][..., k, :] for a in range(3)]  # each slice's link axes in {b}
    p = ref_p_b[..., k, :] + rm.slice_x_m[:, None] * axes[0]
    cg = ref_p_b + np.einsum("...kij,kj->...ki", frames, rm.cg_local)
    return SliceGeometry(p, axes[1], axes[2], cg)


class Restoring(NamedTuple):
    """The restoring wrench and what the surface leaves wet."""

    wrench_b: np.ndarray  # (6,) [X, Y, Z N, K, M, N N·m] about the body origin, in {b}
    segment_wet: np.ndarray  # (S,) each hull segment's submerged volume fraction [-]
    buoyancy_n: float  # the total buoyancy [N]


def restoring_wrench(
    depth_m: float, down_b: np.ndarray, sg: SliceGeometry, rm: RestoringModel
) -> Restoring:
    """Weight and buoyancy about the body origin at this depth and attitude.

    depth_m: the body origin's NED z; down_b: NED's z axis seen in {b}, Rᵀ e_z (3,).
    """
    z = depth_m + sg.p_b @ down_b
    half = np.sqrt(
        (rm.slice_half_width_m * (sg.y_axis_b @ down_b)) ** 2
        + (rm.slice_half_height_m * (sg.z_axis_b @ down_b)) ** 2
    )
    wet = submerged_fraction(z / np.maximum(half, 1e-9))
    lift = rm.rho_kg_m3 * rm.gravity_mps2 * rm.slice_volume_m3 * wet  # (N,) up, along −down
    weight = rm.mass_kg * rm.gravity_mps2  # (K,) along +down
    force = (float(weight.sum()) - float(lift.sum())) * down_b
    arm = weight @ sg.cg_b - lift @ sg.p_b  # Σ r_i × (f_i d) = (Σ f_i r_i) × d
    d = down_b
    moment = np.array(
        (
            arm[1] * d[2] - arm[2] * d[1],
            arm[2] * d[0] - arm[0] * d[2],
            arm[0] * d[1] - arm[1] * d[0],
        )
    )
    seg_wet = (
        np.bincount(
            rm.slice_frame,
            weights=rm.slice_volume_m3 * wet,
            minlength=rm.segment_volume_m3.shape[0],
        )
        / rm.segment_volume_m3
    )
    return Restoring(np.concatenate((force, moment)), seg_wet, float(lift.sum()))


__all__ = [
    "N_BUOYANCY_SLICES",
    "Restoring",
    "RestoringModel",
    "SliceGeometry",
    "build_restoring_model",
    "restoring_wrench",
    "slice_geometry",
    "submerged_fraction",
]
