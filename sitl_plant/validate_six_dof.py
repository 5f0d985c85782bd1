"""Validation of the 6-DOF plant (`dolphin-plant validate --model 6dof`, docs/validation.md).

Rows, each a check that could fail:

* **rest**: the neutrally trimmed vehicle (`six_dof.neutral_trim`: mass = ρ V of its hull,
  every link's mass `BALLAST_M` below its centre of volume) at rest at 0.20 m holds its
  depth: drift < 1 mm/s.
* **pitch period**: the same vehicle released at 3° of pitch oscillates with the period the
  metacentric restoring moment predicts, T = 2π √(I / (m g BG)) — I the pitch inertia of
  the body and its water about the body origin with surge and heave free (1/(M⁻¹)_qq of
  the model's own M(0); the brief's I_yy + added, M_qq, is reported beside it) — ± 5 %.
* **vacuum**: ρ = 0 and g = 0, the gait's pitch joints beating, the yaw joints and the
  flippers swinging: the centre of mass stays put and the 3-D angular momentum about it,
  computed from the bodies' motion (central differences of their poses, their rigid
  inertias) and not from the plant's momentum, stays at zero (tests/plant/test_recoil.py in
  3-D).
* **planar match**: at 0.20 m, trimmed neutral with CG = CB, the pitch joints held and the
  yaw joints swimming: the horizontal track against the planar full model's, within 1 % of
  the distance travelled (and the same with 1 cm of ballast, reported).
* **swimming**: the paper's gait straight, the file's floating vehicle from its floating
  depth and the trimmed one from 0.20 m: the head's heave and pitch oscillation (half the
  peak-to-peak over the last cycles) and the speed against the planar full model's.
* **substep**: halving the integration substep converges.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from sitl_plant.gait import Gait, gait_angles_rad, nominal_pwm_us
from sitl_plant.plant import PlantConfig, max_substep_s, step
from sitl_plant.rigid_body import SIX_DOF
from sitl_plant.six_dof import joint_terms, lift_planar, neutral_trim, six_dof_model
from sitl_plant.six_dof_state import SixDofState
from sitl_plant.world import WorldConfig

#: The trim's ballast: the links' masses 1 cm below their centres of volume (BG = 0.01 m)
#: — a test variant's choice, of the order of the few-mm-to-cm BG of small AUVs and
#: robotic fish; the prediction is made for whatever BG it is
BALLAST_M = 0.01
TRIM_DEPTH_M = 0.20  # the depth-hold target


def _open(config: PlantConfig) -> PlantConfig:
    return replace(config, world=replace(config.world, walls=False))


def _six(config: PlantConfig) -> PlantConfig:
    return config.with_model(SIX_DOF)


def run_6dof(
    config: PlantConfig, state: SixDofState, seconds: float, theta_of_t: Any
) -> list[SixDofState]:
    """Step `state` for `seconds` with the joints commanded to theta_of_t(t) (n,) [rad]."""
    dt = config.control_period_s
    out = [state]
    for k in range(round(seconds / dt)):
        state = step(state, nominal_pwm_us(theta_of_t(k * dt)), dt, config)  # type: ignore[assignment]
        out.append(state)
    return out


def _still(n: int) -> Any:
    zeros = np.zeros(n)
    return lambda _t: zeros


def _start(config: PlantConfig, depth_m: float, pitch_rad: float = 0.0) -> SixDofState:
    return SixDofState.at(
        (0.0, 0.0, depth_m), (0.0, pitch_rad, 0.0), n_joints=config.n_joints,
        n_foils=config.n_foils,
    )  # fmt: skip


def rest_hold(config: PlantConfig, seconds: float = 10.0) -> dict[str, float]:
    """The neutral trim at rest at TRIM_DEPTH_M: depth drift and the largest |ż|."""
    cfg = _six(_open(neutral_trim(config, BALLAST_M)))
    states = run_6dof(cfg, _start(cfg, TRIM_DEPTH_M), seconds, _still(cfg.n_joints))
    z = np.array([s.depth_m for s in states])
    w = np.array([s.vertical_velocity_mps for s in states])
    return {
        "duration_s": seconds,
        "depth_drift_mm_s": 1e3 * abs(z[-1] - z[0]) / seconds,
        "max_vertical_speed_mm_s": 1e3 * float(np.max(np.abs(w))),
        "pitch_change_deg": math.degrees(abs(states[-1].roll_pitch_yaw_rad()[1])),
    }


def pitch_period(config: PlantConfig, seconds: float = 20.0) -> dict[str, float]:
    """Released at 3° of pitch: the measured period (upward crossings of the mean) and the
    metacentric prediction from the model's own M(0)."""
    cfg = _six(_open(neutral_trim(config, BALLAST_M)))
    m = six_dof_model(cfg)
    n = cfg.n_joints
    t0 = joint_terms(np.zeros((1, n)), np.zeros((1, n)), m)
    mass = float(np.sum(m.restoring.mass_kg))
    stiffness = mass * cfg.rigid_body.gravity_mps2 * BALLAST_M  # m g BG [N·m/rad]
    i_free = 1.0 / float(t0.m_inv[0, 4, 4])
    i_qq = float(t0.m[0, 4, 4])
    states = run_6dof(cfg, _start(cfg, TRIM_DEPTH_M, math.radians(3.0)), seconds, _still(n))
    theta = np.array([s.roll_pitch_yaw_rad()[1] for s in states])
    t = np.arange(theta.shape[0]) * cfg.control_period_s
    x = theta - np.mean(theta)
    up = [
        t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
        for i in range(len(x) - 1)
        if x[i] < 0.0 <= x[i + 1]
    ]
    measured = float(np.mean(np.diff(up))) if len(up) >= 2 else math.nan
    predicted = 2.0 * math.pi * math.sqrt(i_free / stiffness)
    return {
        "bg_m": BALLAST_M,
        "inertia_free_kg_m2": i_free,
        "inertia_qq_kg_m2": i_qq,
        "predicted_s": predicted,
        "predicted_qq_s": 2.0 * math.pi * math.sqrt(i_qq / stiffness),
        "measured_s": measured,
        "error": measured / predicted - 1.0,
        "periods": float(len(up) - 1),
    }


