"""The plant: the stages wired into one pure step function, and a convenience wrapper.

    step(state, pwm_us, dt_s, config) -> state

servos (PWM → θ, θ̇) → link kinematics → momentum of the chain (M(θ), b(θ, θ̇)) and link
forces (τ, eq. 6) → rigid body (eq. 1–5 in momentum form) → world (walls), all stepped by
the ONE RK4 integrator. The body's integrated state is [η, P, foil states]: the generalised
momentum P rather than ν, because P is what the equations conserve (rigid_body.py); ν is
recovered from it, ν_r = M⁻¹(P − b). The PWM is held over the control period (zero-order
hold). Sensors sit outside `step`: `SensorModel.sample(truth)` turns the new truth into a
frame.

Stages 1–5 run as one compiled call, `advance` (numba, cached on disk: compiled.py): the
stage functions of the other modules are compiled with it, the constants derived from
`PlantConfig` reach it as named tuples of arrays and numbers (`PlantModel`) behind one
handle. `step` checks its inputs, calls it and wraps the result in a `PlantState`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np

import vehicles
from sitl_plant.compiled import ModelRef, jit, jit_inline, make_ref
from sitl_plant.foils import N_FOIL_STATES
from sitl_plant.forces import (
    HydroConfig,
    HydroModel,
    build_hydro_model,
    link_forces,
)
from sitl_plant.geometry import Geometry, default_geometry, geometry_of
from sitl_plant.inertia import ChainInertia, build_chain_inertia, chain_momentum_terms
from sitl_plant.integrator import rk4_stages_for, rk4_step_staged_for
from sitl_plant.kinematics import (
    KinematicModel,
    LinkKinematics,
    build_kinematic_model,
    hull_points_b,
    link_kinematics,
)
from sitl_plant.rigid_body import (
    SIX_DOF,
    RigidBodyConfig,
    RigidBodyModel,
    build_rigid_body_model,
    eta_dot,
    momentum_dot,
)
from sitl_plant.sensors import DepthTruth, SensorConfig, SensorModel, SensorSample
from sitl_plant.servos import (
    ServoCommand,
    ServoConfig,
    ServoModel,
    build_servo_model,
    pwm_to_command,
    servo_acceleration,
    validate_pwm,
)
from sitl_plant.six_dof_state import as_floating, depth_truth
from sitl_plant.state import PlantState, TruthState, wrap_pi
from sitl_plant.world import (
    WorldConfig,
    WorldModel,
    build_world_model,
    current_b,
    enforce_walls,
    may_touch,
)


def _dolphin_servos() -> ServoConfig:
    return ServoConfig.from_vehicle(vehicles.default())


@dataclass(frozen=True)
class PlantConfig:
    """Every constant of the plant, grouped by stage. The vehicle's (geometry, servos) come
    from its file (`from_vehicle`); the defaults are the paper's dolphin (docs/plant.md)."""

    geometry: Geometry = field(default_factory=default_geometry)
    servo: ServoConfig = field(default_factory=_dolphin_servos)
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
        if len(self.servo.centre_us) != self.geometry.n_joints:
            raise ValueError(
                f"{len(self.servo.centre_us)} servos for {self.geometry.n_joints} joints"
            )

    @classmethod
    def from_vehicle(cls, vehicle: vehicles.Vehicle | str, **changes: Any) -> PlantConfig:
        """The plant of a vehicle (a `vehicles.Vehicle`, a shipped name or a file), with
        the other stages at their defaults unless ``changes`` names them."""
        v = vehicles.load(vehicle) if isinstance(vehicle, str) else vehicle
        base = cls(
            geometry=geometry_of(v),
            servo=ServoConfig.from_vehicle(v),
            # its controller's frame period, in whole µs as the firmware reckons it
            control_period_s=(1_000_000 // v.control.control_rate_hz) * 1e-6,
        )
        return replace(base, **changes)

    @property
    def n_joints(self) -> int:
        return self.geometry.n_joints

    @property
    def n_foils(self) -> int:
        return len(self.geometry.foils)

    def initial_state(
        self, x_m: float = 1.0, y_m: float = 1.0, psi_rad: float = 0.0, u_mps: float = 0.0
    ) -> PlantState:
        """This vehicle at rest (or gliding at u_mps) at (x_m, y_m) heading psi_rad, t = 0."""
        return PlantState.initial(
            x_m, y_m, psi_rad, u_mps, n_joints=self.n_joints, n_foils=self.n_foils
        )

    @property
    def model(self) -> str:
        """Which rigid-body model: "full" (the default) or "paper" (eq. 1–5 as written)."""
        return self.rigid_body.model

    def with_model(self, model: str) -> PlantConfig:
        """The same plant with the other rigid-body model (`PLANT_MODELS`)."""
        return replace(self, rigid_body=replace(self.rigid_body, model=model))


class PlantModel(NamedTuple):
    """Constants derived once per `PlantConfig`: named tuples of arrays and numbers, which is
    what the compiled step takes (compiled.py)."""

    servo: ServoModel
    km: KinematicModel
    hm: HydroModel
    rb: RigidBodyModel
    # the articulated body's inertias, whence the full model's M(θ), b(θ, θ̇) (built for the
    # paper model too, which does not use them: one type for the compiled step)
    chain: ChainInertia
    world: WorldModel
    max_substep_us: float  # largest integration substep [µs]


class _Derived(NamedTuple):
    """What `step` needs of a config besides its state, built once per config."""

    config: PlantConfig  # the config itself: the cache is keyed by its identity
    model: PlantModel
    ref: ModelRef  # the compiled step's handle on `model`
    n_joints: int
    n_foil_values: int  # N_FOIL_STATES × its foils
    layout: StateLayout  # where `advance`'s vector holds each part of the new state


_MODELS: dict[int, _Derived] = {}

#: The servos' fastest pole 2ζω_n times the substep h stays below this [-]: the dolphin's
#: 7 ms substep (tests/plant/test_convergence.py) puts its servos at 0.54, and every vehicle's
#: servos get at least that resolution — a stiff actuator (the fish's linkage, 2ζω_n = 600
#: s⁻¹) gets shorter substeps (RK4's stability limit on a real pole is 2.8).
SERVO_STEP_BOUND = 0.55


def max_substep_s(config: PlantConfig) -> float:
    """The largest integration substep [s]: the configured one, or shorter where the
    servos are stiff (the dolphin's, 2ζω_n = 78 s⁻¹, leave its 7 ms as it is: 0.55/78 s⁻¹
    = 7.07 ms)."""
    fastest = max(
        2.0 * z * w
        for z, w in zip(
            config.servo.damping_ratio, config.servo.natural_frequency_radps, strict=True
        )
    )
    return min(config.max_substep_s, SERVO_STEP_BOUND / fastest)


def _derived(config: PlantConfig) -> _Derived:
    """The model of `config`, the compiled step's handle on it and its sizes, built once
    per config (cache keyed by object identity)."""
    hit = _MODELS.get(id(config))
    if hit is not None and hit.config is config:
        return hit
    if len(_MODELS) > 64:
        _MODELS.clear()
    g = config.geometry
    rho = config.world.rho_kg_m3
    km = build_kinematic_model(g)
    m = PlantModel(
        servo=build_servo_model(config.servo),
        km=km,
        hm=build_hydro_model(g, config.hydro, rho),
        rb=build_rigid_body_model(g, config.rigid_body, rho),
        chain=build_chain_inertia(g, rho, km.frame_point),
        world=build_world_model(config.world),
        max_substep_us=max_substep_s(config) * 1e6,
    )
    n_joints, n_foils = config.n_joints, config.n_foils
    derived = _Derived(
        config, m, make_ref(m), n_joints, N_FOIL_STATES * n_foils, state_layout(n_joints, n_foils)
    )
    _MODELS[id(config)] = derived
    return derived


def plant_model(config: PlantConfig) -> PlantModel:
    """The derived model of `config`, built once."""
    return _derived(config).model


# Layout of the body's integrator state: [η (3), P (3), foil states (4F)]
ETA = slice(0, 3)
MOMENTUM = slice(3, 6)
FOILS_START = 6


@jit_inline
def servo_derivative(x: np.ndarray, args: tuple[ServoCommand, ServoModel]) -> np.ndarray:
    """Stage 1 as an ODE: d/dt [θ, θ̇] = [θ̇, θ̈(θ, θ̇, command)] (2n,)."""
    cmd, servo = args
    n = x.shape[0] // 2
    x_dot = np.empty(2 * n)
    x_dot[:n] = x[n:]
    x_dot[n:] = servo_acceleration(x[:n], x[n:], cmd, servo)
    return x_dot


servo_rk4_stages = rk4_stages_for(servo_derivative)


class MomentumTerms(NamedTuple):
    """P = M ν_r + b for each batched joint configuration (stage 4's joint-only part)."""

    m: np.ndarray  # (S, 3, 3) M(θ) [kg, kg·m, kg·m²]
    m_inv: np.ndarray  # (S, 3, 3) its inverse
    b: np.ndarray  # (S, 3) momentum of the joint motion [kg·m/s, kg·m/s, kg·m²/s]
    # (S, 3, 3) the rigid part of M where M_RB ν̇_c is needed (full model, current, no
    # Coriolis); (0, 3, 3) elsewhere
    m_rb: np.ndarray


@jit
def inverse_3x3(a: np.ndarray) -> np.ndarray:
    """a⁻¹ of a 3×3 matrix by its cofactors (M is symmetric positive definite)."""
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    det = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
    inv = np.empty((3, 3))
    inv[0, 0] = c00 / det
    inv[1, 0] = c01 / det
    inv[2, 0] = c02 / det
    inv[0, 1] = (a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]) / det
    inv[1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) / det
    inv[2, 1] = (a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]) / det
    inv[0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) / det
    inv[1, 2] = (a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]) / det
    inv[2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) / det
    return inv


