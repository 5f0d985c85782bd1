"""`dolphin-plant validate`: the plant measured against the swimming literature.

What a reviewer of a bio-robotics paper asks of a swimmer model (FIELD-NOTES, "Swimming
physics"), measured open loop with the vehicle's own gait (its file's; the dolphin's is the
paper's) in open water:

* frequency sweep (the dolphin: 0.4–2.0 Hz at the paper's amplitudes; any vehicle: its
  file's `validation_frequencies_hz`, and every frequency a reference names): steady speed,
  stride length U/(fL), Strouhal number St = f·A/U (A: the tail tip's peak-to-peak
  excursion in the plane it beats in — the dolphin's heave, a fish's or an eel's sideways
  sway across its mean course — measured from the servos' actual motion), the power
  delivered to the water P = −Σ F·v (mean over whole
  beats; the reactive forces' mean work is zero at a periodic state), the Froude efficiency
  η = D(U)·U/P with D(U) the drag of the straight body towed at U (the towed-drag estimate
  of thrust, Schultz & Webb 2002), the fluke's reduced frequency k = πfc/U and its largest
  angle of attack; a least-squares line of speed on frequency over `fit_range_hz`;
* turning: steady turning diameter at half the largest steering offset (the dolphin: the
  paper's 30°) and at the largest (60°), for the full and the paper model; zig-zag
  overshoots;
* momentum in vacuum (ρ = 0) with the gait and moving yaw offsets: the centre of mass must
  stay put and the chain's angular momentum, computed independently from the bodies' motion
  (finite differences of their positions and orientations), must stay zero;
* step-size convergence: a 20 s straight-then-turning run with the substep halved.

The targets are of two kinds: the general checks every model must pass (speed linear in
frequency, Strouhal number falling with frequency, momentum in vacuum, step-size
convergence) and the vehicle's own references — the published measurements of the real
robot, or the literature's bands, each with its citation, from its file. Where the model
lands outside one, the report says so — no coefficient is tuned to reach it. The report as
tables and plots is sitl_plant/validate_report.py.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

import vehicles
from sitl_plant.diagnostics import step_diagnostics
from sitl_plant.forces import link_forces, n_foils, settled_foil_states
from sitl_plant.gait import Gait, gait_pwm_us
from sitl_plant.geometry import Axis
from sitl_plant.inertia import centre_of_mass_b
from sitl_plant.kinematics import link_kinematics, link_velocity_l
from sitl_plant.maneuver import ManeuverSettings, open_water, run_turning_circle, run_zigzag
from sitl_plant.plant import PlantConfig, max_substep_s, plant_model, step
from sitl_plant.rigid_body import PLANAR_MODELS
from sitl_plant.state import PlantState
from sitl_plant.world import WorldConfig


@dataclass(frozen=True)
class ValidationSettings:
    """What `validate` runs. Defaults: the dolphin's report of docs/validation.md;
    `for_vehicle` gives any vehicle's, from its file."""

    frequencies_hz: tuple[float, ...] = (0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.5, 1.6, 1.8, 2.0)
    fit_range_hz: tuple[float, float] = (0.4, 1.6)  # the linearity range
    settle_s: float = 40.0  # from rest to steady swimming (> 4 surge time constants) [s]
    window_beats: int = 10  # speed and means over this many whole beats [-]
    paper_offset_deg: float = 30.0  # the paper's yaw offset (§III-C): half the largest
    full_offset_deg: float = 60.0  # the parameter table's largest (MAP_X1/3/4 ≤ 60°)
    max_turns: int = 40  # turning circles: at most this many revolutions
    vacuum_s: float = 10.0  # momentum test length [s]
    convergence_s: float = 20.0  # dt test length: half straight, half turning [s]
    # turning and zig-zag for each: a model, or a model with Coriolis switched ("+coriolis",
    # "-coriolis") to see one assumption at a time
    models: tuple[str, ...] = (*PLANAR_MODELS, "paper+coriolis")
    gait: Gait = field(default_factory=Gait)  # the vehicle's open-loop gait
    # the published measurements the model is checked against (its vehicle file's)
    references: tuple[vehicles.Reference, ...] = field(
        default_factory=lambda: vehicles.default().references
    )
    vehicle: str = vehicles.DEFAULT

    @classmethod
    def for_vehicle(cls, v: vehicles.Vehicle, **changes: Any) -> ValidationSettings:
        """The report of vehicle ``v``: its sweep, its gait, its steering's range, its
        references (every frequency a reference names is swept too)."""
        sweep = set(v.gait.validation_frequencies_hz)
        sweep |= {r.frequency_hz for r in v.references if r.frequency_hz is not None}
        full = v.control.steering_offset_max_deg
        settings = cls(
            frequencies_hz=tuple(sorted(sweep)),
            fit_range_hz=v.gait.validation_fit_range_hz,
            paper_offset_deg=0.5 * full,
            full_offset_deg=full,
            gait=Gait.of(v),
            references=v.references,
            vehicle=v.key,
        )
        return replace(settings, **changes)