def _vacuum_theta(gait: Gait, n: int) -> Any:
    def theta(t: float) -> np.ndarray:
        th = gait.with_offset(20.0 * math.sin(2.0 * math.pi * 0.3 * t))
        out = gait_angles_rad(th, t)
        out[n - 2 :] += math.radians(20.0) * math.sin(2.0 * math.pi * 0.5 * t)  # the flippers
        return out

    return theta


def body_poses(state: SixDofState, config: PlantConfig) -> tuple[np.ndarray, np.ndarray]:
    """Each body's centre of mass (K, 3) and frame (K, 3, 3), in NED."""
    m = six_dof_model(config)
    t = joint_terms(np.array([state.theta_rad]), np.array([state.theta_dot_radps]), m)
    r_n = state.rotation_n_b()
    com = state.position_n + t.cg_b[0] @ r_n.T
    return com, np.einsum("ab,kbc->kac", r_n, t.body_frames[0])


def vacuum_momentum(config: PlantConfig, gait: Gait, seconds: float = 10.0) -> dict[str, float]:
    """In vacuum with g = 0: centre-of-mass drift and the 3-D angular momentum about it."""
    cfg = _six(replace(config, world=replace(WorldConfig.open_water(), rho_kg_m3=0.0)))
    cfg = replace(cfg, rigid_body=replace(cfg.rigid_body, gravity_mps2=0.0))
    m = six_dof_model(cfg)
    states = run_6dof(cfg, _start(cfg, 0.0), seconds, _vacuum_theta(gait, cfg.n_joints))
    dt = cfg.control_period_s
    mass = m.restoring.mass_kg
    total = float(mass.sum())
    poses = [body_poses(s, cfg) for s in states]
    c0 = mass @ poses[0][0] / total
    # each body's rotational inertia about its own centre of mass, in its axes:
    # I_c = I_o + m [c]×² (the parallel-axis theorem backwards)
    i_c = m.rigid[:, 3:, 3:].copy()
    for k in range(len(mass)):
        c = m.restoring.cg_local[k]
        cx = np.array(((0.0, -c[2], c[1]), (c[2], 0.0, -c[0]), (-c[1], c[0], 0.0)))
        i_c[k] += mass[k] * (cx @ cx)
    drift = h_max = h_scale = 0.0
    for k in range(1, len(states) - 1):
        com, rot = poses[k]
        drift = max(drift, float(np.linalg.norm(mass @ com / total - c0)))
        v = (poses[k + 1][0] - poses[k - 1][0]) / (2.0 * dt)
        r_dot = (poses[k + 1][1] - poses[k - 1][1]) / (2.0 * dt)
        orbit = mass[:, None] * np.cross(com - c0, v)
        spin = np.array([rot[j] @ i_c[j] @ _vee(rot[j].T @ r_dot[j]) for j in range(len(mass))])
        h = orbit.sum(axis=0) + spin.sum(axis=0)
        h_max = max(h_max, float(np.linalg.norm(h)))
        h_scale = max(
            h_scale, float(np.sum(np.linalg.norm(orbit, axis=1) + np.linalg.norm(spin, axis=1)))
        )
    rpy = np.degrees(np.array([s.roll_pitch_yaw_rad() for s in states]))
    return {
        "duration_s": seconds,
        "com_drift_m": drift,
        "angular_momentum_max_kg_m2_s": h_max,
        "angular_momentum_scale_kg_m2_s": h_scale,
        "head_pitch_range_deg": float(np.ptp(rpy[:, 1])),
        "head_yaw_range_deg": float(np.ptp(np.unwrap(np.radians(rpy[:, 2])) * 180 / math.pi)),
        "head_roll_range_deg": float(np.ptp(rpy[:, 0])),
    }