@jit_inline
def mat_vec(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """a @ v of a 3×3 matrix and a 3-vector, summed in index order."""
    out = np.empty(3)
    for i in range(3):
        out[i] = a[i, 0] * v[0] + a[i, 1] * v[1] + a[i, 2] * v[2]
    return out


@jit
def momentum_terms(
    kin: LinkKinematics, rb: RigidBodyModel, chain: ChainInertia, world: WorldModel
) -> MomentumTerms:
    """M, M⁻¹ and b of every configuration in the batch (constant for the paper model)."""
    n = kin.p_b.shape[0]
    if not rb.articulated:
        mm = np.zeros((n, 3, 3))
        m_inv = np.zeros((n, 3, 3))
        for s in range(n):
            for a in range(3):
                mm[s, a, a] = rb.m_diag[a]
                m_inv[s, a, a] = 1.0 / rb.m_diag[a]
        return MomentumTerms(mm, m_inv, np.zeros((n, 3)), np.zeros((0, 3, 3)))
    mm, b = chain_momentum_terms(kin, chain.inertia, chain.frame_point)
    m_inv = np.empty((n, 3, 3))
    for s in range(n):
        m_inv[s] = inverse_3x3(mm[s])
    m_rb = np.zeros((0, 3, 3))
    if world.has_current and not rb.coriolis:
        m_rb = chain_momentum_terms(kin, chain.rigid, chain.frame_point)[0]
    return MomentumTerms(mm, m_inv, b, m_rb)


class BodyStage(NamedTuple):
    """Input of one RK4 stage of the body: the joint kinematics of that stage, and the
    constants of the stages it runs (only those: the compiled code counts a reference to
    every array it passes on, so the stage carries no more arrays than it uses)."""

    kin: LinkKinematics
    i_cfg: int  # which of the batched joint configurations
    terms: MomentumTerms
    hm: HydroModel
    rb: RigidBodyModel
    world: WorldModel


@jit_inline
def body_derivative(x: np.ndarray, stage: BodyStage) -> np.ndarray:
    """ẋ for x = [η (3), P (3), foil states (4F)]: stages 5 (current), 3 (eq. 6), 4 (eq. 1–2)."""
    i = stage.i_cfg
    psi = x[2]
    uc, vc = current_b(psi, stage.world) if stage.world.has_current else (0.0, 0.0)
    p = x[MOMENTUM]
    nu_r = mat_vec(stage.terms.m_inv[i], p - stage.terms.b[i])
    u_r, v_r, r = nu_r[0], nu_r[1], nu_r[2]
    tau_b, foil_rates = link_forces(stage.kin, i, nu_r, x[FOILS_START:], stage.hm)
    p_t = (p[0], p[1], p[2])
    tau_t = (tau_b[0], tau_b[1], tau_b[2])
    if stage.terms.m_rb.shape[0] > 0:
        m_rb_nu_c_dot = mat_vec(stage.terms.m_rb[i], np.array((r * vc, -r * uc, 0.0)))
        p_dot = momentum_dot(
            p_t,
            (u_r, v_r, r),
            tau_t,
            (uc, vc),
            stage.rb,
            (m_rb_nu_c_dot[0], m_rb_nu_c_dot[1], m_rb_nu_c_dot[2]),
        )
    else:
        p_dot = momentum_dot(p_t, (u_r, v_r, r), tau_t, (uc, vc), stage.rb)
    x_dot = np.empty(x.shape[0])
    x_dot[0], x_dot[1], x_dot[2] = eta_dot(psi, u_r + uc, v_r + vc, r)
    x_dot[3], x_dot[4], x_dot[5] = p_dot
    x_dot[FOILS_START:] = foil_rates
    return x_dot


@jit
def velocity_from_momentum(
    x: np.ndarray, terms: MomentumTerms, i_cfg: int, world: WorldModel
) -> np.ndarray:
    """ν over ground (3,) from the body state: ν = M⁻¹(P − b) + ν_c."""
    nu = mat_vec(terms.m_inv[i_cfg], x[MOMENTUM] - terms.b[i_cfg])
    if world.has_current:
        uc, vc = current_b(x[2], world)
        nu[0] += uc
        nu[1] += vc
    return nu


@jit
def momentum_from_velocity(
    eta: np.ndarray, nu: np.ndarray, terms: MomentumTerms, i_cfg: int, world: WorldModel
) -> np.ndarray:
    """P (3,) from ν over ground: P = M (ν − ν_c) + b."""
    nu_r = nu.copy()
    if world.has_current:
        uc, vc = current_b(eta[2], world)
        nu_r[0] -= uc
        nu_r[1] -= vc
    return mat_vec(terms.m[i_cfg], nu_r) + terms.b[i_cfg]


body_rk4_step_staged = rk4_step_staged_for(body_derivative)


class StateLayout(NamedTuple):
    """Where the parts of the new state sit in `advance`'s one vector [θ (n), θ̇ (n), η (3),
    ν (3), foil states (4F)]: one array back to Python, whose parts are the new PlantState's
    arrays (read-only views)."""

    theta: slice
    theta_dot: slice
    eta: slice
    nu: slice
    foils: slice


@functools.cache
def state_layout(n_joints: int, n_foils: int) -> StateLayout:
    n = n_joints
    return StateLayout(
        slice(0, n),
        slice(n, 2 * n),
        slice(2 * n, 2 * n + 3),
        slice(2 * n + 3, 2 * n + 6),
        slice(2 * n + 6, 2 * n + 6 + N_FOIL_STATES * n_foils),
    )


@jit
def advance(
    ref: ModelRef,
    theta_rad: np.ndarray,
    theta_dot_radps: np.ndarray,
    eta: np.ndarray,
    nu: np.ndarray,
    foil_states: np.ndarray,
    wall_contacts: int,
    in_contact: bool,
    pwm_us: np.ndarray,
    dt_us: int,
) -> tuple[np.ndarray, int, bool]:
    """Stages 1–5 over one control period of dt_us > 0 µs with the (valid) pulses held;
    the model's constants behind their handle (compiled.py). Returns the new state as one
    vector (`state_layout`), the wall contacts so far and whether the body touches a wall
    now.

    The servos do not depend on the body, so each substep integrates them first (RK4,
    stage values recorded), computes the joint kinematics and the chain's M, b of all
    stages as one batch, then integrates the body with those stages — exactly the coupled
    RK4 step of [η, P, foils, θ, θ̇] (tests/plant/test_integrator.py).
    """
    m = ref.model
    cmd = pwm_to_command(pwm_us, m.servo)
    n_sub = max(1, math.ceil(dt_us / m.max_substep_us - 1e-9))
    h = dt_us * 1e-6 / n_sub

    # stage 1 — servos over the whole period (they do not depend on the body)
    n_joints = theta_rad.shape[0]
    x_servo = np.empty(2 * n_joints)
    x_servo[:n_joints] = theta_rad
    x_servo[n_joints:] = theta_dot_radps
    n_cfg = 4 * n_sub + 1
    servo_states = np.empty((n_cfg, 2 * n_joints))
    servo_args = (cmd, m.servo)
    for i in range(n_sub):
        x_servo, xs, _ = servo_rk4_stages(x_servo, servo_args, h)
        servo_states[4 * i : 4 * i + 4] = xs
    servo_states[-1] = x_servo

    # stage 2 — joint-dependent kinematics of every RK4 stage, one batch; and stage 4's
    # joint-only part, the chain's M(θ), b(θ, θ̇)
    kin = link_kinematics(
        np.ascontiguousarray(servo_states[:, :n_joints]),
        np.ascontiguousarray(servo_states[:, n_joints:]),
        m.km,
    )
    terms = momentum_terms(kin, m.rb, m.chain, m.world)

    # stages 3–5 — forces, rigid body, walls
    n_foil_values = foil_states.shape[0]
    x = np.empty(FOILS_START + n_foil_values)
    x[ETA] = eta
    x[MOMENTUM] = momentum_from_velocity(eta, nu, terms, 0, m.world)
    x[FOILS_START:] = foil_states
    for i in range(n_sub):
        stages = (
            BodyStage(kin, 4 * i, terms, m.hm, m.rb, m.world),
            BodyStage(kin, 4 * i + 1, terms, m.hm, m.rb, m.world),
            BodyStage(kin, 4 * i + 2, terms, m.hm, m.rb, m.world),
            BodyStage(kin, 4 * i + 3, terms, m.hm, m.rb, m.world),
        )
        x = body_rk4_step_staged(x, stages, h)
        if not may_touch(x[ETA], m.km.reach_m, m.world):
            in_contact = False
            continue
        j = 4 * i + 4
        hit = enforce_walls(
            x[ETA].copy(),
            velocity_from_momentum(x, terms, j, m.world),
            hull_points_b(kin, j, m.km),
            m.world,
        )
        if hit.contact:
            x[ETA] = hit.eta
            x[MOMENTUM] = momentum_from_velocity(hit.eta, hit.nu, terms, j, m.world)
            if not in_contact:
                wall_contacts += 1
        in_contact = hit.contact
    x[2] = wrap_pi(x[2])
    n2 = 2 * n_joints
    y = np.empty(n2 + 6 + n_foil_values)
    y[:n2] = x_servo
    y[n2 : n2 + 3] = x[ETA]
    y[n2 + 3 : n2 + 6] = velocity_from_momentum(x, terms, n_cfg - 1, m.world)
    y[n2 + 6 :] = x[FOILS_START:]
    return y, wall_contacts, in_contact


def step(state: PlantState, pwm_us: np.ndarray, dt_s: float, config: PlantConfig) -> PlantState:
    """Advance the truth by one control period with the pulses held.

    Parameters
    ----------
    state : the truth at the start of the period
    pwm_us : (n,) servo pulses, one per joint in the vehicle's joint order [µs] (the
        dolphin's J1..J9 on channels 1..9); 0 = hold; clamped to 600–2400; NaN/inf or a wrong
        shape raises ValueError
    dt_s : period [s], ≥ 0, quantised to whole µs (the clock's resolution); 0 returns
        `state` unchanged. Integrated in ⌈dt / max_substep_s⌉ equal RK4 substeps.
    config : the plant's constants

    Returns
    -------
    The new `PlantState` (ψ wrapped to (−π, π], contacts counted). Stages 1–5 run as one
    compiled call (`advance`). The 6-DOF model (`--model 6dof`) has its own state and step
    (six_dof.py): it returns a `SixDofState`, a `PlantState` with depth and attitude.
    """
    if config.rigid_body.model == SIX_DOF:
        from sitl_plant import six_dof  # here: six_dof builds on this module

        return six_dof.step(state, pwm_us, dt_s, config)
    if not math.isfinite(dt_s) or dt_s < 0.0:
        raise ValueError(f"dt_s must be finite and ≥ 0, got {dt_s}")
    derived = _derived(config)
    n_joints = derived.n_joints
    pwm = validate_pwm(pwm_us, n_joints)
    dt_us = round(dt_s * 1e6)
    if dt_us == 0:
        return state
    if state.theta_rad.shape[0] != n_joints or state.foil_states.shape[0] != derived.n_foil_values:
        raise ValueError(
            f"the state has {state.theta_rad.shape[0]} joints and {state.foil_states.shape[0]} "
            f"foil states; vehicle {config.geometry.name!r} has {n_joints} and "
            f"{derived.n_foil_values} (start from config.initial_state())"
        )
    y, wall_contacts, in_contact = advance(
        derived.ref,
        state.theta_rad,
        state.theta_dot_radps,
        state.eta,
        state.nu,
        state.foil_states,
        state.wall_contacts,
        state.in_contact,
        pwm,
        dt_us,
    )
    y.setflags(write=False)  # the new state's arrays are read-only views of it
    layout = derived.layout
    return PlantState.of_step(  # read-only float64 views: what PlantState would check
        time_usec=state.time_usec + dt_us,
        eta=y[layout.eta],
        nu=y[layout.nu],
        theta_rad=y[layout.theta],
        wall_contacts=wall_contacts,
        in_contact=in_contact,
        theta_dot_radps=y[layout.theta_dot],
        foil_states=y[layout.foils],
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
        state = initial if initial is not None else self.config.initial_state()
        self.state = as_floating(state, self.config)  # the 6-DOF's first frame: afloat
        self.sensors = SensorModel(seed, self.config.sensors)
        self._truth: tuple[PlantState, TruthState] | None = None  # (of this state, truth)

    def truth(self) -> TruthState:
        """Ground truth now (built once per state: the frame and the truth log both ask)."""
        state = self.state
        if self._truth is None or self._truth[0] is not state:
            self._truth = (state, TruthState.from_state(state, self.config.geometry.antenna_x_b_m))
        return self._truth[1]

    def depth(self) -> DepthTruth:
        """The depth sensor's and the IMU's truth now (`six_dof_state.depth_truth`)."""
        return depth_truth(self.state, self.config.geometry.antenna_x_b_m)

    def sample(self) -> SensorSample:
        """The sensor frame for the current simulation time (call once per time)."""
        return self.sensors.sample(self.truth(), depth=self.depth())

    def step(self, pwm_us: np.ndarray) -> SensorSample:
        """Hold `pwm_us` for one control period, then return the new frame."""
        self.state = step(self.state, pwm_us, self.config.control_period_s, self.config)
        return self.sample()
