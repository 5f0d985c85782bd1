"""Stage 2 — link kinematics: where every link is and how fast it moves through the water.

Input: joint angles θ and rates θ̇ (9,), body velocity ν = [u, v, r] and the current in
the body frame. Output, for each of the 11 force points (below), its position p_b (body
frame {b}: x forward, y starboard, z down), the rotation R_b from its link frame to {b} and
its velocity through the water in its own link frame,

    v_l,i = R_iᵀ v_i = v_joint,i + G_i ν_r,     ν_r = ν − ν_c = [u − u_c, v − v_c, r],

split into the part the joints cause (v_joint) and the part linear in the body's motion
relative to the water: G_i = R_iᵀ [e_x, e_y, (−y_i, x_i, 0)] (3×3). The same G_i maps the
link-frame force back into τ (eq. 6): τ = Σ G_iᵀ F_l,i — virtual work, so with still joints
τ·ν_r = Σ F_l,i·v_l,i, which drag makes ≤ 0.

Everything that depends on the joints only is computed for a batch of S joint
configurations at once (the RK4 stages of a control period, see plant.py).

Chain: link k (k = 1..7) hangs aft of joint Jk; its frame is R_k = R_{k−1} · Rot(a_k, θ_k)
with a_k = −z for yaw joints and +y for pitch joints (docs/interface.md), so a positive yaw
angle swings the aft part to starboard and a positive pitch angle swings it down. Consecutive
joints about the same axis commute, so the chain is composed per group of same-axis joints
(yaw | pitch | yaw yaw | pitch pitch pitch): four batched products instead of seven.

The velocity of a point P on link k through the water, in {b}:

    v = [u − r·y, v + r·x, 0]  +  (∂P/∂θ) θ̇  −  v_current_b.

The joint part (∂P/∂θ) θ̇ = Σ_{j ≤ k} ω_j × (P − p_Jj) is the directional derivative of the
point's position along θ̇; it is computed by the complex step, v_joint = Im P(θ + iεθ̇)/ε
with ε = 1e-30 (Squire & Trapp 1998): exact to rounding, because the chain is analytic in θ,
and it needs no extra code beyond the positions (a test checks it against ω × r).
Flippers J8/J9 pitch about their span axis (+y of the head, leading edge up for θ > 0 on
both sides) through their quarter chord, so they turn but their force point does not move.

Force points:

    0 head segment centroid (link 0)         7  peduncle centroid (link 7)
    1–6 centroids of links 1–6               8  fluke quarter chord (link 7)
                                             9, 10  left / right flipper quarter chord
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from sitl_plant.geometry import (
    BODY_JOINT_AXES,
    N_BODY_JOINTS,
    N_JOINTS,
    Axis,
    Geometry,
    body_segments,
)

N_POINTS = 11
N_SEGMENTS = 8  # points 0..7 carry hull drag; 8, 9, 10 are the fluke and the flippers
N_FRAMES = 10  # [head, links 1..7, left flipper, right flipper]
#: The reference point of each frame's rigid body (its inertia is taken about it): the hull
#: segment centroids 0..7 for the head and links 1..7, the flippers' quarter chords 9, 10.
FRAME_POINT = (0, 1, 2, 3, 4, 5, 6, 7, 9, 10)
COMPLEX_STEP = 1e-30  # ε of the complex-step derivative [-]

_EYE3 = np.eye(3)


@dataclass(frozen=True, eq=False)
class KinematicModel:
    """Constant arrays derived once from `Geometry` (all in {b}, metres)."""

    p_j1_b: np.ndarray  # (3,) position of J1
    link_len_m: np.ndarray  # (6,) lengths of links 1–6 (J1→J2 … J6→J7)
    group_cum: np.ndarray  # (9, 9) θ_cum = group_cum @ θ: angle of joint j within its group
    groups: tuple[tuple[int, int, int], ...]  # (start, stop, parent frame) of same-axis groups
    skew: np.ndarray  # (9, 3, 3) skew matrix of each joint's axis in its parent frame
    skew2: np.ndarray  # (9, 3, 3) its square
    on_link: np.ndarray  # (11,) 1.0 where the point rides on links 1–7, else 0.0
    point_joint: np.ndarray  # (11,) index 0..6 of the joint the point hangs from (0 if fixed)
    point_aft_m: np.ndarray  # (11,) distance aft of that joint along the link [m]
    p_fixed_b: np.ndarray  # (11, 3) positions of points fixed to the head (else 0)
    point_frame: np.ndarray  # (11,) index into the N_FRAMES frames
    nose_b: np.ndarray  # (3,) nose position
    reach_m: float  # no outline point is farther than this from the origin, any θ [m]
    tail_aft_m: float  # tail tip distance aft of J7 [m]
    flipper_tip_b: np.ndarray  # (2, 3) flipper tips (fixed approximation for contacts)


def build_kinematic_model(geom: Geometry) -> KinematicModel:
    """Precompute the constant kinematic arrays for a geometry."""
    s0 = geom.origin_station_m
    st = np.asarray(geom.joint_station_m)

    def x_of(station: float) -> float:
        return s0 - station

    # same-axis groups of the body chain; frame of joint j's link is j + 1
    axes = BODY_JOINT_AXES
    groups: list[tuple[int, int, int]] = []
    start = 0
    for j in range(1, N_BODY_JOINTS + 1):
        if j == N_BODY_JOINTS or axes[j] != axes[start]:
            groups.append((start, j, start))  # parent frame = the link before the group
            start = j
    groups += [(7, 8, 0), (8, 9, 0)]  # flippers hang from the head, one joint each
    group_cum = np.zeros((N_JOINTS, N_JOINTS))
    for g0, g1, _ in groups:
        for j in range(g0, g1):
            group_cum[j, g0 : j + 1] = 1.0
    axis_local = [(0.0, 0.0, -1.0) if a == Axis.YAW else (0.0, 1.0, 0.0) for a in axes]
    axis_local += [(0.0, 1.0, 0.0)] * 2  # flippers: +y, leading edge up for θ > 0
    skew = np.array([[[0.0, -az, ay], [az, 0.0, -ax], [-ay, ax, 0.0]] for ax, ay, az in axis_local])

    segs = body_segments(geom)
    on_link = np.zeros(N_POINTS)
    point_joint = np.zeros(N_POINTS, dtype=np.intp)
    point_aft = np.zeros(N_POINTS)
    p_fixed = np.zeros((N_POINTS, 3))
    point_frame = np.zeros(N_POINTS, dtype=np.intp)
    p_fixed[0] = [x_of(segs[0].centroid_m), 0.0, 0.0]
    for k in range(1, 8):  # links 1..7: segment centroids 1..6 and the peduncle (7)
        on_link[k] = 1.0
        point_joint[k] = k - 1
        point_aft[k] = segs[k].centroid_m - st[k - 1]
        point_frame[k] = k
    on_link[8] = 1.0
    point_joint[8] = 6
    point_aft[8] = geom.fluke_le_station_m + 0.25 * geom.fluke_chord_m - st[6]
    point_frame[8] = 7
    flip_ac = geom.flipper_le_station_m + 0.25 * geom.flipper_chord_m
    y_root = geom.hull_half_width_m(flip_ac)
    y_ac = y_root + 0.5 * geom.flipper_span_m
    p_fixed[9] = [x_of(flip_ac), -y_ac, geom.flipper_z_m]
    p_fixed[10] = [x_of(flip_ac), y_ac, geom.flipper_z_m]
    point_frame[9] = 8
    point_frame[10] = 9

    y_tip = y_root + geom.flipper_span_m
    model = KinematicModel(
        p_j1_b=np.array([x_of(st[0]), 0.0, 0.0]),
        link_len_m=np.diff(st),
        group_cum=group_cum,
        groups=tuple(groups),
        skew=skew,
        skew2=skew @ skew,
        on_link=on_link,
        point_joint=point_joint,
        point_aft_m=point_aft,
        p_fixed_b=p_fixed,
        point_frame=point_frame,
        nose_b=np.array([s0, 0.0, 0.0]),
        # |p_J1| + chain length J1 → tail tip bounds every joint and the tail (triangle
        # inequality); the nose and flipper tips are fixed and closer.
        reach_m=max(
            s0, abs(x_of(st[0])) + geom.length_m - st[0], float(np.hypot(x_of(flip_ac), y_tip))
        ),
        tail_aft_m=geom.length_m - st[-1],
        flipper_tip_b=np.array(
            [[x_of(flip_ac), -y_tip, geom.flipper_z_m], [x_of(flip_ac), y_tip, geom.flipper_z_m]]
        ),
    )
    for arr in vars(model).values():
        if isinstance(arr, np.ndarray):
            arr.setflags(write=False)
    return model


class JointFrames(NamedTuple):
    """Link frames and joint positions in {b} for a batch of S joint configurations."""

    frames: np.ndarray  # (S, 10, 3, 3) link → {b}: [head (I), links 1..7, flipper L, R]
    p_joint_b: np.ndarray  # (S, 7, 3) positions of J1..J7 [m]


def joint_frames(theta_rad: np.ndarray, km: KinematicModel) -> JointFrames:
    """Compose the chain for joint angles θ_1..θ_9 [rad], shape (S, 9) (real or complex)."""
    n = theta_rad.shape[0]
    th = theta_rad @ km.group_cum.T  # angle within the same-axis group, (S, 9)
    r_loc = _EYE3 + np.sin(th)[:, :, None, None] * km.skew
    r_loc = r_loc + (1.0 - np.cos(th))[:, :, None, None] * km.skew2  # Rodrigues, (S, 9, 3, 3)
    frames = np.empty((n, N_FRAMES, 3, 3), dtype=r_loc.dtype)
    frames[:, 0] = _EYE3
    for g0, g1, parent in km.groups:
        if parent == 0:
            frames[:, g0 + 1 : g1 + 1] = r_loc[:, g0:g1]
        else:
            frames[:, g0 + 1 : g1 + 1] = frames[:, parent : parent + 1] @ r_loc[:, g0:g1]
    d = frames[:, 1:7, :, 0]  # forward axes of links 1..6 in {b}
    p_joint = np.empty((n, N_BODY_JOINTS, 3), dtype=r_loc.dtype)
    p_joint[:, 0] = km.p_j1_b
    p_joint[:, 1:] = km.p_j1_b - np.cumsum(km.link_len_m[:, None] * d, axis=1)
    return JointFrames(frames, p_joint)


class LinkKinematics(NamedTuple):
    """Joint-dependent kinematics of the 11 force points for S configurations."""

    p_b: np.ndarray  # (S, 11, 3) point positions in {b} [m]
    r_b: np.ndarray  # (S, 11, 3, 3) link frame → {b} of each point's link
    v_joint_b: np.ndarray  # (S, 11, 3) joint-caused point velocity in {b} [m/s]
    v_joint_l: np.ndarray  # (S, 33) the same in the link frames, flat [m/s]
    g_l: np.ndarray  # (S, 33, 3) G: ν_r → link-frame velocity, flat over points
    g_l_t: np.ndarray  # (S, 3, 33) Gᵀ: link-frame forces → τ = [X, Y, N] (eq. 6)
    p_joint_b: np.ndarray  # (S, 7, 3) joint positions (for the hull outline)
    tail_b: np.ndarray  # (S, 3) tail tip position
    omega_joint_l: np.ndarray  # (S, 10, 3) joint-caused angular velocity of each frame, own axes
    ez_l: np.ndarray  # (S, 10, 3) the body's z axis in each frame's axes, R_kᵀ e_z (r's part)


def link_kinematics(
    theta_rad: np.ndarray, theta_dot_radps: np.ndarray, km: KinematicModel
) -> LinkKinematics:
    """Joint-dependent kinematics for joint angles [rad] and rates [rad/s], shape (S, 9)."""
    n = theta_rad.shape[0]
    frames_c, p_joint_c = joint_frames(theta_rad + (1j * COMPLEX_STEP) * theta_dot_radps, km)
    d7 = frames_c[:, 1:8, :, 0]
    pj = km.point_joint
    p_c = km.p_fixed_b + km.on_link[:, None] * (
        p_joint_c[:, pj] - km.point_aft_m[:, None] * d7[:, pj]
    )
    p_b = p_c.real
    v_joint_b = p_c.imag * (1.0 / COMPLEX_STEP)  # (∂P/∂θ) θ̇
    r_b = frames_c.real[:, km.point_frame]
    r_b_t = r_b.swapaxes(-1, -2)
    v_joint_l = (r_b_t @ v_joint_b[..., None]).reshape(n, 3 * N_POINTS)
    g = np.empty((n, N_POINTS, 3, 3))
    row0 = r_b[:, :, 0, :]  # R_iᵀ e_x
    row1 = r_b[:, :, 1, :]  # R_iᵀ e_y
    g[..., 0] = row0
    g[..., 1] = row1
    g[..., 2] = p_b[:, :, 0, None] * row1 - p_b[:, :, 1, None] * row0
    g_flat = g.reshape(n, 3 * N_POINTS, 3)
    p_joint = p_joint_c.real
    tail = p_joint[:, 6] - km.tail_aft_m * d7[:, 6].real
    # Angular velocity of each frame from Ṙ (complex step again): ω̂ = Rᵀ Ṙ, in the frame's axes
    frames = frames_c.real
    w_hat = frames.swapaxes(-1, -2) @ (frames_c.imag * (1.0 / COMPLEX_STEP))
    omega_joint_l = np.stack((w_hat[..., 2, 1], w_hat[..., 0, 2], w_hat[..., 1, 0]), axis=-1)
    return LinkKinematics(
        p_b,
        r_b,
        v_joint_b,
        v_joint_l,
        g_flat,
        g_flat.transpose(0, 2, 1).copy(),
        p_joint,
        tail,
        omega_joint_l,
        frames[:, :, 2, :],
    )


def hull_points_b(kin: LinkKinematics, index: int, km: KinematicModel) -> np.ndarray:
    """Outline for wall contact in {b}, (12, 3): nose, J1..J7, tail tip, flipper tips."""
    return np.vstack((km.nose_b, kin.p_joint_b[index], kin.tail_b[index], km.flipper_tip_b))


def link_velocity_l(kin: LinkKinematics, index: int, nu_r: np.ndarray) -> np.ndarray:
    """Velocity of the 11 points through the water in their link frames, flat (33,) [m/s]."""
    v_l: np.ndarray = kin.v_joint_l[index] + kin.g_l[index] @ nu_r
    return v_l


def point_velocity_b(kin: LinkKinematics, index: int, nu_r: np.ndarray) -> np.ndarray:
    """The same velocities expressed in {b}, (11, 3) [m/s] (diagnostics, tests)."""
    v_l = link_velocity_l(kin, index, nu_r).reshape(N_POINTS, 3)
    v_b: np.ndarray = np.einsum("nij,nj->ni", kin.r_b[index], v_l)
    return v_b
