"""The plant: the stages wired into one pure step function, and a convenience wrapper.

    step(state, pwm_us, dt_s, config) -> state

servos (PWM → θ, θ̇) → link kinematics → momentum of the chain (M(θ), b(θ, θ̇)) and link
forces (τ, eq. 6) → rigid body (eq. 1–5 in momentum form) → world (walls), all stepped by
the ONE RK4 integrator. The body's integrated state is [η, P, foil states]: the generalised
momentum P rather than ν, because P is what the equations conserve (rigid_body.py); ν is
recovered from it, ν_r = M⁻¹(P − b). The PWM is held over the control period (zero-order
hold). Sensors sit outside `step`: `SensorModel.sample(truth)` turns the new truth into a
frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from sitl_plant.foils import fold_angle
from sitl_plant.forces import (
    HydroConfig,
    HydroModel,
    build_hydro_model,
    foil_pitch_rates,
    hull_friction_coefficient,
    link_forces,
    link_forces_l,
)
from sitl_plant.geometry import N_JOINTS, Geometry
from sitl_plant.inertia import chain_momentum_terms
from sitl_plant.integrator import rk4_stages, rk4_step_staged
from sitl_plant.kinematics import (
    N_SEGMENTS,
    KinematicModel,
    LinkKinematics,
    build_kinematic_model,
    hull_points_b,
    link_kinematics,
)
from sitl_plant.rigid_body import (
    RigidBodyConfig,
    RigidBodyModel,
    build_rigid_body_model,
    eta_dot,
    momentum_dot,
)
from sitl_plant.sensors import SensorConfig, SensorModel, SensorSample
from sitl_plant.servos import ServoCommand, ServoConfig, pwm_to_command, servo_acceleration
from sitl_plant.state import PlantState, TruthState, wrap_pi
from sitl_plant.world import WorldConfig, current_b, enforce_walls, may_touch


@dataclass(frozen=True)
class PlantConfig:
    """Every constant of the plant, grouped by stage. Defaults = docs/plant.md table."""

    geometry: Geometry = field(default_factory=Geometry)
    servo: ServoConfig = field(default_factory=ServoConfig)
    hydro: HydroConfig = field(default_factory=HydroConfig)
    rigid_body: RigidBodyConfig = field(default_factory=RigidBodyConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    # Largest integration substep [s]: 3 RK4 substeps of 6.67 ms per 20 ms period; chosen by
    # tests/plant/test_convergence.py: halving it changes a 20 s straight-then-turning run by
    # 0.20 mm (10 ms substeps: 1.3 mm, over the 1 mm the validation asks).
    max_substep_s: float = 0.007
    control_period_s: float = 0.02  # plant ↔ firmware frame period [s]; DESIGN.md (50 Hz)

    def __post_init__(self) -> None:
        if not (self.max_substep_s > 0.0 and self.control_period_s > 0.0):
            raise ValueError("max_substep_s and control_period_s must be > 0")

    @property
    def model(self) -> str:
        """Which rigid-body model: "full" (the default) or "paper" (eq. 1–5 as written)."""
        return self.rigid_body.model

    def with_model(self, model: str) -> PlantConfig:
        """The same plant with the other rigid-body model (`PLANT_MODELS`)."""
        return replace(self, rigid_body=replace(self.rigid_body, model=model))


class PlantModel(NamedTuple):
    """Constant arrays derived once per `PlantConfig`."""

    config: PlantConfig
    km: KinematicModel
    hm: HydroModel
    rb: RigidBodyModel
    has_current: bool


_MODELS: dict[int, PlantModel] = {}


def plant_model(config: PlantConfig) -> PlantModel:
    """The derived model of `config`, built once (cache keyed by object identity)."""
    m = _MODELS.get(id(config))
    if m is not None and m.config is config:
        return m
    if len(_MODELS) > 64:
        _MODELS.clear()
    g = config.geometry
    rho = config.world.rho_kg_m3
    m = PlantModel(
        config=config,
        km=build_kinematic_model(g),
        hm=build_hydro_model(g, config.hydro, rho),
        rb=build_rigid_body_model(g, config.rigid_body, rho),
        has_current=config.world.current_n_mps != (0.0, 0.0),
    )
    _MODELS[id(config)] = m
    return m


# Layout of the body's integrator state: [η (3), P (3), foil states (12)]
ETA = slice(0, 3)
MOMENTUM = slice(3, 6)
FOILS = slice(6, 18)


def servo_derivative(x: np.ndarray, args: tuple[ServoCommand, ServoConfig]) -> np.ndarray:
    """Stage 1 as an ODE: d/dt [θ, θ̇] = [θ̇, θ̈(θ, θ̇, command)] (18,)."""
    cmd, cfg = args
    theta_dot = x[N_JOINTS:]
    return np.concatenate((theta_dot, servo_acceleration(x[:N_JOINTS], theta_dot, cmd, cfg)))


class MomentumTerms(NamedTuple):
    """P = M ν_r + b for each batched joint configuration (stage 4's joint-only part)."""

    m: np.ndarray  # (S, 3, 3) M(θ) [kg, kg·m, kg·m²]
    m_inv: np.ndarray  # (S, 3, 3) its inverse
    b: np.ndarray  # (S, 3) momentum of the joint motion [kg·m/s, kg·m/s, kg·m²/s]
    m_rb: np.ndarray | None  # (S, 3, 3) the rigid part of M, only where M_RB ν̇_c is needed


def momentum_terms(kin: LinkKinematics, m: PlantModel) -> MomentumTerms:
    """M, M⁻¹ and b of every configuration in the batch (constant for the paper model)."""
    n = kin.p_b.shape[0]
    rb = m.rb
    if rb.chain is None:
        mm = np.broadcast_to(np.diag(rb.m_diag), (n, 3, 3))
        m_inv = np.broadcast_to(np.diag(1.0 / np.asarray(rb.m_diag)), (n, 3, 3))
        return MomentumTerms(mm, m_inv, np.zeros((n, 3)), None)
    mm, b = chain_momentum_terms(kin, rb.chain.inertia)
    m_rb = None
    if m.has_current and not rb.coriolis:
        m_rb = chain_momentum_terms(kin, rb.chain.rigid)[0]
    return MomentumTerms(mm, np.linalg.inv(mm), b, m_rb)


class BodyStage(NamedTuple):
    """Input of one RK4 stage of the body: the joint kinematics of that stage."""

    kin: LinkKinematics
    i_cfg: int  # which of the batched joint configurations
    model: PlantModel
    terms: MomentumTerms


def body_derivative(x: np.ndarray, stage: BodyStage) -> np.ndarray:
    """ẋ for x = [η (3), P (3), foil states (12)]: stages 5 (current), 3 (eq. 6), 4 (eq. 1–2)."""
    m = stage.model
    i = stage.i_cfg
    psi = float(x[2])
    uc, vc = current_b(psi, m.config.world) if m.has_current else (0.0, 0.0)
    p = x[MOMENTUM]
    nu_r = stage.terms.m_inv[i] @ (p - stage.terms.b[i])
    u_r, v_r, r = nu_r.tolist()
    tau_b, foil_rates = link_forces(stage.kin, i, nu_r, x[FOILS].tolist(), m.hm)
    m_rb_nu_c_dot = None
    if stage.terms.m_rb is not None:
        m_rb_nu_c_dot = tuple((stage.terms.m_rb[i] @ np.array((r * vc, -r * uc, 0.0))).tolist())
    p_dot = momentum_dot(
        tuple(p.tolist()),  # type: ignore[arg-type]
        (u_r, v_r, r),
        tuple(tau_b.tolist()),  # type: ignore[arg-type]
        (uc, vc),
        m.rb,
        m_rb_nu_c_dot,  # type: ignore[arg-type]
    )
    return np.array((*eta_dot(psi, u_r + uc, v_r + vc, r), *p_dot, *foil_rates))


def velocity_from_momentum(
    x: np.ndarray, terms: MomentumTerms, i_cfg: int, m: PlantModel
) -> np.ndarray:
    """ν over ground (3,) from the body state: ν = M⁻¹(P − b) + ν_c."""
    nu: np.ndarray = terms.m_inv[i_cfg] @ (x[MOMENTUM] - terms.b[i_cfg])
    if m.has_current:
        nu = nu + np.array((*current_b(float(x[2]), m.config.world), 0.0))
    return nu


def momentum_from_velocity(
    eta: np.ndarray, nu: np.ndarray, terms: MomentumTerms, i_cfg: int, m: PlantModel
) -> np.ndarray:
    """P (3,) from ν over ground: P = M (ν − ν_c) + b."""
    nu_r = np.asarray(nu, dtype=float)
    if m.has_current:
        nu_r = nu_r - np.array((*current_b(float(eta[2]), m.config.world), 0.0))
    p: np.ndarray = terms.m[i_cfg] @ nu_r + terms.b[i_cfg]
    return p


def step(state: PlantState, pwm_us: np.ndarray, dt_s: float, config: PlantConfig) -> PlantState:
    """Advance the truth by one control period with the pulses held.

    Parameters
    ----------
    state : the truth at the start of the period
    pwm_us : (9,) servo pulses for channels 1..9 [µs]; 0 = hold; clamped to 600–2400;
        NaN/inf or a wrong shape raises ValueError
    dt_s : period [s], ≥ 0, quantised to whole µs (the clock's resolution); 0 returns
        `state` unchanged. Integrated in ⌈dt / max_substep_s⌉ equal RK4 substeps.
    config : the plant's constants

    Returns
    -------
    The new `PlantState` (ψ wrapped to (−π, π], contacts counted).

    The servos do not depend on the body, so each substep integrates them first (RK4,
    stage values recorded), computes the joint kinematics and the chain's M, b of all
    stages as one batch, then integrates the body with those stages — exactly the coupled
    RK4 step of [η, P, foils, θ, θ̇] (tests/plant/test_integrator.py).
    """
    if not math.isfinite(dt_s) or dt_s < 0.0:
        raise ValueError(f"dt_s must be finite and ≥ 0, got {dt_s}")
    cmd = pwm_to_command(pwm_us, config.servo)
    dt_us = round(dt_s * 1e6)
    if dt_us == 0:
        return state
    m = plant_model(config)
    n_sub = max(1, math.ceil(dt_us / (config.max_substep_s * 1e6) - 1e-9))
    h = dt_us * 1e-6 / n_sub
    world = config.world

    # stage 1 — servos over the whole period (they do not depend on the body)
    x_servo = np.concatenate((state.theta_rad, state.theta_dot_radps))
    n_cfg = 4 * n_sub + 1
    servo_states = np.empty((n_cfg, 2 * N_JOINTS))
    servo_args = (cmd, config.servo)
    for i in range(n_sub):
        x_servo, xs, _ = rk4_stages(servo_derivative, x_servo, servo_args, h)
        servo_states[4 * i : 4 * i + 4] = xs
    servo_states[-1] = x_servo

    # stage 2 — joint-dependent kinematics of every RK4 stage, one batch; and stage 4's
    # joint-only part, the chain's M(θ), b(θ, θ̇)
    kin = link_kinematics(servo_states[:, :N_JOINTS], servo_states[:, N_JOINTS:], m.km)
    terms = momentum_terms(kin, m)

    # stages 3–5 — forces, rigid body, walls
    p0 = momentum_from_velocity(state.eta, state.nu, terms, 0, m)
    x = np.concatenate((state.eta, p0, state.foil_states))
    contacts = state.wall_contacts
    in_contact = state.in_contact
    for i in range(n_sub):
        stages = [BodyStage(kin, 4 * i + k, m, terms) for k in range(4)]
        x = rk4_step_staged(body_derivative, x, stages, h)
        if not may_touch(x[ETA], m.km.reach_m, world):
            in_contact = False
            continue
        j = 4 * i + 4
        nu = velocity_from_momentum(x, terms, j, m)
        hit = enforce_walls(x[ETA], nu, hull_points_b(kin, j, m.km), world)
        if hit.contact:
            x[ETA] = hit.eta
            x[MOMENTUM] = momentum_from_velocity(hit.eta, hit.nu, terms, j, m)
            if not in_contact:
                contacts += 1
        in_contact = hit.contact
    x[2] = wrap_pi(float(x[2]))
    return PlantState(
        time_usec=state.time_usec + dt_us,
        eta=x[ETA],
        nu=velocity_from_momentum(x, terms, n_cfg - 1, m),
        theta_rad=x_servo[:N_JOINTS],
        wall_contacts=contacts,
        in_contact=in_contact,
        theta_dot_radps=x_servo[N_JOINTS:],
        foil_states=x[FOILS],
    )


class Plant:
    """Stateful convenience wrapper: truth state + sensor model, stepped per control period.

    `sample()` gives the frame for the current time; `step(pwm)` applies the pulses for
    one control period and returns the next frame. All randomness is in the sensors'
    generator seeded with `seed`.
    """

    def __init__(
        self,
        config: PlantConfig | None = None,
        seed: int = 0,
        initial: PlantState | None = None,
    ) -> None:
        self.config = config if config is not None else PlantConfig()
        self.state = initial if initial is not None else PlantState.initial()
        self.sensors = SensorModel(seed, self.config.sensors)

    def truth(self) -> TruthState:
        """Ground truth now."""
        return TruthState.from_state(self.state, self.config.geometry.antenna_x_b_m)

    def sample(self) -> SensorSample:
        """The sensor frame for the current simulation time (call once per time)."""
        return self.sensors.sample(self.truth())

    def step(self, pwm_us: np.ndarray) -> SensorSample:
        """Hold `pwm_us` for one control period, then return the new frame."""
        self.state = step(self.state, pwm_us, self.config.control_period_s, self.config)
        return self.sample()


class StepDiagnostics(NamedTuple):
    """What the water does to the body at one instant (validation; not used by `step`)."""

    power_to_water_w: float  # −Σ F·v over every hull segment and foil [W] (≥ 0 on average)
    fluke_alpha_rad: float  # the fluke's angle of attack at its quarter chord [rad]
    fluke_alpha_e_rad: float  # its effective (circulation-lagged) angle α_E [rad]
    fluke_attached: float  # its attached-flow fraction x₄ [-]
    tail_tip_b: np.ndarray  # (3,) tail tip in {b} [m]


def step_diagnostics(state: PlantState, config: PlantConfig) -> StepDiagnostics:
    """Forces, power and the fluke's flow at `state` (one evaluation of stages 2–3)."""
    m = plant_model(config)
    kin = link_kinematics(state.theta_rad[None, :], state.theta_dot_radps[None, :], m.km)
    nu_r = np.array(state.nu, dtype=float)
    if m.has_current:
        nu_r = nu_r - np.array((*current_b(float(state.eta[2]), config.world), 0.0))
    v_l = (kin.v_joint_l[0] + kin.g_l[0] @ nu_r).tolist()
    rates = foil_pitch_rates(kin, 0, float(nu_r[2]))
    f_l, _ = link_forces_l(
        v_l, rates, state.foil_states.tolist(), hull_friction_coefficient(nu_r[0], m.hm), m.hm
    )
    base = 3 * N_SEGMENTS
    x1, x2, _, x4 = state.foil_states[:4].tolist()
    fc, dyn = m.hm.foils[0], m.hm.foil_dynamics
    wx, wz = -v_l[base], -v_l[base + 2]
    alpha_34 = fold_angle(wz - fc.half_chord_m * rates[0], wx)
    return StepDiagnostics(
        power_to_water_w=-float(np.dot(f_l, v_l)),
        fluke_alpha_rad=fold_angle(wz, wx),
        fluke_alpha_e_rad=(1.0 - dyn.wagner_a1 - dyn.wagner_a2) * alpha_34 + x1 + x2,
        fluke_attached=x4,
        tail_tip_b=kin.tail_b[0].copy(),
    )
