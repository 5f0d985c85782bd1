"""Stage 2 — link kinematics: where every link is and how fast it moves through the water.

Input: joint angles θ and rates θ̇ (n,), body velocity ν = [u, v, r] and the current in
the body frame. Output, for each force point (below), its position p_b (body
frame {b}: x forward, y starboard, z down), the rotation R_b from its link frame to {b} and
its velocity through the water in its own link frame,

    v_l,i = R_iᵀ v_i = v_joint,i + G_i ν_r,     ν_r = ν − ν_c = [u − u_c, v − v_c, r],

split into the part the joints cause (v_joint) and the part linear in the body's motion
relative to the water: G_i = R_iᵀ [e_x, e_y, (−y_i, x_i, 0)] (3×3). The same G_i maps the
link-frame force back into τ (eq. 6): τ = Σ G_iᵀ F_l,i — virtual work, so with still joints
τ·ν_r = Σ F_l,i·v_l,i, which drag makes ≤ 0.

Everything that depends on the joints only is computed for a batch of S joint
configurations at once (the RK4 stages of a control period, see plant.py).

Chain: hull link k (k = 1..n_b) hangs aft of joint k; its frame is R_k = R_{k−1} · Rot(a_k,
θ_k) with a_k = −z for yaw joints and +y for pitch joints (docs/interface.md), so a positive
yaw angle swings the aft part to starboard and a positive pitch angle swings it down.
Consecutive joints about the same axis commute, so the chain is composed per group of
same-axis joints (the dolphin's yaw | pitch | yaw yaw | pitch pitch pitch; an eel's one group
of yaws): each link's frame is its group's parent frame times one rotation by the group's
angle so far (Rodrigues). The number of joints, links and foils is data — the arrays'
shapes — so one compiled step serves every vehicle.

The velocity of a point P on link k through the water, in {b}:

    v = [u − r·y, v + r·x, 0]  +  (∂P/∂θ) θ̇  −  v_current_b.

The joint part (∂P/∂θ) θ̇ = Σ_{j ≤ k} ω_j × (P − p_Jj) is the directional derivative of the
point's position along θ̇; it is computed by the complex step, v_joint = Im P(θ + iεθ̇)/ε
with ε = 1e-30 (Squire & Trapp 1998): exact to rounding, because the chain is analytic in θ,
and it needs no extra code beyond the positions (a test checks it against ω × r).
Fins on their own joints (the dolphin's flippers J8/J9) pitch about their span axis (+y of
the head, leading edge up for θ > 0 on both sides) through their quarter chord, so they turn
but their force point does not move.

Force points: the n_b + 1 hull segments' centroids (the head's, then links 1..n_b'; the
dolphin's last is its peduncle), then every foil's quarter chord at mid-span, in the vehicle
file's order (the dolphin: 0 head, 1–7 links 1–7, 8 fluke, 9, 10 left / right flipper). A
foil's frame is its link's, turned so that its axes are (chord forward, span, normal): for a
horizontal foil the link's own (x, y, z), for a vertical one (x, z, −y) — a signed
permutation of the link's columns, exact in floating point.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sitl_plant.compiled import jit, jit_inline
from sitl_plant.geometry import Axis, Geometry, body_segments

COMPLEX_STEP = 1e-30  # ε of the complex-step derivative [-]
#: A foil's axes as a signed permutation of its link's: (column of the link frame, sign) for
#: its chord, span and normal axes.
HORIZONTAL_AXES = ((0, 1.0), (1, 1.0), (2, 1.0))  # (x, y, z): fluke, flippers
VERTICAL_AXES = ((0, 1.0), (2, 1.0), (1, -1.0))  # (x, z, −y): a caudal fin


class KinematicModel(NamedTuple):
    """Constant arrays derived once from `Geometry` (all in {b}, metres). n joints (n_b of the
    body chain), P = n_b + 1 + F force points (hull segments, then foils), 1 + n frames."""

    p_j1_b: np.ndarray  # (3,) position of the first body joint
    link_len_m: np.ndarray  # (n_b − 1,) lengths of hull links 1..n_b − 1 (joint to joint)
    group_cum: np.ndarray  # (n, n) θ_cum = group_cum @ θ: angle of joint j within its group
    groups: np.ndarray  # (G, 3) (start, stop, parent frame) of the same-axis groups
    skew: np.ndarray  # (n, 3, 3) skew matrix of each joint's axis in its parent frame
    skew2: np.ndarray  # (n, 3, 3) its square
    # (n, 3) per joint: the two axes of its plane of rotation, then its own axis (each joint
    # turns about one axis of its parent frame: x, y or z)
    rotation_plane: np.ndarray
    on_link: np.ndarray  # (P,) 1.0 where the point rides on a hull link after a joint
    point_joint: np.ndarray  # (P,) index of the body joint the point hangs from (0 if fixed)
    point_aft_m: np.ndarray  # (P,) distance aft of that joint along the link [m]
    p_fixed_b: np.ndarray  # (P, 3) positions of points fixed to the head (else 0)
    point_frame: np.ndarray  # (P,) index into the 1 + n frames
    point_axes: np.ndarray  # (P, 3) column of its frame each of the point's axes is
    point_axis_sign: np.ndarray  # (P, 3) … and its sign (a foil's axes, see HORIZONTAL_AXES)
    #: (1 + n,) the reference point of each frame's rigid body (its inertia is taken about
    #: it): the hull segments' centroids for the head and the hull links, a fin's quarter
    #: chord for a fin's link
    frame_point: np.ndarray
    foil_span_axis: np.ndarray  # (F,) the column of its frame that is the foil's span
    nose_b: np.ndarray  # (3,) nose position
    reach_m: float  # no outline point is farther than this from the origin, any θ [m]
    tail_aft_m: float  # tail tip distance aft of the last body joint [m]
    fin_tip_b: np.ndarray  # (T, 3) tips of the side fins (fixed approximation for contacts)


def build_kinematic_model(geom: Geometry) -> KinematicModel:
    """Precompute the constant kinematic arrays for a geometry."""
    s0 = geom.origin_station_m
    st = np.asarray(geom.joint_station_m)
    n, n_b = geom.n_joints, geom.n_body_joints

    def x_of(station: float) -> float:
        return s0 - station

    # same-axis groups of the body chain; frame of joint j's link is j + 1
    axes = [j.axis for j in geom.joints]
    groups: list[tuple[int, int, int]] = []
    start = 0
    for j in range(1, n_b + 1):
        if j == n_b or axes[j] != axes[start]:
            groups.append((start, j, start))  # parent frame = the link before the group
            start = j
    groups += [(j, j + 1, 0) for j in range(n_b, n)]  # fins hang from the head, one joint each
    group_cum = np.zeros((n, n))
    for g0, g1, _ in groups:
        for j in range(g0, g1):
            group_cum[j, g0 : j + 1] = 1.0
    # body joints about −z (yaw) or +y (pitch); fins about +y, leading edge up for θ > 0
    axis_local = [
        (0.0, 0.0, -1.0) if a == Axis.YAW and geom.joints[j].body else (0.0, 1.0, 0.0)
        for j, a in enumerate(axes)
    ]
    skew = np.array([[[0.0, -az, ay], [az, 0.0, -ax], [-ay, ax, 0.0]] for ax, ay, az in axis_local])

    def plane_and_axis(axis: tuple[float, float, float]) -> list[int]:
        own = next(i for i in range(3) if axis[i] != 0.0)
        return [*(i for i in range(3) if i != own), own]

    rotation_plane = np.array([plane_and_axis(a) for a in axis_local], dtype=np.intp)

    segs = body_segments(geom)
    n_seg = len(segs)
    n_points = n_seg + len(geom.foils)
    on_link = np.zeros(n_points)
    point_joint = np.zeros(n_points, dtype=np.intp)
    point_aft = np.zeros(n_points)
    p_fixed = np.zeros((n_points, 3))
    point_frame = np.zeros(n_points, dtype=np.intp)
    point_axes = np.tile(np.array([0, 1, 2], dtype=np.intp), (n_points, 1))
    point_sign = np.ones((n_points, 3))
    frame_point = np.zeros(1 + n, dtype=np.intp)
    p_fixed[0] = [x_of(segs[0].centroid_m), 0.0, 0.0]
    for k in range(1, n_seg):  # hull links 1..n_b: their segments' centroids
        on_link[k] = 1.0
        point_joint[k] = k - 1
        point_aft[k] = segs[k].centroid_m - st[k - 1]
        point_frame[k] = k
        frame_point[k] = k
    span_axis = np.zeros(len(geom.foils), dtype=np.intp)
    tips: list[list[float]] = []
    reach_fins = 0.0
    for f_index, foil in enumerate(geom.foils):
        i = n_seg + f_index
        point_frame[i] = foil.frame
        mount = VERTICAL_AXES if foil.vertical else HORIZONTAL_AXES
        point_axes[i] = [column for column, _ in mount]
        point_sign[i] = [sign for _, sign in mount]
        span_axis[f_index] = mount[1][0]
        ac = foil.quarter_chord_station_m
        if foil.on_fin:  # the pivot: on the hull's side at the quarter chord, fixed on the head
            frame_point[foil.frame] = i
            y_root = geom.hull_half_width_m(ac)
            y_ac = y_root + 0.5 * foil.span_m
            p_fixed[i] = [x_of(ac), foil.side * y_ac, foil.z_m]
            y_tip = y_root + foil.span_m
            tips.append([x_of(ac), foil.side * y_tip, foil.z_m])
            reach_fins = max(reach_fins, float(np.hypot(x_of(ac), y_tip)))
        elif foil.frame == 0:  # on the head's axis
            p_fixed[i] = [x_of(ac), 0.0, 0.0]
        else:  # on a hull link's axis, aft of its joint
            on_link[i] = 1.0
            point_joint[i] = foil.frame - 1
            point_aft[i] = ac - st[foil.frame - 1]

    model = KinematicModel(
        p_j1_b=np.array([x_of(st[0]), 0.0, 0.0]),
        link_len_m=np.diff(st),
        group_cum=group_cum,
        groups=np.array(groups, dtype=np.intp).reshape(-1, 3),
        skew=skew,
        skew2=skew @ skew,
        rotation_plane=rotation_plane,
        on_link=on_link,
        point_joint=point_joint,
        point_aft_m=point_aft,
        p_fixed_b=p_fixed,
        point_frame=point_frame,
        point_axes=point_axes,
        point_axis_sign=point_sign,
        frame_point=frame_point,
        foil_span_axis=span_axis,
        nose_b=np.array([s0, 0.0, 0.0]),
        # |p_J1| + chain length J1 → tail tip bounds every joint and the tail (triangle
        # inequality); the nose and the fins' tips are fixed and closer.
        reach_m=max(s0, abs(x_of(st[0])) + geom.length_m - st[0], reach_fins),
        tail_aft_m=geom.length_m - st[-1],
        fin_tip_b=np.array(tips, dtype=float).reshape(-1, 3),
    )
    for arr in model:
        if isinstance(arr, np.ndarray):
            arr.setflags(write=False)
    return model


class JointFrames(NamedTuple):
    """Link frames and joint positions in {b} for a batch of S joint configurations."""

    frames: np.ndarray  # (S, 1 + n, 3, 3) link → {b}: [head (I), joint 1's link, …]
    p_joint_b: np.ndarray  # (S, n_b, 3) positions of the body joints [m]


@jit
def sin_cos(angle: complex) -> tuple[complex, complex]:
    """sin and cos of a real or complex angle; of a complex one from the four real functions
    they share: sin(x + iy) = sin x cosh y + i cos x sinh y, cos(x + iy) = cos x cosh y −
    i sin x sinh y (what numpy computes, with half the calls)."""
    if isinstance(angle, complex):
        s, c = math.sin(angle.real), math.cos(angle.real)
        y = angle.imag
        if abs(y) < 1e-8:  # sinh y = y, cosh y = 1 to the last bit (the complex step: 1e-30 θ̇)
            sh, ch = y, 1.0
        else:
            sh, ch = math.sinh(y), math.cosh(y)
        return complex(s * ch, c * sh), complex(c * ch, -s * sh)
    return math.sin(angle), math.cos(angle)


@jit
def joint_frames(theta_rad: np.ndarray, km: KinematicModel) -> JointFrames:
    """Compose the chain for joint angles [rad], shape (S, n) (real or complex)."""
    n = theta_rad.shape[0]
    n_joints = km.skew.shape[0]
    n_body = km.link_len_m.shape[0] + 1
    frames = np.zeros((n, 1 + n_joints, 3, 3), dtype=theta_rad.dtype)
    p_joint = np.empty((n, n_body, 3), dtype=theta_rad.dtype)
    r_loc = np.empty((n_joints, 3, 3), dtype=theta_rad.dtype)
    for s in range(n):
        for j in range(n_joints):
            th = 0.0 * theta_rad[s, 0]  # angle within the same-axis group: its joints to j
            for i in range(n_joints):
                if km.group_cum[j, i] != 0.0:
                    th += theta_rad[s, i] * km.group_cum[j, i]
            sin_th, cos_th = sin_cos(th)
            for a in range(3):  # Rodrigues: I + sin θ K + (1 − cos θ) K²
                for b in range(3):
                    eye = 1.0 if a == b else 0.0
                    if km.skew[j, a, b] == 0.0 and km.skew2[j, a, b] == 0.0:
                        r_loc[j, a, b] = eye  # off the joint's plane of rotation
                    else:
                        rodrigues = eye + sin_th * km.skew[j, a, b]
                        r_loc[j, a, b] = rodrigues + (1.0 - cos_th) * km.skew2[j, a, b]
        for a in range(3):
            frames[s, 0, a, a] = 1.0
        for g in range(km.groups.shape[0]):  # by index: no view of a row per group
            g0, g1, parent = km.groups[g, 0], km.groups[g, 1], km.groups[g, 2]
            for j in range(g0, g1):
                if parent == 0:
                    frames[s, j + 1] = r_loc[j]
                else:
                    rotate_into(frames[s, parent], r_loc[j], km.rotation_plane[j], frames[s, j + 1])
        for a in range(3):  # J1, then each joint one link length along the link's x axis
            along = 0.0 * frames[s, 0, 0, 0]  # Σ length × forward axis, J1 → Jk
            p_joint[s, 0, a] = km.p_j1_b[a]
            for k in range(1, n_body):
                along += km.link_len_m[k - 1] * frames[s, k, a, 0]
                p_joint[s, k, a] = km.p_j1_b[a] - along
    return JointFrames(frames, p_joint)


@jit_inline
def rotate_into(frame: np.ndarray, rot: np.ndarray, plane: np.ndarray, out: np.ndarray) -> None:
    """out = frame @ rot for a rotation rot about one axis of the frame (real or complex):
    the two columns of its plane mix, the axis' column stays — the matrix product without
    the four zeros of rot, which add nothing."""
    p, q, axis = plane[0], plane[1], plane[2]
    for i in range(3):
        out[i, p] = frame[i, p] * rot[p, p] + frame[i, q] * rot[q, p]
        out[i, q] = frame[i, p] * rot[p, q] + frame[i, q] * rot[q, q]
        out[i, axis] = frame[i, axis]


class LinkKinematics(NamedTuple):
    """Joint-dependent kinematics of the P force points for S configurations (a point's
    "link frame" is a foil's own axes for a foil, HORIZONTAL_AXES)."""

    p_b: np.ndarray  # (S, P, 3) point positions in {b} [m]
    r_b: np.ndarray  # (S, P, 3, 3) link frame → {b} of each point
    v_joint_b: np.ndarray  # (S, P, 3) joint-caused point velocity in {b} [m/s]
    v_joint_l: np.ndarray  # (S, 3P) the same in the link frames, flat [m/s]
    g_l: np.ndarray  # (S, 3P, 3) G: ν_r → link-frame velocity, flat over points
    g_l_t: np.ndarray  # (S, 3, 3P) Gᵀ: link-frame forces → τ = [X, Y, N] (eq. 6)
    p_joint_b: np.ndarray  # (S, n_b, 3) body joint positions (for the hull outline)
    tail_b: np.ndarray  # (S, 3) tail tip position
    omega_joint_l: np.ndarray  # (S, 1 + n, 3) joint-caused angular velocity of each frame, own axes
    ez_l: np.ndarray  # (S, 1 + n, 3) the body's z axis in each frame's axes, R_kᵀ e_z (r's part)


@jit
def link_kinematics(
    theta_rad: np.ndarray, theta_dot_radps: np.ndarray, km: KinematicModel
) -> LinkKinematics:
    """Joint-dependent kinematics for joint angles [rad] and rates [rad/s], shape (S, n)."""
    n = theta_rad.shape[0]
    n_points = km.on_link.shape[0]
    n_frames = km.skew.shape[0] + 1
    n_body = km.link_len_m.shape[0] + 1
    frames_c, p_joint_c = joint_frames(theta_rad + (1j * COMPLEX_STEP) * theta_dot_radps, km)
    inv_step = 1.0 / COMPLEX_STEP
    p_b = np.empty((n, n_points, 3))
    v_joint_b = np.empty((n, n_points, 3))
    r_b = np.empty((n, n_points, 3, 3))
    v_joint_l = np.empty((n, 3 * n_points))
    g_l = np.empty((n, 3 * n_points, 3))
    g_l_t = np.empty((n, 3, 3 * n_points))
    p_joint = np.empty((n, n_body, 3))
    tail = np.empty((n, 3))
    omega_joint_l = np.empty((n, n_frames, 3))
    ez_l = np.empty((n, n_frames, 3))
    for s in range(n):
        for i in range(n_points):
            joint = km.point_joint[i]
            for a in range(3):  # the point on its link, from its joint along the link's x
                p_c = km.p_fixed_b[i, a] + km.on_link[i] * (
                    p_joint_c[s, joint, a] - km.point_aft_m[i] * frames_c[s, joint + 1, a, 0]
                )
                p_b[s, i, a] = p_c.real
                v_joint_b[s, i, a] = p_c.imag * inv_step  # (∂P/∂θ) θ̇
            frame = km.point_frame[i]
            for c in range(3):  # its axes: a signed permutation of its frame's columns
                column, sign = km.point_axes[i, c], km.point_axis_sign[i, c]
                for a in range(3):
                    r_b[s, i, a, c] = sign * frames_c[s, frame, a, column].real
            for a in range(3):  # Rᵀ v and G = Rᵀ [e_x, e_y, (−y, x, 0)]
                row = 3 * i + a
                v_joint_l[s, row] = (
                    r_b[s, i, 0, a] * v_joint_b[s, i, 0]
                    + r_b[s, i, 1, a] * v_joint_b[s, i, 1]
                    + r_b[s, i, 2, a] * v_joint_b[s, i, 2]
                )
                g_l[s, row, 0] = g_l_t[s, 0, row] = r_b[s, i, 0, a]
                g_l[s, row, 1] = g_l_t[s, 1, row] = r_b[s, i, 1, a]
                g_l[s, row, 2] = g_l_t[s, 2, row] = (
                    p_b[s, i, 0] * r_b[s, i, 1, a] - p_b[s, i, 1] * r_b[s, i, 0, a]
                )
        for k in range(n_body):
            for a in range(3):
                p_joint[s, k, a] = p_joint_c[s, k, a].real
        for a in range(3):
            last = p_joint[s, n_body - 1, a]
            tail[s, a] = last - km.tail_aft_m * frames_c[s, n_body, a, 0].real
        # angular velocity of each frame from Ṙ (complex step again): ω̂ = Rᵀ Ṙ, own axes;
        # ω = (ω̂[2, 1], ω̂[0, 2], ω̂[1, 0]); and the body's z axis in the frame, Rᵀ e_z
        for k in range(n_frames):
            f = frames_c[s, k]
            for w, (row, col) in enumerate(((2, 1), (0, 2), (1, 0))):
                omega_joint_l[s, k, w] = (
                    f[0, row].real * (f[0, col].imag * inv_step)
                    + f[1, row].real * (f[1, col].imag * inv_step)
                    + f[2, row].real * (f[2, col].imag * inv_step)
                )
                ez_l[s, k, w] = f[2, w].real
    return LinkKinematics(
        p_b,
        r_b,
        v_joint_b,
        v_joint_l,
        g_l,
        g_l_t,
        p_joint,
        tail,
        omega_joint_l,
        ez_l,
    )


@jit
def hull_points_b(kin: LinkKinematics, index: int, km: KinematicModel) -> np.ndarray:
    """Outline for wall contact in {b}, (2 + n_b + T, 3): nose, body joints, tail tip, the
    side fins' tips."""
    n_body = kin.p_joint_b.shape[1]
    out = np.empty((2 + n_body + km.fin_tip_b.shape[0], 3))
    out[0] = km.nose_b
    out[1 : 1 + n_body] = kin.p_joint_b[index]
    out[1 + n_body] = kin.tail_b[index]
    out[2 + n_body :] = km.fin_tip_b
    return out


@jit_inline
def link_velocity_l(kin: LinkKinematics, index: int, nu_r: np.ndarray) -> np.ndarray:
    """Velocity of the points through the water in their link frames, flat (3P,) [m/s]:
    v_l = v_joint + G ν_r."""
    rows = kin.v_joint_l.shape[1]
    v_l = np.empty(rows)
    g = kin.g_l[index]
    for row in range(rows):
        v_l[row] = kin.v_joint_l[index, row] + (
            g[row, 0] * nu_r[0] + g[row, 1] * nu_r[1] + g[row, 2] * nu_r[2]
        )
    return v_l


def point_velocity_b(kin: LinkKinematics, index: int, nu_r: np.ndarray) -> np.ndarray:
    """The same velocities expressed in {b}, (P, 3) [m/s] (diagnostics, tests)."""
    v_l = link_velocity_l(kin, index, nu_r).reshape(-1, 3)
    v_b: np.ndarray = np.einsum("nij,nj->ni", kin.r_b[index], v_l)
    return v_b