@dataclass(frozen=True)
class Targets:
    """The general checks' bands (issue 12; FIELD-NOTES, "Swimming physics"); the vehicle's
    own come from its references."""

    speed_linear_r2_min: float = 0.98  # speed linear in frequency over fit_range_hz
    com_drift_vacuum_m_max: float = 1e-3  # in 10 s of gait in vacuum
    dt_halving_change_m_max: float = 1e-3  # a 20 s run, substep halved


TARGETS = Targets()


@dataclass
class SweepRow:
    """One frequency of the sweep (units in the names)."""

    frequency_hz: float
    speed_mps: float
    speed_L_s: float
    stride_L: float
    strouhal: float
    tail_amplitude_m: float  # peak-to-peak excursion of the tail tip in its beat plane [m]
    power_w: float  # mean power delivered to the water [W]
    towed_drag_n: float  # drag of the straight body towed at the same speed [N]
    froude_efficiency: float
    reduced_frequency: float  # k = π f c / U of the tail foil (NaN without one)
    fluke_alpha_max_deg: float  # largest |α| at the tail foil's quarter chord [deg]
    fluke_attached_min: float  # least attached-flow fraction x₄ over a beat [-]


def towed_drag_n(config: PlantConfig, speed_mps: float) -> float:
    """Drag [N] of the straight, still body towed at `speed_mps` (open water, settled foils)."""
    m = plant_model(open_water(config))
    n = config.n_joints
    kin = link_kinematics(np.zeros((1, n)), np.zeros((1, n)), m.km)
    nu_r = np.array((speed_mps, 0.0, 0.0))
    v_l = link_velocity_l(kin, 0, nu_r)
    foils = settled_foil_states(v_l, np.zeros(n_foils(m.hm)), m.hm)
    return -float(link_forces(kin, 0, nu_r, foils, m.hm)[0][0])


def heaves(config: PlantConfig) -> bool:
    """Does the tail beat up and down (its last body joint pitches: a dolphin) rather than
    side to side (a fish, an eel)?"""
    return config.geometry.body_joint_axes[-1] == Axis.PITCH