def _vee(w_hat: np.ndarray) -> np.ndarray:
    return np.array((w_hat[2, 1], w_hat[0, 2], w_hat[1, 0]))


def _yaw_gait(config: PlantConfig, gait: Gait) -> Any:
    """The steering (yaw) joints beating as the gait's joints do, the pitch joints held."""
    yaw = replace(
        gait,
        gait_joints=gait.steering_joints,
        amplitude_deg=(20.0, 30.0, 40.0)[: len(gait.steering_joints)],
        yaw_offset_deg=0.0,
    )
    return lambda t: gait_angles_rad(yaw, t)


def planar_match(
    config: PlantConfig, gait: Gait, seconds: float = 10.0, ballast_m: float = 0.0
) -> dict[str, float]:
    """The yaw joints swimming at TRIM_DEPTH_M, the pitch joints held: 6-DOF against planar."""
    trimmed = _open(neutral_trim(config, ballast_m))
    theta = _yaw_gait(trimmed, gait)
    six = run_6dof(_six(trimmed), _start(trimmed, TRIM_DEPTH_M), seconds, theta)
    planar_cfg = trimmed.with_model("full")
    dt = planar_cfg.control_period_s
    state = planar_cfg.initial_state(x_m=0.0, y_m=0.0)
    planar = [state]
    for k in range(round(seconds / dt)):
        state = step(state, nominal_pwm_us(theta(k * dt)), dt, planar_cfg)
        planar.append(state)
    a = np.array([s.position_n[:2] for s in six])
    b = np.array([s.eta[:2] for s in planar])
    distance = float(np.sum(np.hypot(*np.diff(b, axis=0).T)))
    psi_a = np.unwrap([s.eta[2] for s in six])
    psi_b = np.unwrap([s.eta[2] for s in planar])
    return {
        "ballast_m": ballast_m,
        "distance_m": distance,
        "max_position_error_m": float(np.max(np.hypot(*(a - b).T))),
        "relative_error": float(np.max(np.hypot(*(a - b).T))) / distance,
        "max_heading_error_deg": math.degrees(float(np.max(np.abs(psi_a - psi_b)))),
        "depth_change_mm": 1e3 * float(np.ptp([s.depth_m for s in six])),
        "roll_range_deg": float(np.ptp(np.degrees([s.roll_pitch_yaw_rad()[0] for s in six]))),
    }


