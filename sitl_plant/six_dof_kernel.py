"""The 6-DOF plant's step, compiled (compiled.py): what six_dof.py's numpy reference
(`six_dof.joint_terms`, `six_dof.derivative`, `restoring.restoring_wrench`) computes, as
scalar loops — the same equations, term by term (tests/plant/test_six_dof.py compares them
to rounding). `advance` is a whole control period, as plant.advance is the planar one's:
the servos' RK4 stages, the joint-only terms of every stage (`joint_arrays`), then the
body's RK4 substeps with the walls and floor after each (`integrate`); six_dof.step calls it
once a period with the model behind one `ModelRef`.

One shortcut the reference does not take, exact in floating point: a hull segment whose
every slice is under water (or above it) by more than its section's reach is summed in
closed form — its whole volume at its centre of volume (or nothing) — instead of slice by
slice (`restoring`: the bound is checked in the slices' own rounding, so the shortcut is
taken only where each slice's wet fraction would be exactly 1 or 0; what differs is only
the order of the sum).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sitl_plant.compiled import ModelRef, jit, jit_inline
from sitl_plant.forces import HydroModel, hull_friction_coefficient, link_forces_l
from sitl_plant.kinematics import KinematicModel, hull_points_b, joint_frames, link_kinematics
from sitl_plant.plant import servo_rk4_stages
from sitl_plant.restoring import RestoringModel
from sitl_plant.servos import ServoModel, pwm_to_command
from sitl_plant.state import wrap_pi


class JointArrays(NamedTuple):
    """The joint-only terms of a period's S configurations, as the kernel takes them."""

    m: np.ndarray  # (S, 6, 6) M(θ)
    m_inv: np.ndarray  # (S, 6, 6)
    b: np.ndarray  # (S, 6)
    g_p: np.ndarray  # (S, P, 3, 6)
    v_joint_l: np.ndarray  # (S, 3P)
    p_b: np.ndarray  # (S, P, 3)
    span_b: np.ndarray  # (S, F, 3)
    span_joint_rate: np.ndarray  # (S, F)
    body_p_b: np.ndarray  # (S, K, 3) each body's reference point in {b}
    body_frames: np.ndarray  # (S, K, 3, 3) its frame → {b}
    cg_b: np.ndarray  # (S, K, 3)
    outline_b: np.ndarray  # (S, n, 3)


class SegmentBounds(NamedTuple):
    """Per hull segment (= hull body k): what `restoring` needs to sum it in closed form."""

    slice_start: np.ndarray  # (S + 1,) its slices are slice_start[k] … slice_start[k + 1] − 1
    volume_x_m4: np.ndarray  # (S,) Σ dV_i x_i: its volume's first moment along its axis
    x_min_m: np.ndarray  # (S,) its slices' smallest x_i …
    x_max_m: np.ndarray  # (S,) … and largest
    half_width_max_m: np.ndarray  # (S,) its slices' largest half-width …
    half_height_max_m: np.ndarray  # (S,) … and half-height


def segment_bounds(rm: RestoringModel) -> SegmentBounds:
    """The closed-form constants of `rm`'s segments (its slices are stored segment by
    segment, restoring.build_restoring_model)."""
    n_seg = rm.segment_volume_m3.shape[0]
    frame = rm.slice_frame
    if np.any(np.diff(frame) < 0):
        raise ValueError("the buoyancy slices must be stored segment by segment")
    start = np.searchsorted(frame, np.arange(n_seg + 1)).astype(np.intp)
    parts = [slice(int(start[k]), int(start[k + 1])) for k in range(n_seg)]
    return SegmentBounds(
        slice_start=start,
        volume_x_m4=np.array([rm.slice_volume_m3[p] @ rm.slice_x_m[p] for p in parts]),
        x_min_m=np.array([rm.slice_x_m[p].min() for p in parts]),
        x_max_m=np.array([rm.slice_x_m[p].max() for p in parts]),
        half_width_max_m=np.array([rm.slice_half_width_m[p].max() for p in parts]),
        half_height_max_m=np.array([rm.slice_half_height_m[p].max() for p in parts]),
    )