def sweep_one(config: PlantConfig, frequency_hz: float, s: ValidationSettings) -> SweepRow:
    """Swim straight from rest at `frequency_hz`; measure over the last whole beats."""
    cfg = open_water(config)
    dt = cfg.control_period_s
    gait = replace(s.gait, frequency_hz=frequency_hz, yaw_offset_deg=0.0)
    period = 1.0 / frequency_hz
    n_window = round(s.window_beats * period / dt)
    n_total = max(round(s.settle_s / dt), 0) + n_window
    state = cfg.initial_state(x_m=0.0, y_m=0.0)
    x0 = y0 = 0.0
    power = []
    tip = []  # the tail tip: its heave in {b}, or its position in NED
    alpha = []
    attached = []
    heave = heaves(cfg)
    for k in range(n_total):
        if k == n_total - n_window:
            x0, y0 = float(state.eta[0]), float(state.eta[1])
        state = step(state, gait_pwm_us(gait, k * dt), dt, cfg)
        if k >= n_total - n_window:
            d = step_diagnostics(state, cfg)
            power.append(d.power_to_water_w)
            if heave:
                tip.append(float(d.tail_tip_b[2]))
            else:  # the tip in NED: its sway across the mean course, not the head's yaw
                c, sn = math.cos(float(state.eta[2])), math.sin(float(state.eta[2]))
                bx, by = float(d.tail_tip_b[0]), float(d.tail_tip_b[1])
                tip.append(float(state.eta[1]) + sn * bx + c * by)
                tip.append(float(state.eta[0]) + c * bx - sn * by)
            alpha.append(abs(d.fluke_alpha_rad))
            attached.append(d.fluke_attached)
    dx, dy = float(state.eta[0]) - x0, float(state.eta[1]) - y0
    speed = math.hypot(dx, dy) / (n_window * dt)
    if heave:
        amplitude = float(np.ptp(tip))
    else:  # across the course made good over the window, the linear drift removed
        east, north = np.array(tip[0::2]), np.array(tip[1::2])
        across = -math.sin(math.atan2(dy, dx)) * north + math.cos(math.atan2(dy, dx)) * east
        t = np.arange(across.size, dtype=float)
        across = across - np.polyval(np.polyfit(t, across, 1), t)
        amplitude = float(np.ptp(across))
    length = cfg.geometry.length_m
    p_mean = float(np.mean(power))
    drag = towed_drag_n(cfg, speed)
    tail = cfg.geometry.tail_foil
    chord = tail.chord_m if tail is not None else math.nan
    return SweepRow(
        frequency_hz=frequency_hz,
        speed_mps=speed,
        speed_L_s=speed / length,
        stride_L=speed / (frequency_hz * length),
        strouhal=frequency_hz * amplitude / speed,
        tail_amplitude_m=amplitude,
        power_w=p_mean,
        towed_drag_n=drag,
        froude_efficiency=drag * speed / p_mean,
        reduced_frequency=math.pi * frequency_hz * chord / speed,
        fluke_alpha_max_deg=math.degrees(max(alpha)) if tail is not None else math.nan,
        fluke_attached_min=min(attached) if tail is not None else math.nan,
    )


def linear_fit(x: Sequence[float], y: Sequence[float]) -> dict[str, float]:
    """Least-squares y = slope·x + intercept, with R²."""
    xa, ya = np.asarray(x, float), np.asarray(y, float)
    slope, intercept = np.polyfit(xa, ya, 1)
    resid = ya - (slope * xa + intercept)
    r2 = 1.0 - float(np.sum(resid**2)) / float(np.sum((ya - ya.mean()) ** 2))
    return {"slope": float(slope), "intercept": float(intercept), "r2": r2}


def turning_one(config: PlantConfig, offset_deg: float, s: ValidationSettings) -> dict[str, Any]:
    """Steady turning circle at a yaw offset of the steering joints (J1, J3, J4)."""
    r = run_turning_circle(
        ManeuverSettings(gait=s.gait, yaw_offset_deg=offset_deg, max_turns=s.max_turns), config
    )
    length = config.geometry.length_m
    d = r.turning_diameter_m
    return {
        "model": model_label(config),
        "yaw_offset_deg": offset_deg,
        "diameter_m": d,
        "diameter_L": None if d is None else d / length,
        "steady": r.turn_steady,
        "revolutions": len(r.diameters_per_turn_m or []),
        "yaw_rate_deg_s": r.steady_yaw_rate_deg_s,
        "turn_speed_mps": r.steady_turn_speed_mps,
        "approach_speed_mps": r.speed_mps,
        "advance_m": r.advance_m,
        "transfer_m": r.transfer_m,
        "tactical_diameter_m": r.tactical_diameter_m,
    }


def zigzag_one(config: PlantConfig, offset_deg: float, gait: Gait | None = None) -> dict[str, Any]:
    """Zig-zag 20°/offset overshoot angles."""
    settings = ManeuverSettings(yaw_offset_deg=offset_deg)
    if gait is not None:
        settings = replace(settings, gait=gait)
    r = run_zigzag(settings, config)
    return {
        "model": model_label(config),
        "yaw_offset_deg": offset_deg,
        "overshoot_deg": r.overshoot_deg,
    }