def swimming(
    config: PlantConfig, gait: Gait, trimmed: bool, seconds: float = 20.0
) -> dict[str, float]:
    """The paper's gait straight: head heave and pitch amplitude, speed vs the planar one."""
    cfg = _open(neutral_trim(config, BALLAST_M) if trimmed else config)
    six_cfg = _six(cfg)
    start = (
        _start(cfg, TRIM_DEPTH_M) if trimmed else lift_planar(cfg.initial_state(0.0, 0.0), six_cfg)
    )
    theta = lambda t: gait_angles_rad(gait, t)  # noqa: E731
    six = run_6dof(six_cfg, start, seconds, theta)  # type: ignore[arg-type]
    planar_cfg = cfg.with_model("full")
    dt = cfg.control_period_s
    state = planar_cfg.initial_state(x_m=0.0, y_m=0.0)
    xs = [state.eta[:2].copy()]
    for k in range(round(seconds / dt)):
        state = step(state, nominal_pwm_us(theta(k * dt)), dt, planar_cfg)
        xs.append(state.eta[:2].copy())
    window = round(3.0 / gait.frequency_hz / dt)  # the last three cycles
    tail = six[-window:]
    z = np.array([s.depth_m for s in tail])
    pitch = np.degrees([s.roll_pitch_yaw_rad()[1] for s in tail])
    last5 = round(5.0 / dt)
    p = np.array([s.position_n for s in six])
    speed = float(np.hypot(*(p[-1, :2] - p[-1 - last5, :2]))) / 5.0
    planar = np.array(xs)
    planar_speed = float(np.hypot(*(planar[-1] - planar[-1 - last5]))) / 5.0
    return {
        "trimmed": float(trimmed),
        "start_depth_m": float(p[0, 2]),
        "mean_depth_m": float(np.mean(z)),
        "heave_amplitude_mm": 0.5e3 * float(np.ptp(z)),
        "pitch_amplitude_deg": 0.5 * float(np.ptp(pitch)),
        "mean_pitch_deg": float(np.mean(pitch)),
        "roll_range_deg": float(np.ptp(np.degrees([s.roll_pitch_yaw_rad()[0] for s in six]))),
        "speed_mps": speed,
        "planar_speed_mps": planar_speed,
        "speed_ratio": speed / planar_speed,
    }


def substep_convergence(config: PlantConfig, gait: Gait, seconds: float = 10.0) -> dict[str, float]:
    """The trimmed vehicle swimming: largest 3-D position change when the substep halves."""

    def track(h_s: float) -> np.ndarray:
        cfg = replace(_six(_open(neutral_trim(config, BALLAST_M))), max_substep_s=h_s)
        states = run_6dof(
            cfg, _start(cfg, TRIM_DEPTH_M), seconds, lambda t: gait_angles_rad(gait, t)
        )
        return np.array([s.position_n for s in states])

    h = max_substep_s(config)
    coarse, fine, finer = track(h), track(h / 2), track(h / 4)
    return {
        "substep_s": h,
        "halving_change_m": float(np.max(np.linalg.norm(coarse - fine, axis=1))),
        "second_halving_change_m": float(np.max(np.linalg.norm(fine - finer, axis=1))),
        "distance_m": float(np.linalg.norm(coarse[-1] - coarse[0])),
    }


def validate_six_dof(config: PlantConfig, gait: Gait) -> dict[str, Any]:
    """Every row above for `config`'s vehicle."""
    return {
        "model": SIX_DOF,
        "rest": rest_hold(config),
        "pitch_period": pitch_period(config),
        "vacuum": vacuum_momentum(config, gait),
        "planar_match": planar_match(config, gait),
        "planar_match_ballast": planar_match(config, gait, ballast_m=BALLAST_M),
        "swimming_floating": swimming(config, gait, trimmed=False),
        "swimming_trimmed": swimming(config, gait, trimmed=True),
        "substep": substep_convergence(config, gait),
    }