class KernelModel(NamedTuple):
    """The constants the substeps take."""

    rm: RestoringModel
    hm: HydroModel
    current_n_mps: np.ndarray  # (3,)
    foil_half_chord_m: np.ndarray  # (F,)
    walls: bool
    bounds: np.ndarray  # (5,) x_min, x_max, y_min, y_max, floor [m]
    segments: SegmentBounds


class StepModel(NamedTuple):
    """The constants of the whole compiled step (`advance`), behind one `ModelRef`."""

    servo: ServoModel
    km: KinematicModel
    kernel: KernelModel
    inertia: np.ndarray  # (K, 6, 6) each body's rigid + added inertia (six_dof.SixDofModel)
    frame_point: np.ndarray  # (K,) each body's reference point
    foil_frame: np.ndarray  # (F,) the frame each foil rides on
    foil_span_axis: np.ndarray  # (F,) that frame's span column
    max_substep_us: float


@jit_inline
def rotation(q: np.ndarray) -> np.ndarray:
    """R {b} → NED of a unit quaternion (w, x, y, z) (Fossen 2021, eq. 2.72)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    r = np.empty((3, 3))
    r[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    r[0, 1] = 2.0 * (x * y - z * w)
    r[0, 2] = 2.0 * (x * z + y * w)
    r[1, 0] = 2.0 * (x * y + z * w)
    r[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    r[1, 2] = 2.0 * (y * z - x * w)
    r[2, 0] = 2.0 * (x * z - y * w)
    r[2, 1] = 2.0 * (y * z + x * w)
    r[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return r


@jit_inline
def _cross_into(a: np.ndarray, b: np.ndarray, out: np.ndarray, sign: float) -> None:
    out[0] += sign * (a[1] * b[2] - a[2] * b[1])
    out[1] += sign * (a[2] * b[0] - a[0] * b[2])
    out[2] += sign * (a[0] * b[1] - a[1] * b[0])


@jit
def restoring(
    depth_m: float,
    down: np.ndarray,
    jt: JointArrays,
    s: int,
    rm: RestoringModel,
    sb: SegmentBounds,
) -> tuple[np.ndarray, np.ndarray]:
    """Weight and buoyancy about the body origin (6,) and the segments' wet fractions (S,):
    a segment wholly under water or out of it in closed form (the module's docstring), one
    the surface cuts slice by slice."""
    g = rm.gravity_mps2
    arm = np.zeros(3)
    total = 0.0
    for k in range(rm.mass_kg.shape[0]):
        w_k = rm.mass_kg[k] * g
        total += w_k
        for a in range(3):
            arm[a] += w_k * jt.cg_b[s, k, a]
    n_seg = rm.segment_volume_m3.shape[0]
    wet_seg = np.zeros(n_seg)
    rho_g = rm.rho_kg_m3 * g
    for k in range(n_seg):
        # the hull body's reference point's depth and its axes' vertical components (a
        # slice's depth is z_o + x e_x·d, its section's vertical reach from e_y·d and e_z·d)
        fr, o = jt.body_frames[s, k], jt.body_p_b[s, k]
        z_ref = depth_m + o[0] * down[0] + o[1] * down[1] + o[2] * down[2]
        ex_d = fr[0, 0] * down[0] + fr[1, 0] * down[1] + fr[2, 0] * down[2]
        ey_d = fr[0, 1] * down[0] + fr[1, 1] * down[1] + fr[2, 1] * down[2]
        ez_d = fr[0, 2] * down[0] + fr[1, 2] * down[1] + fr[2, 2] * down[2]
        # every slice's depth is between the end slices' and its reach below the largest
        # section's, each as the slice loop rounds it (rounding is monotonic): past that
        # reach every ζ_i rounds to ≥ 1 (all wet) or ≤ −1 (all dry), exactly
        z_a = z_ref + sb.x_min_m[k] * ex_d
        z_b = z_ref + sb.x_max_m[k] * ex_d
        hw, hh = sb.half_width_max_m[k] * ey_d, sb.half_height_max_m[k] * ez_d
        reach = max(math.sqrt(hw * hw + hh * hh), 1e-9)
        if min(z_a, z_b) >= reach:  # under water: its volume at its centre of volume
            lift = rho_g * rm.segment_volume_m3[k]
            moment_x = rho_g * sb.volume_x_m4[k]
            total -= lift
            for a in range(3):
                arm[a] -= lift * o[a] + moment_x * fr[a, 0]
            wet_seg[k] = 1.0
            continue
        if max(z_a, z_b) <= -reach:  # out of the water
            continue
        wet_volume = 0.0
        for i in range(sb.slice_start[k], sb.slice_start[k + 1]):
            x_i = rm.slice_x_m[i]
            z = z_ref + x_i * ex_d
            hw, hh = rm.slice_half_width_m[i] * ey_d, rm.slice_half_height_m[i] * ez_d
            half = math.sqrt(hw * hw + hh * hh)
            zeta = min(1.0, max(-1.0, z / max(half, 1e-9)))
            if zeta >= 1.0:
                f_wet = 1.0
            elif zeta <= -1.0:
                continue
            else:
                f_wet = (
                    0.5 * math.pi + math.asin(zeta) + zeta * math.sqrt(1.0 - zeta * zeta)
                ) / math.pi
            dv = rm.slice_volume_m3[i] * f_wet
            lift = rho_g * dv
            total -= lift
            for a in range(3):
                arm[a] -= lift * (o[a] + x_i * fr[a, 0])
            wet_volume += dv
        wet_seg[k] = wet_volume / rm.segment_volume_m3[k]
    out = np.zeros(6)
    for a in range(3):
        out[a] = total * down[a]
    _cross_into(arm, down, out[3:], 1.0)
    return out, wet_seg


@jit
def derivative(x: np.ndarray, jt: JointArrays, s: int, km: KernelModel) -> np.ndarray:
    """ẋ of [position (3), q (4), P (6), foil states (4F)] at configuration s."""
    hm = km.hm
    qn = math.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6])
    q = x[3:7] / qn
    r = rotation(q)
    down = r[2].copy()
    rel = np.empty(6)
    for i in range(6):
        rel[i] = x[7 + i] - jt.b[s, i]
    nu = np.zeros(6)
    for i in range(6):
        for j in range(6):
            nu[i] += jt.m_inv[s, i, j] * rel[j]
    wrench, wet_seg = restoring(x[2], down, jt, s, km.rm, km.segments)
    n_pts = jt.p_b.shape[1]
    v_l = np.empty(3 * n_pts)
    for pt in range(n_pts):
        for a in range(3):
            acc = jt.v_joint_l[s, 3 * pt + a]
            for j in range(6):
                acc += jt.g_p[s, pt, a, j] * nu[j]
            v_l[3 * pt + a] = acc
    n_foil = jt.span_b.shape[1]
    rates = np.empty(n_foil)
    for f in range(n_foil):
        rates[f] = jt.span_joint_rate[s, f] + (
            jt.span_b[s, f, 0] * nu[3] + jt.span_b[s, f, 1] * nu[4] + jt.span_b[s, f, 2] * nu[5]
        )
    c_f = hull_friction_coefficient(nu[0], hm)
    f_l, foil_rates = link_forces_l(v_l, rates, x[13:].copy(), c_f, hm)
    n_seg = wet_seg.shape[0]
    for pt in range(n_pts):
        if pt < n_seg:
            scale = wet_seg[pt]
        else:
            f = pt - n_seg
            depth = x[2]
            for a in range(3):
                depth += jt.p_b[s, pt, a] * down[a]
            scale = min(1.0, max(0.0, 0.5 + 0.5 * depth / km.foil_half_chord_m[f]))
        for a in range(3):
            f_l[3 * pt + a] *= scale
    for i in range(6):
        for pt in range(n_pts):
            for a in range(3):
                wrench[i] += jt.g_p[s, pt, a, i] * f_l[3 * pt + a]
    x_dot = np.empty(x.shape[0])
    for a in range(3):
        x_dot[a] = r[a, 0] * nu[0] + r[a, 1] * nu[1] + r[a, 2] * nu[2] + km.current_n_mps[a]
    w0, w1, w2 = nu[3], nu[4], nu[5]
    x_dot[3] = 0.5 * (-q[1] * w0 - q[2] * w1 - q[3] * w2)
    x_dot[4] = 0.5 * (q[0] * w0 - q[3] * w1 + q[2] * w2)
    x_dot[5] = 0.5 * (q[3] * w0 + q[0] * w1 - q[1] * w2)
    x_dot[6] = 0.5 * (-q[2] * w0 + q[1] * w1 + q[0] * w2)
    mom = x[7:13]
    p_dot = wrench[:3].copy()
    h_dot = wrench[3:].copy()
    _cross_into(mom[:3], nu[3:], p_dot, 1.0)  # p × ω
    _cross_into(mom[3:], nu[3:], h_dot, 1.0)  # h × ω
    _cross_into(mom[:3], nu[:3], h_dot, 1.0)  # p × v_r
    x_dot[7:10] = p_dot
    x_dot[10:13] = h_dot
    x_dot[13:] = foil_rates
    return x_dot


@jit
def current_twist(q: np.ndarray, current_n: np.ndarray) -> np.ndarray:
    """[Rᵀ v_c, 0] (6,)."""
    r = rotation(q)
    out = np.zeros(6)
    for a in range(3):
        out[a] = r[0, a] * current_n[0] + r[1, a] * current_n[1] + r[2, a] * current_n[2]
    return out


@jit
def contact(x: np.ndarray, jt: JointArrays, s: int, km: KernelModel) -> bool:
    """The walls and the floor after a substep (restoring.pool_contact), in place."""
    q = x[3:7].copy()
    r = rotation(q)
    cur = current_twist(q, km.current_n_mps)
    nu = np.empty(6)
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += jt.m_inv[s, i, j] * (x[7 + j] - jt.b[s, j])
        nu[i] = acc + cur[i]
    lo = np.full(3, math.inf)
    hi = np.full(3, -math.inf)
    out = jt.outline_b[s]
    for i in range(out.shape[0]):
        for a in range(3):
            pa = x[a] + r[a, 0] * out[i, 0] + r[a, 1] * out[i, 1] + r[a, 2] * out[i, 2]
            lo[a] = min(lo[a], pa)
            hi[a] = max(hi[a], pa)
    bd = km.bounds
    shift = np.array(
        (
            max(0.0, bd[0] - lo[0]) - max(0.0, hi[0] - bd[1]),
            max(0.0, bd[2] - lo[1]) - max(0.0, hi[1] - bd[3]),
            -max(0.0, hi[2] - bd[4]),
        )
    )
    if shift[0] == 0.0 and shift[1] == 0.0 and shift[2] == 0.0:
        return False
    v_n = r @ nu[:3]
    for a in range(3):
        if (shift[a] > 0.0 and v_n[a] < 0.0) or (shift[a] < 0.0 and v_n[a] > 0.0):
            v_n[a] = 0.0
        x[a] += shift[a]
    for a in range(3):
        nu[a] = r[0, a] * v_n[0] + r[1, a] * v_n[1] + r[2, a] * v_n[2]
    for i in range(6):
        acc = jt.b[s, i]
        for j in range(6):
            acc += jt.m[s, i, j] * (nu[j] - cur[j])
        x[7 + i] = acc
    return True


@jit
def integrate(
    x: np.ndarray,
    n_sub: int,
    h: float,
    jt: JointArrays,
    km: KernelModel,
    contacts: int,
    in_contact: bool,
) -> tuple[np.ndarray, int, bool]:
    """RK4 over the period's n_sub substeps of h [s] (configurations 4i … 4i + 3 for
    substep i), q renormalised and the walls and floor applied after each."""
    for i in range(n_sub):
        c = 4 * i
        k1 = derivative(x, jt, c, km)
        k2 = derivative(x + 0.5 * h * k1, jt, c + 1, km)
        k3 = derivative(x + 0.5 * h * k2, jt, c + 2, km)
        k4 = derivative(x + h * k3, jt, c + 3, km)
        x = x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        qn = math.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6])
        for a in range(3, 7):
            x[a] /= qn
        if km.walls:
            touching = contact(x, jt, c + 4, km)
            if touching and not in_contact:
                contacts += 1
            in_contact = touching
    return x, contacts, in_contact


@jit_inline
def inverse_spd(a: np.ndarray) -> np.ndarray:
    """a⁻¹ of a symmetric positive definite matrix by Gauss–Jordan elimination (no pivoting
    needed: the pivots of an SPD matrix are positive)."""
    n = a.shape[0]
    w = a.copy()
    inv = np.eye(n)
    for c in range(n):
        pivot = w[c, c]
        for j in range(n):
            w[c, j] /= pivot
            inv[c, j] /= pivot
        for r in range(n):
            if r != c:
                f = w[r, c]
                if f != 0.0:
                    for j in range(n):
                        w[r, j] -= f * w[c, j]
                        inv[r, j] -= f * inv[c, j]
    return inv


@jit
def joint_arrays(theta: np.ndarray, theta_dot: np.ndarray, sm: StepModel) -> JointArrays:
    """six_dof.joint_terms compiled: M(θ), M⁻¹, b(θ, θ̇), the force points' maps, the
    bodies' frames and centres of gravity and the outline of every configuration (S, n)."""
    km = sm.km
    kin = link_kinematics(theta, theta_dot, km)
    frames = joint_frames(theta, km).frames  # (S, K, 3, 3)
    n_cfg, n_pts = kin.p_b.shape[0], kin.p_b.shape[1]
    n_body = sm.frame_point.shape[0]
    n_foil = sm.foil_frame.shape[0]
    cg_local = sm.kernel.rm.cg_local
    mm = np.zeros((n_cfg, 6, 6))
    m_inv = np.empty((n_cfg, 6, 6))
    b = np.zeros((n_cfg, 6))
    g_p = np.empty((n_cfg, n_pts, 3, 6))
    span_b = np.empty((n_cfg, n_foil, 3))
    span_rate = np.empty((n_cfg, n_foil))
    body_p = np.empty((n_cfg, n_body, 3))
    body_frames = np.empty((n_cfg, n_body, 3, 3))
    cg = np.empty((n_cfg, n_body, 3))
    n_out = hull_points_b(kin, 0, km).shape[0]
    outline = np.empty((n_cfg, n_out, 3))
    g = np.zeros((6, 6))
    v_joint = np.empty(6)
    ig = np.empty((6, 6))
    for s in range(n_cfg):
        for pt in range(n_pts):  # G_p = [R_pᵀ, −R_pᵀ [p]×]; row a of −R_pᵀ [p]× is p × r_a
            r, p = kin.r_b[s, pt], kin.p_b[s, pt]
            for a in range(3):
                for c in range(3):
                    g_p[s, pt, a, c] = r[c, a]
                g_p[s, pt, a, 3] = p[1] * r[2, a] - p[2] * r[1, a]
                g_p[s, pt, a, 4] = p[2] * r[0, a] - p[0] * r[2, a]
                g_p[s, pt, a, 5] = p[0] * r[1, a] - p[1] * r[0, a]
        for k in range(n_body):  # G_k = [[R_kᵀ, −R_kᵀ [p_k]×], [0, frame_kᵀ]]
            pt = sm.frame_point[k]
            f = frames[s, k]
            for a in range(3):
                for c in range(6):
                    g[a, c] = g_p[s, pt, a, c]
                    g[3 + a, c] = 0.0
                for c in range(3):
                    g[3 + a, 3 + c] = f[c, a]
                v_joint[a] = kin.v_joint_l[s, 3 * pt + a]
                v_joint[3 + a] = kin.omega_joint_l[s, k, a]
                body_p[s, k, a] = kin.p_b[s, pt, a]
                cg[s, k, a] = kin.p_b[s, pt, a] + (
                    f[a, 0] * cg_local[k, 0] + f[a, 1] * cg_local[k, 1] + f[a, 2] * cg_local[k, 2]
                )
            body_frames[s, k] = f
            inertia = sm.inertia[k]
            for i in range(6):  # I_k G_k
                for c in range(6):
                    acc = 0.0
                    for j in range(6):
                        acc += inertia[i, j] * g[j, c]
                    ig[i, c] = acc
            for i in range(6):  # M += G_kᵀ I_k G_k, b += G_kᵀ I_k V_k^joint
                for c in range(6):
                    acc = 0.0
                    for j in range(6):
                        acc += g[j, i] * ig[j, c]
                    mm[s, i, c] += acc
                acc = 0.0
                for j in range(6):
                    acc += ig[j, i] * v_joint[j]
                b[s, i] += acc
        m_inv[s] = inverse_spd(mm[s])
        for fo in range(n_foil):
            frame, axis = sm.foil_frame[fo], sm.foil_span_axis[fo]
            for a in range(3):
                span_b[s, fo, a] = frames[s, frame, a, axis]
            span_rate[s, fo] = kin.omega_joint_l[s, frame, axis]
        outline[s] = hull_points_b(kin, s, km)
    return JointArrays(
        mm, m_inv, b, g_p, kin.v_joint_l, kin.p_b, span_b, span_rate, body_p, body_frames, cg,
        outline,
    )  # fmt: skip