def _body_poses(state: PlantState, config: PlantConfig) -> tuple[np.ndarray, np.ndarray]:
    """Each body's centre of mass (1 + n, 2) and orientation (1 + n, 3, 3), in NED."""
    m = plant_model(config)
    kin = link_kinematics(np.array([state.theta_rad]), np.array([state.theta_dot_radps]), m.km)
    pts = np.asarray(m.chain.frame_point)
    r_b = kin.r_b[0, pts]
    com_b = kin.p_b[0, pts] + m.chain.com_x_m[:, None] * r_b[:, :, 0]
    c, s = math.cos(float(state.eta[2])), math.sin(float(state.eta[2]))
    r_n = np.array(((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)))
    com_n = (r_n @ com_b.T).T[:, :2] + state.eta[:2]
    return com_n, r_n @ r_b


def vacuum_momentum(config: PlantConfig, s: ValidationSettings) -> dict[str, float]:
    """In vacuum with the gait running and the yaw offsets swinging: CoM drift and h_z.

    The angular momentum about the initial centre of mass is computed from the bodies'
    motion alone — central differences of their centres of mass and orientations, with
    their rigid inertias — not from the plant's own momentum state.
    """
    cfg = replace(config, world=replace(WorldConfig.open_water(), rho_kg_m3=0.0))
    m = plant_model(cfg)
    assert m.rb.articulated, "the momentum test needs the articulated (full) model"
    chain = m.chain
    dt = cfg.control_period_s
    state = cfg.initial_state(x_m=0.0, y_m=0.0)
    states = [state]
    for k in range(round(s.vacuum_s / dt)):
        t = k * dt
        gait = s.gait.with_offset(20.0 * math.sin(2.0 * math.pi * 0.3 * t))
        state = step(state, gait_pwm_us(gait, t), dt, cfg)
        states.append(state)
    kin0 = link_kinematics(
        np.array([states[0].theta_rad]), np.array([states[0].theta_dot_radps]), m.km
    )
    c0 = centre_of_mass_b(kin0, chain)[0, :2] + states[0].eta[:2]
    drift = 0.0
    poses = [_body_poses(st, cfg) for st in states]
    mass = chain.mass_kg
    # rotational inertia of each body about its own centre of mass, in its axes
    i_c = chain.rigid[:, 3:, 3:].copy()
    for k in range(len(mass)):
        x = chain.com_x_m[k]
        i_c[k, 1, 1] -= mass[k] * x * x
        i_c[k, 2, 2] -= mass[k] * x * x
    h_max = 0.0
    h_scale = 0.0
    for k in range(1, len(states) - 1):
        com, rot = poses[k]
        com_total = np.einsum("k,ka->a", mass, com) / mass.sum()
        drift = max(drift, float(np.hypot(*(com_total - c0))))
        v = (poses[k + 1][0] - poses[k - 1][0]) / (2.0 * dt)
        r_dot = (poses[k + 1][1] - poses[k - 1][1]) / (2.0 * dt)
        rel = com - c0
        h_orbit = mass * (rel[:, 0] * v[:, 1] - rel[:, 1] * v[:, 0])
        h_spin = np.array(
            [(rot[j] @ i_c[j] @ _vee(rot[j].T @ r_dot[j]))[2] for j in range(len(mass))]
        )
        h_max = max(h_max, abs(float(np.sum(h_orbit) + np.sum(h_spin))))
        h_scale = max(h_scale, float(np.sum(np.abs(h_orbit) + np.abs(h_spin))))
    return {
        "duration_s": s.vacuum_s,
        "com_drift_m": drift,
        "angular_momentum_max_kg_m2_s": h_max,
        "angular_momentum_scale_kg_m2_s": h_scale,  # Σ |each body's share|, for comparison
        "head_yaw_range_deg": math.degrees(float(np.ptp([st.eta[2] for st in states]))),
    }


def _vee(w_hat: np.ndarray) -> np.ndarray:
    return np.array((w_hat[2, 1], w_hat[0, 2], w_hat[1, 0]))