def format_six_dof(report: dict[str, Any]) -> str:
    """The rows as `dolphin-plant validate --model 6dof` prints them, each with its target."""
    r, p, v = report["rest"], report["pitch_period"], report["vacuum"]
    pm, pb = report["planar_match"], report["planar_match_ballast"]
    sub = report["substep"]
    lines = [
        "6-DOF plant validation (docs/validation.md)",
        f"rest, neutral trim at {TRIM_DEPTH_M:.2f} m, {r['duration_s']:.0f} s: depth drift "
        f"{r['depth_drift_mm_s']:.1e} mm/s, max |w| {r['max_vertical_speed_mm_s']:.1e} mm/s "
        f"(target < 1 mm/s) {'PASS' if r['depth_drift_mm_s'] < 1.0 else 'FAIL'}",
        f"pitch period, BG {p['bg_m'] * 1e3:.0f} mm: measured {p['measured_s']:.3f} s over "
        f"{p['periods']:.0f} periods, metacentric {p['predicted_s']:.3f} s (I = "
        f"{p['inertia_free_kg_m2']:.4f} kg m2, surge and heave free; with I_yy + added = "
        f"{p['inertia_qq_kg_m2']:.4f}: {p['predicted_qq_s']:.3f} s), "
        f"error {100 * p['error']:+.2f} % "
        f"(target ± 5 %) {'PASS' if abs(p['error']) < 0.05 else 'FAIL'}",
        f"vacuum, g = 0, {v['duration_s']:.0f} s of gait + swinging yaw and flippers: CoM drift "
        f"{v['com_drift_m'] * 1e3:.4f} mm, |H| max {v['angular_momentum_max_kg_m2_s']:.2e} of "
        f"{v['angular_momentum_scale_kg_m2_s']:.3f} kg m2/s (target < 1 mm, < 0.1 %); head "
        f"ranges roll {v['head_roll_range_deg']:.1f}, pitch {v['head_pitch_range_deg']:.1f}, "
        f"yaw {v['head_yaw_range_deg']:.1f} deg",
    ]
    for row in (pm, pb):
        lines.append(
            f"planar match, pitch joints held, BG {row['ballast_m'] * 1e3:.0f} mm: "
            f"{row['distance_m']:.3f} m travelled, max horizontal error "
            f"{row['max_position_error_m'] * 1e3:.4f} mm = {100 * row['relative_error']:.4f} % "
            f"(target < 1 %), heading {row['max_heading_error_deg']:.4f} deg, depth range "
            f"{row['depth_change_mm']:.2f} mm, roll range {row['roll_range_deg']:.2f} deg"
        )
    for key in ("swimming_floating", "swimming_trimmed"):
        s = report[key]
        what = "trimmed neutral" if s["trimmed"] else "the file's vehicle, floating"
        lines.append(
            f"swimming ({what}, from {s['start_depth_m']:.3f} m): head heave ± "
            f"{s['heave_amplitude_mm']:.1f} mm, pitch ± {s['pitch_amplitude_deg']:.1f} deg "
            f"(mean {s['mean_pitch_deg']:+.1f}), roll range {s['roll_range_deg']:.1f} deg, mean "
            f"depth {s['mean_depth_m']:.3f} m; speed "
            f"{s['speed_mps']:.3f} m/s vs planar {s['planar_speed_mps']:.3f} m/s "
            f"({100 * s['speed_ratio']:.0f} %)"
        )
    lines.append(
        f"substep {sub['substep_s'] * 1e3:.1f} ms halved: {sub['halving_change_m'] * 1e3:.3f} mm, "
        f"again: {sub['second_halving_change_m'] * 1e3:.3f} mm over {sub['distance_m']:.2f} m"
    )
    return "\n".join(lines)
