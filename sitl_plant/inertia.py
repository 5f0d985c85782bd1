"""Stage 4 input — the inertia of the articulated body and of the water it carries along.

The full model treats the robot as a chain of 1 + n rigid bodies (the head, the hull links,
the fins' links — the dolphin's 10: head, links 1–7, the two flippers; frames of
`kinematics.py`) whose joint motion is prescribed by the servos. Each body
k carries, about its reference point o_k and in its own axes, one symmetric 6×6 inertia

    I_k = I_k^RB + I_k^A      acting on its twist V_k = [v_o (3), Ω (3)] relative to the water

so that its momentum (rigid body + the water it moves, the reactive "virtual mass" of
Lighthill's strip theory) is I_k V_k. Both parts are integrated strip by strip along the
link axis x (forward, from o_k), for a strip at x with masses (m_t, m_y, m_z) for motion along
x, y, z (a point mass has m_t = m_y = m_z; a strip of water only m_y, m_z):

    v_strip = v_o + Ω × (x e_x) = (v_x,  v_y + x Ω_z,  v_z − x Ω_y)
    → I[0,0] += m_t,   [v_y, Ω_z] block += m_y [[1, x], [x, x²]],
                       [v_z, Ω_y] block += m_z [[1, −x], [−x, x²]]

plus each slice's own rotational inertia. The planar momentum of the whole chain, conjugate to
ν_r = [u_r, v_r, r] (the head's velocity relative to the water), is then

    P = [p_x, p_y, h_z] = Σ_k G_kᵀ I_k (G_k ν_r + V_k^joint) = M(θ) ν_r + b(θ, θ̇)

with G_k (6×3) the map from ν_r to body k's twist (kinematics.py) and V_k^joint the twist the
joints give it. M(θ) follows the bend (mass matrix, centre of mass and I_zz of the bent body,
added mass of every strip in its own direction); b is the momentum of the joint motion, whose
change is the head's recoil. The reactive forces are therefore never applied explicitly: they
are in M(θ) and b (see rigid_body.py), which keeps the integration stable whatever their size
(explicit added-mass forces of this size are a known source of blow-ups in other simulators).

Sources of the constants:
* mass: the vehicle's (the paper's 6 kg for the dolphin, Table I), spread at uniform density
  over the hull volume of its file (the dolphin: 918 kg/m³, it floats, as the paper's surface
  swimmer does) — or, where the file gives them, each link's mass at that link's own density,
  or its mass, centre of mass and inertia as given; the fins' own mass is neglected (< 1 % of
  the total).
* hull strips: Lighthill's (1960) virtual mass per unit length of a slender section,
  πρ(h/2)² for sideways motion (h: the section's height, the depth normal to the motion) and
  πρ(w/2)² for vertical motion (w: its width), times Lamb's k₂ of the equivalent prolate
  spheroid (0.91), the 3-D end correction that makes the strips of the straight hull carry
  exactly the sway added mass −Y_v̇ of Lamb's k-factors. The axial added mass −X_u̇ = k₁ m_d
  (k₁ = 0.049) is spread over the strips in proportion to their volume.
* foils (fluke, flippers, a caudal fin): the normal added mass of a thin elliptic plate of
  the same span b and
  area S, strip theory (π/4)ρc(y)² integrated over the span, times R. T. Jones's (1941, NACA
  TN 817) edge factor 1/E, E = the ellipse's semi-perimeter / span (exact for a disk:
  (8/3)ρR³); about the mid-chord, so that the rate of change of its momentum gives the
  non-circulatory (Theodorsen) force of a heaving and pitching foil; plus the plate's
  rotational added inertia (π/128)ρc⁴ per unit span, same factor.
* not modelled: the hydrodynamic interaction between neighbouring links, the added inertia of
  the sections in roll (near-circular sections: ≈ 0), and the momentum the hull sheds into the
  wake at its trailing edge (the end term of Lighthill's elongated-body theory): this hull
  ends in the fluke, whose circulatory lift (foils.py) carries its wake.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from sitl_plant.compiled import jit
from sitl_plant.geometry import Geometry, body_segments, segment_edges
from sitl_plant.kinematics import LinkKinematics, build_kinematic_model

N_SLICES = 200  # strips per link for the integrals (midpoint rule; converged to < 1e-5)


class LambFactors(NamedTuple):
    """Lamb's added-mass coefficients of a prolate spheroid [-]."""

    k1: float  # axial (surge)
    k2: float  # transverse (sway/heave)
    k_prime: float  # rotation about a minor axis (yaw/pitch)