@jit
def advance(
    ref: ModelRef,
    theta_rad: np.ndarray,
    theta_dot_radps: np.ndarray,
    position_n: np.ndarray,
    attitude_q: np.ndarray,
    nu6: np.ndarray,
    foil_states: np.ndarray,
    wall_contacts: int,
    in_contact: bool,
    pwm_us: np.ndarray,
    dt_us: int,
) -> tuple[np.ndarray, int, bool]:
    """One control period of dt_us > 0 µs with the (valid) pulses held, the model behind
    its handle (compiled.py), as plant.advance: the servos over the period (their RK4
    stages recorded), the joint terms of every stage as one batch, the body's substeps.
    Returns the new state as one vector [θ (n), θ̇ (n), x_n, y_n, ψ, u, v, r, foil states
    (4F), position (3), q (4), ν (6)], the contacts so far and whether it touches now."""
    sm = ref.model
    cmd = pwm_to_command(pwm_us, sm.servo)
    n_sub = max(1, math.ceil(dt_us / sm.max_substep_us - 1e-9))
    h = dt_us * 1e-6 / n_sub
    n = theta_rad.shape[0]
    x_servo = np.empty(2 * n)
    x_servo[:n] = theta_rad
    x_servo[n:] = theta_dot_radps
    servo_states = np.empty((4 * n_sub + 1, 2 * n))
    servo_args = (cmd, sm.servo)
    for i in range(n_sub):
        x_servo, xs, _ = servo_rk4_stages(x_servo, servo_args, h)
        servo_states[4 * i : 4 * i + 4] = xs
    servo_states[-1] = x_servo
    jt = joint_arrays(
        np.ascontiguousarray(servo_states[:, :n]), np.ascontiguousarray(servo_states[:, n:]), sm
    )
    km = sm.kernel
    n_foil_values = foil_states.shape[0]
    x = np.empty(13 + n_foil_values)
    x[:3] = position_n
    x[3:7] = attitude_q
    cur = current_twist(attitude_q, km.current_n_mps)
    for i in range(6):
        acc = jt.b[0, i]
        for j in range(6):
            acc += jt.m[0, i, j] * (nu6[j] - cur[j])
        x[7 + i] = acc
    x[13:] = foil_states
    x, wall_contacts, in_contact = integrate(x, n_sub, h, jt, km, wall_contacts, in_contact)
    q = x[3:7]
    cur = current_twist(q, km.current_n_mps)
    last = 4 * n_sub
    y = np.empty(2 * n + 6 + n_foil_values + 13)
    y[: 2 * n] = x_servo
    o = 2 * n + 6 + n_foil_values  # position, q, then ν
    y[o : o + 7] = x[:7]
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += jt.m_inv[last, i, j] * (x[7 + j] - jt.b[last, j])
        y[o + 7 + i] = acc + cur[i]
    w, qx, qy, qz = q[0], q[1], q[2], q[3]  # the zyx yaw (six_dof_state.euler_zyx_rad)
    yaw = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    y[2 * n] = x[0]
    y[2 * n + 1] = x[1]
    y[2 * n + 2] = wrap_pi(yaw)
    y[2 * n + 3] = y[o + 7]
    y[2 * n + 4] = y[o + 8]
    y[2 * n + 5] = y[o + 12]
    y[2 * n + 6 : o] = x[13:]
    return y, wall_contacts, in_contact
