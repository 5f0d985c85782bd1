"""The 6-DOF plant's substeps, compiled (compiled.py): what six_dof.py's numpy reference
(`six_dof.derivative`, `restoring.restoring_wrench`, `six_dof.contact`) computes, as
scalar loops — the same equations, term by term (tests/plant/test_six_dof.py compares them
to rounding). `integrate` runs a control period's RK4 substeps with the walls and floor
after each; six_dof.step calls it once a period.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sitl_plant.compiled import jit, jit_inline
from sitl_plant.forces import HydroModel, hull_friction_coefficient, link_forces_l
from sitl_plant.restoring import RestoringModel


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


class KernelModel(NamedTuple):
    """The constants the kernel takes."""

    rm: RestoringModel
    hm: HydroModel
    current_n_mps: np.ndarray  # (3,)
    foil_half_chord_m: np.ndarray  # (F,)
    walls: bool
    bounds: np.ndarray  # (5,) x_min, x_max, y_min, y_max, floor [m]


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
    depth_m: float, down: np.ndarray, jt: JointArrays, s: int, rm: RestoringModel
) -> tuple[np.ndarray, np.ndarray]:
    """Weight and buoyancy about the body origin (6,) and the segments' wet fractions (S,)."""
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
    # per hull body: its reference point's depth and its axes' vertical components (a
    # slice's depth is z_o + x e_x·d, its section's vertical reach from e_y·d and e_z·d)
    z_ref = np.empty(n_seg)
    ex_d = np.empty(n_seg)
    ey_d = np.empty(n_seg)
    ez_d = np.empty(n_seg)
    for k in range(n_seg):
        f, o = jt.body_frames[s, k], jt.body_p_b[s, k]
        z_ref[k] = depth_m + o[0] * down[0] + o[1] * down[1] + o[2] * down[2]
        ex_d[k] = f[0, 0] * down[0] + f[1, 0] * down[1] + f[2, 0] * down[2]
        ey_d[k] = f[0, 1] * down[0] + f[1, 1] * down[1] + f[2, 1] * down[2]
        ez_d[k] = f[0, 2] * down[0] + f[1, 2] * down[1] + f[2, 2] * down[2]
    rho_g = rm.rho_kg_m3 * g
    for i in range(rm.slice_volume_m3.shape[0]):
        k = rm.slice_frame[i]
        x_i = rm.slice_x_m[i]
        z = z_ref[k] + x_i * ex_d[k]
        hw, hh = rm.slice_half_width_m[i] * ey_d[k], rm.slice_half_height_m[i] * ez_d[k]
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
        fr, o = jt.body_frames[s, k], jt.body_p_b[s, k]
        for a in range(3):
            arm[a] -= lift * (o[a] + x_i * fr[a, 0])
        wet_seg[k] += dv
    for k in range(wet_seg.shape[0]):
        wet_seg[k] /= rm.segment_volume_m3[k]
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
    wrench, wet_seg = restoring(x[2], down, jt, s, km.rm)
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