def lamb_k_factors(a_m: float, b_m: float) -> LambFactors:
    """Lamb's (1932) added-mass coefficients of a prolate spheroid, a > b > 0.

    In Fossen's (2021) notation: axial, transverse, and rotation about a minor axis.
    """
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


def displaced_mass_kg(geom: Geometry, rho_kg_m3: float) -> float:
    """m_d = (4/3) π ρ a b², the water displaced by the equivalent spheroid [kg]."""
    return 4.0 / 3.0 * math.pi * rho_kg_m3 * geom.spheroid_a_m * geom.spheroid_b_m**2


def ellipse_edge_factor(span_m: float, root_chord_m: float) -> float:
    """Jones's E: semi-perimeter / span of an ellipse of this span and root chord [-] (≥ 1)."""
    a, b = 0.5 * span_m, 0.5 * root_chord_m
    h = ((a - b) / (a + b)) ** 2
    perimeter = math.pi * (a + b) * (1.0 + 3.0 * h / (10.0 + math.sqrt(4.0 - 3.0 * h)))
    return 0.5 * perimeter / span_m  # Ramanujan's perimeter, error < 1e-9 here


@dataclass(frozen=True)
class PlateAddedMass:
    """Added inertia of a thin elliptic plate, about its mid-chord, normal to its plane."""

    normal_kg: float  # for translation along the normal [kg]
    pitch_kg_m2: float  # for rotation about the span axis through the mid-chord [kg·m²]


def plate_added_mass(span_m: float, area_m2: float, rho_kg_m3: float) -> PlateAddedMass:
    """Strip theory over an elliptic planform (span b, area S) with Jones's edge factor 1/E."""
    c0 = 4.0 * area_m2 / (math.pi * span_m)  # root chord of the elliptic plate of that area
    e = ellipse_edge_factor(span_m, c0)
    # ∫ c(y)² dy = (2/3) c0² b and ∫ c(y)⁴ dy = (8/15) c0⁴ b for c(y) = c0 √(1 − (2y/b)²)
    normal = math.pi / 4.0 * rho_kg_m3 * (2.0 / 3.0) * c0**2 * span_m / e
    pitch = math.pi / 128.0 * rho_kg_m3 * (8.0 / 15.0) * c0**4 * span_m / e
    return PlateAddedMass(normal, pitch)


@dataclass
class _Body:
    """Accumulator of one body's 6×6 inertia about its reference point, in its own axes."""

    inertia: np.ndarray  # (6, 6)
    mass_kg: float = 0.0  # rigid mass [kg]
    first_moment_kg_m: float = 0.0  # rigid Σ m x along the link axis [kg·m]

    def add_strip(self, x_m: float, m_t: float, m_y: float, m_z: float) -> None:
        i = self.inertia
        i[0, 0] += m_t
        i[1, 1] += m_y
        i[1, 5] += m_y * x_m
        i[5, 1] += m_y * x_m
        i[5, 5] += m_y * x_m * x_m
        i[2, 2] += m_z
        i[2, 4] -= m_z * x_m
        i[4, 2] -= m_z * x_m
        i[4, 4] += m_z * x_m * x_m

    def add_rotational(self, i_xx: float, i_yy: float, i_zz: float) -> None:
        self.inertia[3, 3] += i_xx
        self.inertia[4, 4] += i_yy
        self.inertia[5, 5] += i_zz

    def add_rigid(self, mass_kg: float, com_m: np.ndarray, inertia_c: np.ndarray) -> None:
        """A rigid body of this mass, centre of mass c (from the reference point, own axes)
        and inertia I_c about c: [[m 1, −m [c]×], [m [c]×, I_c − m [c]×²]] (Fossen 2021,
        eq. 3.44, the parallel-axis theorem)."""
        c = com_m
        cx = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
        self.inertia[:3, :3] += mass_kg * np.eye(3)
        self.inertia[:3, 3:] += -mass_kg * cx
        self.inertia[3:, :3] += mass_kg * cx
        self.inertia[3:, 3:] += inertia_c - mass_kg * (cx @ cx)
        self.mass_kg += mass_kg
        self.first_moment_kg_m += mass_kg * float(com_m[0])

    def add_plate(self, x_m: float, plate: PlateAddedMass, vertical: bool) -> None:
        """A foil's plate added mass at x along the axis: normal along z (horizontal) or y."""
        if vertical:
            self.add_strip(x_m, 0.0, plate.normal_kg, 0.0)
            self.add_rotational(0.0, 0.0, plate.pitch_kg_m2)
        else:
            self.add_strip(x_m, 0.0, 0.0, plate.normal_kg)
            self.add_rotational(0.0, plate.pitch_kg_m2, 0.0)