def dt_convergence(config: PlantConfig, s: ValidationSettings) -> dict[str, float]:
    """Largest position difference of a 20 s run when the substep is halved [m]."""

    def track(substep_s: float) -> np.ndarray:
        cfg = replace(open_water(config), max_substep_s=substep_s)
        dt = cfg.control_period_s
        n = round(s.convergence_s / dt)
        state = cfg.initial_state(x_m=0.0, y_m=0.0)
        xy = []
        for k in range(n):
            gait = s.gait.with_offset(0.0 if k < n // 2 else s.paper_offset_deg)
            state = step(state, gait_pwm_us(gait, k * dt), dt, cfg)
            xy.append(state.eta[:2].copy())
        return np.array(xy)

    h = max_substep_s(config)
    coarse, fine, finer = track(h), track(h / 2), track(h / 4)
    return {
        "substep_s": h,
        "halving_change_m": float(np.max(np.hypot(*(coarse - fine).T))),
        "second_halving_change_m": float(np.max(np.hypot(*(fine - finer).T))),
        "distance_m": float(np.hypot(*coarse[-1])),
    }


def _row_at(rows: list[dict[str, Any]], frequency_hz: float) -> dict[str, Any]:
    return min(rows, key=lambda r: abs(r["frequency_hz"] - frequency_hz))


def reference_target(ref: vehicles.Reference, report: dict[str, Any]) -> dict[str, Any]:
    """One of the vehicle's references as a target row: what the model gives, the band the
    reference allows (its range, or its value ± tolerance_pct, 30 % by default), met or not."""
    rows = report["frequency_sweep"]["rows"]
    length = report["length_m"]
    at = f" at {ref.frequency_hz:g} Hz" if ref.frequency_hz is not None else ""
    if ref.range is not None:
        lo, hi = ref.range
    else:
        tol = (30.0 if ref.tolerance_pct is None else ref.tolerance_pct) / 100.0
        value = float(ref.value or 0.0)
        lo, hi = value * (1.0 - tol), value * (1.0 + tol)
    band = f"{lo:.3g}–{hi:.3g} {ref.unit}"
    model: Any
    if ref.quantity in ("speed", "stride", "strouhal"):
        key = {
            "speed": "speed_L_s" if ref.unit == "L/s" else "speed_mps",
            "stride": "stride_L",
            "strouhal": "strouhal",
        }[ref.quantity]
        if ref.frequency_hz is None:  # at every frequency of the sweep
            values = [r[key] for r in rows]
            model = [min(values), max(values)]
            met = all(lo <= x <= hi for x in values)
            at = " at every frequency"
        else:
            model = _row_at(rows, ref.frequency_hz)[key]
            met = lo <= model <= hi
    elif ref.quantity == "turning_diameter":
        full = [
            t
            for t in report["turning"]
            if t["model"] == "full" and t["yaw_offset_deg"] == report["settings"]["full_offset_deg"]
        ]
        d = full[0]["diameter_m"] if full else None
        model = None if d is None else (d / length if ref.unit == "L" else d)
        met = model is not None and lo <= model <= hi
        at = " at the full steering offset, full model"
    else:  # cost_of_transport: the plant reports power to the water, not electrical power
        model, met = None, False
    return {
        "target": f"{ref.quantity}{at} [{ref.unit}] (reference)",
        "value": model,
        "band": band,
        "met": bool(met),
        "quantity": ref.quantity,
        "unit": ref.unit,
        "low": lo,
        "high": hi,
        "frequency_hz": ref.frequency_hz,
        "reference": ref.describe(),
        "citation": ref.citation,
        "note": ref.note,
    }


def _targets(
    report: dict[str, Any], references: Sequence[vehicles.Reference]
) -> list[dict[str, Any]]:
    rows = report["frequency_sweep"]["rows"]
    fit = report["frequency_sweep"]["fit"]
    sts = [r["strouhal"] for r in rows]
    out = [
        {
            "target": "speed linear in frequency, R² over the fit range",
            "value": fit["r2"],
            "band": f"≥ {TARGETS.speed_linear_r2_min}",
            "met": fit["r2"] >= TARGETS.speed_linear_r2_min,
        },
        *(
            reference_target(ref, report)
            for ref in references
            if ref.quantity != "cost_of_transport"
        ),
        {
            "target": "Strouhal number falls with frequency",
            "value": [sts[0], sts[-1]],
            "band": "first > last",
            "met": sts[0] > sts[-1],
        },
    ]
    if "momentum" in report:
        out.append(
            {
                "target": "centre of mass drift in vacuum [m]",
                "value": report["momentum"]["com_drift_m"],
                "band": f"< {TARGETS.com_drift_vacuum_m_max}",
                "met": report["momentum"]["com_drift_m"] < TARGETS.com_drift_vacuum_m_max,
            }
        )
    out.append(
        {
            "target": "halving the substep changes a 20 s run by [m]",
            "value": report["dt_convergence"]["halving_change_m"],
            "band": f"< {TARGETS.dt_halving_change_m_max}",
            "met": report["dt_convergence"]["halving_change_m"] < TARGETS.dt_halving_change_m_max,
        }
    )
    return out


def model_variant(config: PlantConfig, name: str) -> PlantConfig:
    """`config` with the model "full" | "paper", optionally "+coriolis" or "-coriolis"."""
    base, sign, switch = name.partition("+") if "+" in name else name.partition("-")
    if sign and switch != "coriolis":
        raise ValueError(f"unknown model variant {name!r}")
    cfg = config.with_model(base)
    if sign:
        cfg = replace(cfg, rigid_body=replace(cfg.rigid_body, coriolis=sign == "+"))
    return cfg


def model_label(config: PlantConfig) -> str:
    """ "full", "paper", or the model with its Coriolis switch when it differs from the model's."""
    rb = config.rigid_body
    if rb.coriolis is None or rb.coriolis == rb.articulated:
        return config.model
    return f"{config.model}{'+' if rb.coriolis else '-'}coriolis"


def _call(job: tuple[Callable[..., Any], tuple[Any, ...]]) -> Any:
    fn, args = job
    return fn(*args)


def validate(
    config: PlantConfig,
    settings: ValidationSettings | None = None,
    workers: int = 2,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run the whole report for `config`'s model (turning and zig-zag for every model)."""
    s = settings if settings is not None else ValidationSettings()
    say = progress if progress is not None else (lambda _msg: None)
    jobs: list[tuple[str, tuple[Callable[..., Any], tuple[Any, ...]]]] = []
    for f in s.frequencies_hz:
        jobs.append((f"sweep {f:.1f} Hz", (sweep_one, (config, f, s))))
    for model in s.models:
        mc = model_variant(config, model)
        for off in (s.paper_offset_deg, s.full_offset_deg):
            jobs.append((f"turning {model} {off:.0f}°", (turning_one, (mc, off, s))))
        jobs.append((f"zig-zag {model}", (zigzag_one, (mc, s.paper_offset_deg, s.gait))))
    jobs.append(("step-size convergence", (dt_convergence, (config, s))))
    if config.rigid_body.articulated:
        jobs.append(("momentum in vacuum", (vacuum_momentum, (config, s))))
    results: list[Any] = []
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for i, result in enumerate(pool.map(_call, [j for _, j in jobs])):
                say(f"[{i + 1}/{len(jobs)}] {jobs[i][0]}")
                results.append(result)
    else:
        for i, (name, job) in enumerate(jobs):
            say(f"[{i + 1}/{len(jobs)}] {name}")
            results.append(_call(job))
    named = dict(zip([n for n, _ in jobs], results, strict=True))
    rows = [asdict(r) for r in results[: len(s.frequencies_hz)]]
    lo, hi = s.fit_range_hz
    in_range = [r for r in rows if lo - 1e-9 <= r["frequency_hz"] <= hi + 1e-9]
    report: dict[str, Any] = {
        "vehicle": s.vehicle,
        "model": model_label(config),
        "length_m": config.geometry.length_m,
        "settings": {k: v for k, v in asdict(s).items() if k not in ("gait", "references")},
        "frequency_sweep": {
            "rows": rows,
            "fit": {
                **linear_fit(
                    [r["frequency_hz"] for r in in_range], [r["speed_mps"] for r in in_range]
                ),
                "range_hz": [lo, hi],
            },
        },
        "turning": [v for k, v in named.items() if k.startswith("turning")],
        "zigzag": [v for k, v in named.items() if k.startswith("zig-zag")],
        "dt_convergence": named["step-size convergence"],
    }
    if "momentum in vacuum" in named:
        report["momentum"] = named["momentum in vacuum"]
    report["targets"] = _targets(report, s.references)
    return report


__all__ = [
    "TARGETS",
    "SweepRow",
    "ValidationSettings",
    "dt_convergence",
    "linear_fit",
    "sweep_one",
    "towed_drag_n",
    "turning_one",
    "vacuum_momentum",
    "validate",
    "zigzag_one",
]
