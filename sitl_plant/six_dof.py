"""The articulated body in six degrees of freedom (`--model 6dof`).

The planar full model (rigid_body.py) extended to the floating base's six: the head's pose
is its NED position (depth z, + down) and a unit quaternion q ({b} → NED;
six_dof_state.py says why not Euler angles), and the chain's generalised momentum is 6-D,

    P = [p, h] = M(θ) ν_r + b(θ, θ̇),     ν_r = [v_r, ω] = ν − [Rᵀ v_c, 0]

(p the linear momentum in {b}, h the angular momentum about the body origin, of the robot
and the water it carries along, both relative to the water's frame: with a uniform current
it is inertial). Per body k of the chain (inertia.py: its 6×6 rigid + added inertia I_k
about its reference point o_k, in its own axes), G_k (6×6) maps ν_r to its twist,

    G_k = [[R_kᵀ, −R_kᵀ [p_k]×], [0, R_kᵀ]],     V_k = G_k ν_r + V_k^joint,

with R_k its frame and p_k its reference point in {b} (kinematics.py), V_k^joint the twist
its joints give it — every joint axis, yaw and pitch, acts — and

    M(θ) = Σ G_kᵀ I_k G_k (6×6),     b(θ, θ̇) = Σ G_kᵀ I_k V_k^joint.

Restricted to ν_r = [u, v, 0, 0, 0, r] this is exactly the planar M and b of
`inertia.chain_momentum_terms`. The momentum follows Kirchhoff's equations in {b} (Lamb
1932 §124; Fossen 2021 §6.3, whose signs these are: ∂T/∂ν taken in the rotating frame),

    ṗ = p × ω + F,      ḣ = h × ω + p × v_r + T,

whose planar part is rigid_body.py's ṗ_x = X + r p_y, ṗ_y = Y − r p_x, ḣ_z = N + v_r p_x −
u_r p_y. The pose follows ṗos_n = R(q) v_r + v_c and q̇ = ½ q ⊗ (0, ω) (Fossen eq. 2.86),
q renormalised after each substep. [F, T] is the hydrodynamic wrench plus the restoring one:

* the per-link forces of forces.py (`link_forces_l`, the same coefficient functions), now
  with the cross-flow in each segment's full normal plane — lateral and vertical, which
  `link_forces_l` already computes and the planar model drops (`dropped_wrench`) — and the
  fluke and flippers as foils in 3-D: each point's velocity is its link frame's v_joint +
  G_p ν_r with the 6-D G_p = [R_pᵀ, −R_pᵀ [p]×], a foil's pitch rate is its joints' plus ω
  about its span, and every force's full moment acts, τ = Σ G_pᵀ F_p; the flippers' lift is
  along the head's z: they are dive planes;
* weight and buoyancy, the free surface and the floor: restoring.py.

The reactive forces stay inside M(θ) and b, as in the planar model. `step` runs a control
period as one compiled call (six_dof_kernel.advance: the servos, the joint-only terms of
every RK4 stage, the substeps), its constants behind one handle as the planar step's. This
module is the readable specification: `joint_terms` (M, b, the force points' maps) and
`derivative` in numpy, and `reference_step`, the period integrated with them, which the
compiled step is tested against (tests/plant/test_six_dof.py). It shares no state layout or
loop with the planar `plant.advance`, which stays as it was.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from sitl_plant.compiled import ModelRef, make_ref
from sitl_plant.forces import hull_friction_coefficient, link_forces_l
from sitl_plant.kinematics import hull_points_b, joint_frames, link_kinematics
from sitl_plant.plant import PlantConfig, PlantModel, max_substep_s, plant_model, servo_rk4_stages
from sitl_plant.restoring import (
    RestoringModel,
    SliceGeometry,
    build_restoring_model,
    restoring_wrench,
    slice_geometry,
)
from sitl_plant.servos import pwm_to_command, validate_pwm
from sitl_plant.six_dof_kernel import (
    JointArrays,
    KernelModel,
    StepModel,
    advance,
    contact,
    segment_bounds,
)
from sitl_plant.six_dof_state import SixDofState, euler_zyx_rad, quaternion_of_euler, rotation_n_b
from sitl_plant.state import PlantState, wrap_pi


def skew(v: np.ndarray) -> np.ndarray:
    """[v]× (…, 3, 3) of vectors (…, 3): [v]× a = v × a."""
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of two 3-vectors (numpy's cross costs ten times more at this size)."""
    return np.array(
        (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    )


def lowered_inertia(rigid: np.ndarray, depth_m: float) -> np.ndarray:
    """A body's rigid 6×6 inertia (about its reference point, own axes) with its mass moved
    depth_m along its own z: H(δ)ᵀ I H(δ), H(δ) = [[1, −[δ]×], [0, 1]] (Fossen 2021, eq.
    3.44 — the velocity of the moved mass is v + ω × δ)."""
    h = np.eye(6)
    h[:3, 3:] = -skew(np.array((0.0, 0.0, depth_m)))
    out: np.ndarray = h.T @ rigid @ h
    return out


class SixDofModel(NamedTuple):
    """Constants of the 6-DOF plant, derived once per config."""

    base: PlantModel  # the planar model's stages: servos, kinematics, forces, chain, world
    inertia: np.ndarray  # (K, 6, 6) each body's rigid + added inertia (ballast applied)
    rigid: np.ndarray  # (K, 6, 6) its rigid part
    frame_point: np.ndarray  # (K,) each body's reference point (kinematics.py)
    foil_frame: np.ndarray  # (F,) the frame each foil rides on
    foil_span_axis: np.ndarray  # (F,) that frame's span column
    foil_half_chord_m: np.ndarray  # (F,)
    n_segments: int
    restoring: RestoringModel
    current_n_mps: np.ndarray  # (3,) the uniform current in NED
    bounds: tuple[float, float, float, float, float] | None  # walls and floor; None: open
    max_substep_us: float
    kernel: KernelModel  # the compiled substeps' constants (six_dof_kernel.py)
    step_model: StepModel  # the compiled step's constants (six_dof_kernel.py) …
    ref: ModelRef  # … and its handle on them


_MODELS: dict[int, tuple[PlantConfig, SixDofModel]] = {}


def six_dof_model(config: PlantConfig) -> SixDofModel:
    """The 6-DOF constants of `config`, built once (cache keyed by identity)."""
    hit = _MODELS.get(id(config))
    if hit is not None and hit[0] is config:
        return hit[1]
    if len(_MODELS) > 64:
        _MODELS.clear()
    base = plant_model(config)
    rb, world = config.rigid_body, config.world
    chain = base.chain
    rigid = np.array([lowered_inertia(r, rb.ballast_below_m) for r in chain.rigid])
    inertia = np.asarray(chain.inertia) - np.asarray(chain.rigid) + rigid
    foils = config.geometry.foils
    n_seg = base.hm.k_seg.shape[0]
    restoring = build_restoring_model(
        config.geometry, chain, world.rho_kg_m3, rb.gravity_mps2, rb.ballast_below_m
    )
    kernel = KernelModel(
        restoring,
        base.hm,
        np.array((*world.current_n_mps, 0.0)),
        np.array([0.5 * f.chord_m for f in foils]),
        world.walls,
        np.array((world.x_min_m, world.x_max_m, world.y_min_m, world.y_max_m, world.depth_m)),
        segment_bounds(restoring),
    )
    foil_frame = np.array([f.frame for f in foils], dtype=np.intp)
    step_model = StepModel(
        base.servo,
        base.km,
        kernel,
        inertia,
        np.asarray(chain.frame_point),
        foil_frame,
        np.asarray(base.km.foil_span_axis),
        max_substep_s(config) * 1e6,
    )
    model = SixDofModel(
        base=base,
        inertia=inertia,
        rigid=rigid,
        frame_point=np.asarray(chain.frame_point),
        foil_frame=foil_frame,
        foil_span_axis=np.asarray(base.km.foil_span_axis),
        foil_half_chord_m=np.array([0.5 * f.chord_m for f in foils]),
        n_segments=n_seg,
        restoring=restoring,
        current_n_mps=np.array((*world.current_n_mps, 0.0)),
        bounds=(world.x_min_m, world.x_max_m, world.y_min_m, world.y_max_m, world.depth_m)
        if world.walls
        else None,
        max_substep_us=max_substep_s(config) * 1e6,
        kernel=kernel,
        step_model=step_model,
        ref=make_ref(step_model),
    )
    _MODELS[id(config)] = (config, model)
    return model


class JointTerms(NamedTuple):
    """Everything that depends on the joints only, for S configurations (the RK4 stages of
    one control period)."""

    m: np.ndarray  # (S, 6, 6) M(θ)
    m_inv: np.ndarray  # (S, 6, 6)
    b: np.ndarray  # (S, 6) momentum of the joint motion
    g_p: np.ndarray  # (S, P, 3, 6) ν_r → each force point's link-frame velocity
    v_joint_l: np.ndarray  # (S, 3P) the joints' part of it
    p_b: np.ndarray  # (S, P, 3) the force points in {b}
    span_b: np.ndarray  # (S, F, 3) each foil's span axis in {b}
    span_joint_rate: np.ndarray  # (S, F) its joints' pitch rate about it [rad/s]
    cg_b: np.ndarray  # (S, K, 3) the bodies' centres of gravity in {b}
    outline_b: np.ndarray  # (S, n, 3) outline points for contacts
    body_p_b: np.ndarray  # (S, K, 3) bodies' reference points in {b}
    body_frames: np.ndarray  # (S, K, 3, 3) their frames (point frames, see kinematics.py)
    body_twist_joint: np.ndarray  # (S, K, 6) their joint-caused twists, own axes
    body_g: np.ndarray  # (S, K, 6, 6) their G_k

    def slices_at(self, s: int, rm: RestoringModel) -> SliceGeometry:
        """The buoyancy slices of configuration s (numpy reference, tests)."""
        return slice_geometry(self.body_p_b[s], self.body_frames[s], rm)


def joint_terms(theta: np.ndarray, theta_dot: np.ndarray, m: SixDofModel) -> JointTerms:
    """M(θ), b(θ, θ̇), the force points' maps and the slices of every configuration."""
    km = m.base.km
    kin = link_kinematics(np.ascontiguousarray(theta), np.ascontiguousarray(theta_dot), km)
    frames = joint_frames(np.ascontiguousarray(theta), km).frames  # (S, K, 3, 3)
    n_cfg, n_pts = kin.p_b.shape[0], kin.p_b.shape[1]
    fp = m.frame_point
    r_p = kin.r_b[:, fp]  # linear rows in the reference point's axes (as inertia.py)
    p_k = kin.p_b[:, fp]
    r_pt = np.swapaxes(r_p, -1, -2)
    g = np.zeros((n_cfg, fp.shape[0], 6, 6))
    g[..., :3, :3] = r_pt
    g[..., :3, 3:] = -r_pt @ skew(p_k)
    g[..., 3:, 3:] = np.swapaxes(frames, -1, -2)
    v_joint = np.concatenate(
        (kin.v_joint_l.reshape(n_cfg, n_pts, 3)[:, fp], kin.omega_joint_l), axis=-1
    )
    ig = np.einsum("kab,skbc->skac", m.inertia, g)
    mm = np.einsum("skab,skac->sbc", g, ig)
    b = np.einsum("skab,ska->sb", ig, v_joint)
    r_all_t = np.swapaxes(kin.r_b, -1, -2)
    g_p = np.concatenate((r_all_t, -r_all_t @ skew(kin.p_b)), axis=-1)
    ff, axis = m.foil_frame, m.foil_span_axis
    span_b = np.stack(  # (S, F, 3): column `axis` of the foil's frame
        [frames[:, f, :, a] for f, a in zip(ff.tolist(), axis.tolist(), strict=True)], axis=1
    ).reshape(n_cfg, ff.shape[0], 3)
    span_rate = kin.omega_joint_l[:, ff, axis]
    cg = p_k + np.einsum("skij,kj->ski", frames, m.restoring.cg_local)
    outline = np.array([hull_points_b(kin, s, km) for s in range(n_cfg)])
    return JointTerms(
        mm, np.linalg.inv(mm), b, g_p, kin.v_joint_l, kin.p_b, span_b, span_rate, cg,
        outline, p_k, frames, v_joint, g,
    )  # fmt: skip


def kernel_arrays(t: JointTerms) -> JointArrays:
    """The joint terms as the compiled kernel takes them (contiguous float64)."""
    c = np.ascontiguousarray
    return JointArrays(
        c(t.m), c(t.m_inv), c(t.b), c(t.g_p), c(t.v_joint_l), c(t.p_b), c(t.span_b),
        c(t.span_joint_rate), c(t.body_p_b), c(t.body_frames), c(t.cg_b), c(t.outline_b),
    )  # fmt: skip


def quaternion_rate(q: np.ndarray, w: np.ndarray) -> np.ndarray:
    """q̇ = ½ q ⊗ (0, ω) for q = (w, x, y, z) and ω in {b} (Fossen 2021, eq. 2.86)."""
    q0, q1, q2, q3 = q
    return 0.5 * np.array(
        (
            -q1 * w[0] - q2 * w[1] - q3 * w[2],
            q0 * w[0] - q3 * w[1] + q2 * w[2],
            q3 * w[0] + q0 * w[1] - q1 * w[2],
            -q2 * w[0] + q1 * w[1] + q0 * w[2],
        )
    )


# The integrator's state: [position NED (3), q (4), P (6), foil states (4F)]
POS, QUAT, MOM, FOILS = slice(0, 3), slice(3, 7), slice(7, 13), 13


def wet_fraction_of_foil(depth_m: np.ndarray, half_chord_m: np.ndarray) -> np.ndarray:
    """A foil's wet fraction: 0 above the surface, 1 below, linear over ± its semi-chord."""
    out: np.ndarray = np.clip(0.5 + 0.5 * depth_m / half_chord_m, 0.0, 1.0)
    return out


def derivative(x: np.ndarray, t: JointTerms, s: int, m: SixDofModel) -> np.ndarray:
    """ẋ at joint configuration s of the batch."""
    q = x[QUAT] / math.sqrt(float(np.dot(x[QUAT], x[QUAT])))
    r_nb = rotation_n_b(q)
    down_b = r_nb[2]  # NED z in {b}: Rᵀ e_z
    mom = x[MOM]
    nu_r = t.m_inv[s] @ (mom - t.b[s])
    v_r, w = nu_r[:3], nu_r[3:]
    rest = restoring_wrench(float(x[2]), down_b, t.slices_at(s, m.restoring), m.restoring)
    hm = m.base.hm
    v_l = t.v_joint_l[s] + (t.g_p[s] @ nu_r).reshape(-1)
    rates = t.span_joint_rate[s] + t.span_b[s] @ w
    c_f = hull_friction_coefficient(float(nu_r[0]), hm)
    f_l, foil_rates = link_forces_l(np.ascontiguousarray(v_l), rates, x[FOILS:], c_f, hm)
    f_p = f_l.reshape(-1, 3)
    n_seg = m.n_segments
    f_p[:n_seg] *= rest.segment_wet[:, None]
    foil_depth = x[2] + t.p_b[s, n_seg:] @ down_b
    f_p[n_seg:] *= wet_fraction_of_foil(foil_depth, m.foil_half_chord_m)[:, None]
    tau = np.einsum("pai,pa->i", t.g_p[s], f_p) + rest.wrench_b
    p, h = mom[:3], mom[3:]
    x_dot = np.empty_like(x)
    x_dot[POS] = r_nb @ v_r + m.current_n_mps
    x_dot[QUAT] = quaternion_rate(q, w)
    x_dot[7:10] = cross(p, w) + tau[:3]
    x_dot[10:13] = cross(h, w) + cross(p, v_r) + tau[3:]
    x_dot[FOILS:] = foil_rates
    return x_dot


def current_b6(q: np.ndarray, m: SixDofModel) -> np.ndarray:
    """[Rᵀ v_c, 0] (6,): the current as a twist in {b}."""
    out = np.zeros(6)
    out[:3] = rotation_n_b(q).T @ m.current_n_mps
    return out


def floating_depth_m(config: PlantConfig) -> float:
    """Depth of the origin at which the straight, level body's buoyancy equals its weight
    (bisection); the depth at which it just submerges when it does not float."""
    m = six_dof_model(config)
    t = joint_terms(np.zeros((1, config.n_joints)), np.zeros((1, config.n_joints)), m)
    down = np.array((0.0, 0.0, 1.0))

    def heave(z: float) -> float:
        return float(
            restoring_wrench(z, down, t.slices_at(0, m.restoring), m.restoring).wrench_b[2]
        )

    lo, hi = -0.2, 0.2  # Z > 0 (sinks) above, ≤ 0 once submerged if it floats
    if heave(hi) >= 0.0:
        return float(
            np.max(config.geometry.half_heights(np.linspace(0, config.geometry.length_m, 400)))
        )
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if heave(mid) > 0.0 else (lo, mid)
    return 0.5 * (lo + hi)


def lift_planar(state: PlantState, config: PlantConfig) -> SixDofState:
    """A planar state as a 6-DOF one: level, floating (`floating_depth_m`), w = p = q = 0."""
    u, v, r = state.nu.tolist()
    x, y, psi = state.eta.tolist()
    return SixDofState(
        time_usec=state.time_usec,
        eta=state.eta,
        nu=state.nu,
        theta_rad=state.theta_rad,
        wall_contacts=state.wall_contacts,
        in_contact=state.in_contact,
        theta_dot_radps=state.theta_dot_radps,
        foil_states=state.foil_states,
        position_n=np.array((x, y, floating_depth_m(config))),
        attitude_q=quaternion_of_euler(0.0, 0.0, psi),
        nu6=np.array((u, v, 0.0, 0.0, 0.0, r)),
    )


def _checked(
    state: PlantState, pwm_us: np.ndarray, dt_s: float, config: PlantConfig
) -> tuple[SixDofModel, np.ndarray, SixDofState, int]:
    """The model, the valid pulses, the state as a 6-DOF one and the period [µs]."""
    if not math.isfinite(dt_s) or dt_s < 0.0:
        raise ValueError(f"dt_s must be finite and ≥ 0, got {dt_s}")
    m = six_dof_model(config)
    n = config.n_joints
    pwm = validate_pwm(pwm_us, n)
    s6 = state if isinstance(state, SixDofState) else lift_planar(state, config)
    if s6.theta_rad.shape[0] != n or s6.foil_states.shape[0] != 4 * config.n_foils:
        raise ValueError("the state does not match the vehicle (start from config.initial_state())")
    return m, pwm, s6, round(dt_s * 1e6)


def step(state: PlantState, pwm_us: np.ndarray, dt_s: float, config: PlantConfig) -> SixDofState:
    """`plant.step` for the 6-DOF model: the same servos and stages, RK4 with the same
    substeps, the walls and floor after each, as one compiled call (six_dof_kernel.advance).
    A planar state is lifted (`lift_planar`)."""
    m, pwm, s6, dt_us = _checked(state, pwm_us, dt_s, config)
    if dt_us == 0:
        return s6
    y, contacts, in_contact = advance(
        m.ref,
        s6.theta_rad,
        s6.theta_dot_radps,
        s6.position_n,
        s6.attitude_q,
        s6.nu6,
        s6.foil_states,
        s6.wall_contacts,
        s6.in_contact,
        pwm,
        dt_us,
    )
    y.setflags(write=False)  # the new state's arrays are read-only views of it
    n, n_foil_values = config.n_joints, s6.foil_states.shape[0]
    o = 2 * n + 6 + n_foil_values
    return SixDofState.of_step(
        time_usec=s6.time_usec + dt_us,
        eta=y[2 * n : 2 * n + 3],
        nu=y[2 * n + 3 : 2 * n + 6],
        theta_rad=y[:n],
        wall_contacts=contacts,
        in_contact=in_contact,
        theta_dot_radps=y[n : 2 * n],
        foil_states=y[2 * n + 6 : o],
        position_n=y[o : o + 3],
        attitude_q=y[o + 3 : o + 7],
        nu6=y[o + 7 : o + 13],
    )


def reference_step(
    state: PlantState, pwm_us: np.ndarray, dt_s: float, config: PlantConfig
) -> SixDofState:
    """`step` as the numpy specification computes it: `joint_terms` for every RK4 stage,
    RK4 on `derivative`, q renormalised after each substep; only the walls and floor are
    the compiled `six_dof_kernel.contact` (tests compare `step` with this)."""
    m, pwm, s6, dt_us = _checked(state, pwm_us, dt_s, config)
    if dt_us == 0:
        return s6
    n = config.n_joints
    cmd = pwm_to_command(pwm, m.base.servo)
    n_sub = max(1, math.ceil(dt_us / m.max_substep_us - 1e-9))
    h = dt_us * 1e-6 / n_sub
    x_servo = np.concatenate((s6.theta_rad, s6.theta_dot_radps))
    servo_states = np.empty((4 * n_sub + 1, 2 * n))
    for i in range(n_sub):
        x_servo, xs, _ = servo_rk4_stages(x_servo, (cmd, m.base.servo), h)
        servo_states[4 * i : 4 * i + 4] = xs
    servo_states[-1] = x_servo
    t = joint_terms(servo_states[:, :n], servo_states[:, n:], m)
    arrays = kernel_arrays(t)
    x = np.empty(FOILS + s6.foil_states.shape[0])
    x[POS], x[QUAT] = s6.position_n, s6.attitude_q
    x[MOM] = t.m[0] @ (s6.nu6 - current_b6(s6.attitude_q, m)) + t.b[0]
    x[FOILS:] = s6.foil_states
    contacts, in_contact = s6.wall_contacts, s6.in_contact
    for i in range(n_sub):
        c = 4 * i
        k1 = derivative(x, t, c, m)
        k2 = derivative(x + 0.5 * h * k1, t, c + 1, m)
        k3 = derivative(x + 0.5 * h * k2, t, c + 2, m)
        k4 = derivative(x + h * k3, t, c + 3, m)
        x = x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        x[QUAT] /= math.sqrt(float(np.dot(x[QUAT], x[QUAT])))
        if config.world.walls:
            touching = bool(contact(x, arrays, c + 4, m.kernel))
            contacts += int(touching and not in_contact)
            in_contact = touching
    q = x[QUAT]
    nu6 = t.m_inv[-1] @ (x[MOM] - t.b[-1]) + current_b6(q, m)
    yaw = wrap_pi(euler_zyx_rad(q)[2])
    return SixDofState(
        time_usec=s6.time_usec + dt_us,
        eta=np.array((x[0], x[1], yaw)),
        nu=np.array((nu6[0], nu6[1], nu6[5])),
        theta_rad=x_servo[:n],
        wall_contacts=contacts,
        in_contact=in_contact,
        theta_dot_radps=x_servo[n:],
        foil_states=x[FOILS:],
        position_n=x[POS],
        attitude_q=q,
        nu6=nu6,
    )


def neutral_trim(config: PlantConfig, ballast_below_m: float) -> PlantConfig:
    """The test variant of a vehicle trimmed neutral: its mass made equal to the water its
    hull displaces (ρ V of the file's hull), at the same uniform density as the water, and
    every link's mass lowered `ballast_below_m` below its centre of volume (BG = that, for
    the straight body) — as lead ballast low in the hull trims a real one."""
    m = six_dof_model(config)
    volume = float(m.restoring.slice_volume_m3.sum())
    geom = replace(config.geometry, mass_kg=config.world.rho_kg_m3 * volume)
    rb = replace(config.rigid_body, ballast_below_m=ballast_below_m)
    return replace(config, geometry=geom, rigid_body=rb)


__all__ = [
    "JointTerms",
    "SixDofModel",
    "derivative",
    "floating_depth_m",
    "joint_terms",
    "lift_planar",
    "lowered_inertia",
    "neutral_trim",
    "reference_step",
    "six_dof_model",
    "step",
]