class ChainInertia(NamedTuple):
    """The 1 + n bodies' inertias (rigid + added) and their rigid masses, derived once."""

    inertia: np.ndarray  # (1 + n, 6, 6) I_k about o_k in frame k's axes [kg, kg·m, kg·m²]
    rigid: np.ndarray  # (1 + n, 6, 6) the rigid-body part alone (for diagnostics and tests)
    mass_kg: np.ndarray  # (1 + n,) rigid mass of each body [kg]
    com_x_m: np.ndarray  # (1 + n,) centre of mass of each body along its axis, from o_k [m]
    frame_point: np.ndarray  # (1 + n,) each body's reference point o_k (kinematics.py)
    body_density_kg_m3: float  # the robot's mean density over the hull [kg/m³]
    hull_strip_factor: float  # the 3-D correction applied to the hull strips (Lamb's k₂)


def _hull_slices(
    geom: Geometry, start_m: float, end_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Stations, half-widths and half-heights of N_SLICES midpoint slices, and their length."""
    ds = (end_m - start_m) / N_SLICES
    s = start_m + ds * (np.arange(N_SLICES) + 0.5)
    return s, geom.half_widths(s), geom.half_heights(s), ds


def build_chain_inertia(
    geom: Geometry, rho_kg_m3: float, frame_point: np.ndarray | None = None
) -> ChainInertia:
    """Integrate masses and strip added masses link by link (see the module docstring).
    ``frame_point``: each frame's reference point (kinematics.KinematicModel.frame_point;
    built from the geometry when not given)."""
    if frame_point is None:
        frame_point = build_kinematic_model(geom).frame_point
    segs = body_segments(geom)
    edges = segment_edges(geom)
    volumes = []
    for s0, s1 in itertools.pairwise(edges):
        _, hw, hh, ds = _hull_slices(geom, s0, s1)
        volumes.append(float(np.sum(math.pi * hw * hh) * ds))
    hull_volume = 0.0
    for v in volumes:
        hull_volume += v
    density = geom.mass_kg / hull_volume
    k1, k2, _ = lamb_k_factors(geom.spheroid_a_m, geom.spheroid_b_m)

    n_frames = 1 + geom.n_joints
    bodies = [_Body(np.zeros((6, 6))) for _ in range(n_frames)]
    rigid = [_Body(np.zeros((6, 6))) for _ in range(n_frames)]
    for k, (s0, s1) in enumerate(itertools.pairwise(edges)):
        link = geom.links[k]
        s_ref = segs[k].centroid_m  # the frame's reference point (kinematics' frame_point)
        given = link.mass_kg is not None
        rho_link = link.mass_kg / volumes[k] if link.mass_kg is not None else density
        s, hw, hh, ds = _hull_slices(geom, s0, s1)
        for si, w2, h2 in zip(s.tolist(), hw.tolist(), hh.tolist(), strict=True):
            x = s_ref - si  # forward of the reference point along the link [m]
            dv = math.pi * w2 * h2 * ds
            if not (given and link.inertia_kg_m2 is not None):  # the mass from the shape
                dm = rho_link * dv
                own = (dm * (w2 * w2 + h2 * h2) / 4.0, dm * (h2 * h2 / 4.0 + ds * ds / 12.0))
                own_zz = dm * (w2 * w2 / 4.0 + ds * ds / 12.0)
                for body in (bodies[k], rigid[k]):
                    body.add_strip(x, dm, dm, dm)
                    body.add_rotational(own[0], own[1], own_zz)
                    body.mass_kg += dm
                    body.first_moment_kg_m += dm * x
            if link.reactive_strips:
                bodies[k].add_strip(
                    x,
                    k1 * rho_kg_m3 * dv,
                    k2 * math.pi * rho_kg_m3 * h2 * h2 * ds,  # sideways: sees the section's height
                    k2 * math.pi * rho_kg_m3 * w2 * w2 * ds,  # vertical: sees its width
                )
        if link.mass_kg is not None and link.com_m is not None and link.inertia_kg_m2 is not None:
            # the file's mass properties, its CoM given from the link frame's origin (the
            # link's joint; the body origin for the head), x forward
            origin = geom.origin_station_m if k == 0 else geom.joint_station_m[k - 1]
            com_from_ref = np.array(link.com_m, dtype=float) - np.array([origin - s_ref, 0.0, 0.0])
            i_c = np.array(link.inertia_kg_m2, dtype=float)
            for body in (bodies[k], rigid[k]):
                body.add_rigid(link.mass_kg, com_from_ref, i_c)
    for foil in geom.foils:
        plate = plate_added_mass(foil.span_m, foil.area_m2, rho_kg_m3)
        if foil.on_fin:  # reference point at the quarter chord: the mid-chord is aft of it
            bodies[foil.frame].add_plate(-0.25 * foil.chord_m, plate, foil.vertical)
        else:  # riding on a hull link: mid-chord aft of the link's reference point
            x_foil = segs[foil.frame].centroid_m - (foil.le_station_m + 0.5 * foil.chord_m)
            bodies[foil.frame].add_plate(x_foil, plate, foil.vertical)

    inertia = np.array([b.inertia for b in bodies])
    rigid_i = np.array([b.inertia for b in rigid])
    mass = np.array([b.mass_kg for b in rigid])
    com = np.array([b.first_moment_kg_m / b.mass_kg if b.mass_kg > 0 else 0.0 for b in rigid])
    points = np.array(frame_point, dtype=np.intp)
    for arr in (inertia, rigid_i, mass, com, points):
        arr.setflags(write=False)
    return ChainInertia(inertia, rigid_i, mass, com, points, geom.mass_kg / hull_volume, k2)


@jit
def chain_momentum_terms(
    kin: LinkKinematics, inertia: np.ndarray, frame_point: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """M(θ) (S, 3, 3) and b(θ, θ̇) (S, 3) of P = M ν_r + b, for each joint configuration.

    inertia: (1 + n, 6, 6), the bodies' `ChainInertia.inertia` (or `.rigid` for M_RB alone);
    frame_point: (1 + n,) their reference points.
    Per body k: G_k (6×3) maps ν_r to its twist — the linear rows are its reference point's
    G of kinematics.py, the angular rows carry r along the body's z axis seen in frame k
    (R_kᵀ e_z) — and V_k (6) is the twist its joints give it; M = Σ G_kᵀ I_k G_k and
    b = Σ G_kᵀ I_k V_k (I_k symmetric).
    """
    n = kin.p_b.shape[0]
    m = np.zeros((n, 3, 3))
    b = np.zeros((n, 3))
    ig = np.empty((6, 3))
    for s in range(n):
        for k in range(inertia.shape[0]):
            row = 3 * frame_point[k]
            g = kin.g_l[s, row : row + 3]  # G_k's linear rows (3×3)
            e = kin.ez_l[s, k]  # its angular rows are (0, 0, e): r along the body's z axis
            i_k = inertia[k]
            for a in range(6):  # I_k G_k
                for j in range(3):
                    ig[a, j] = i_k[a, 0] * g[0, j] + i_k[a, 1] * g[1, j] + i_k[a, 2] * g[2, j]
                ig[a, 2] += i_k[a, 3] * e[0] + i_k[a, 4] * e[1] + i_k[a, 5] * e[2]
            for i in range(3):  # M += G_kᵀ (I_k G_k)
                for j in range(3):
                    m[s, i, j] += g[0, i] * ig[0, j] + g[1, i] * ig[1, j] + g[2, i] * ig[2, j]
            for j in range(3):
                m[s, 2, j] += e[0] * ig[3, j] + e[1] * ig[4, j] + e[2] * ig[5, j]
            v = kin.v_joint_l[s, row : row + 3]  # V_k = (v, ω) of the joints
            w = kin.omega_joint_l[s, k]
            for j in range(3):  # b += (I_k G_k)ᵀ V_k
                b[s, j] += (
                    ig[0, j] * v[0]
                    + ig[1, j] * v[1]
                    + ig[2, j] * v[2]
                    + ig[3, j] * w[0]
                    + ig[4, j] * w[1]
                    + ig[5, j] * w[2]
                )
    return m, b


def centre_of_mass_b(kin: LinkKinematics, chain: ChainInertia) -> np.ndarray:
    """Centre of mass of the (rigid) chain in {b}, (S, 3) [m]."""
    pts = np.asarray(chain.frame_point)
    axis = kin.r_b[:, pts][..., 0]  # each body's x axis in {b}, (S, 1 + n, 3)
    com_k = kin.p_b[:, pts] + chain.com_x_m[None, :, None] * axis
    total = float(np.sum(chain.mass_kg))
    com: np.ndarray = np.einsum("k,ska->sa", chain.mass_kg, com_k) / total
    return com
