"""The plant: the stages wired into one pure step function, and a convenience wrapper.

    step(state, pwm_us, dt_s, config) -> state

servos (PWM → θ̇) → link kinematics → link forces (τ, eq. 6) → rigid body (eq. 1–5),
all one state vector x = [η, ν, θ] stepped by the ONE RK4 integrator; then the world
(walls) after every substep. The PWM is held over the control period (zero-order hold).
Sensors sit outside `step`: `SensorModel.sample(truth)` turns the new truth into a frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from sitl_plant.forces import HydroConfig, HydroModel, build_hydro_model, link_forces
from sitl_plant.geometry import N_JOINTS, Geometry
from sitl_plant.integrator import rk4_stages, rk4_step_staged
from sitl_plant.kinematics import (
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
    nu_dot,
)
from sitl_plant.sensors import SensorConfig, SensorModel, SensorSample
from sitl_plant.servos import ServoCommand, ServoConfig, pwm_to_command, servo_rate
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
    # Largest integration substep [s]; chosen by tests/plant/test_convergence.py: over a
    # 20 s straight-then-turning gait run, 20 ms vs 10 ms differ by 6.6 mm, 10 vs 5 ms by
    # 0.45 mm, 5 vs 2.5 ms by 0.024 mm (4th order). 10 ms is the largest step that divides
    # the 20 ms control period and keeps halving below 1 mm.
    max_substep_s: float = 0.01
    control_period_s: float = 0.02  # plant ↔ firmware frame period [s]; DESIGN.md (50 Hz)

    def __post_init__(self) -> None:
        if not (self.max_substep_s > 0.0 and self.control_period_s > 0.0):
            raise ValueError("max_substep_s and control_period_s must be > 0")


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


# Layout of the body's integrator state
ETA = slice(0, 3)
NU = slice(3, 6)


def servo_derivative(theta: np.ndarray, args: tuple[ServoCommand, ServoConfig]) -> np.ndarray:
    """Stage 1 as an ODE: θ̇ = f(θ, command) (9,) [rad/s]."""
    cmd, cfg = args
    return servo_rate(theta, cmd, cfg)


class BodyStage(NamedTuple):
    """Input of one RK4 stage of the body: the joint kinematics of that stage."""

    kin: LinkKinematics
    i_cfg: int  # which of the batched joint configurations
    model: PlantModel


def body_derivative(x: np.ndarray, stage: BodyStage) -> np.ndarray:
    """ẋ for x = [η (3), ν (3)]: stages 5 (current), 2–3 (link forces, eq. 6), 4 (eq. 1–2)."""
    m = stage.model
    _, _, psi, u, v, r = x.tolist()
    uc, vc = current_b(psi, m.config.world) if m.has_current else (0.0, 0.0)
    tau_b = link_forces(stage.kin, stage.i_cfg, np.array((u - uc, v - vc, r)), m.hm)
    return np.array(
        eta_dot(psi, u, v, r) + nu_dot((u, v, r), tuple(tau_b.tolist()), (uc, vc), m.rb)
    )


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
    stage values recorded), computes the joint kinematics of all stages as one batch, then
    integrates the body with those stages — exactly the coupled RK4 step of [η, ν, θ].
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
    theta = np.array(state.theta_rad)
    n_cfg = 4 * n_sub + 1
    thetas = np.empty((n_cfg, N_JOINTS))
    rates = np.zeros((n_cfg, N_JOINTS))
    servo_args = (cmd, config.servo)
    for i in range(n_sub):
        theta, xs, ks = rk4_stages(servo_derivative, theta, servo_args, h)
        thetas[4 * i : 4 * i + 4] = xs
        rates[4 * i : 4 * i + 4] = ks
    thetas[-1] = theta  # end of the period: only its outline is used (walls)

    # stage 2 — joint-dependent kinematics of every RK4 stage, one batch
    kin = link_kinematics(thetas, rates, m.km)

    # stages 3–5 — forces, rigid body, walls
    x = np.concatenate((state.eta, state.nu))
    contacts = state.wall_contacts
    in_contact = state.in_contact
    for i in range(n_sub):
        stages = [BodyStage(kin, 4 * i + k, m) for k in range(4)]
        x = rk4_step_staged(body_derivative, x, stages, h)
        if not may_touch(x[ETA], m.km.reach_m, world):
            in_contact = False
            continue
        hit = enforce_walls(x[ETA], x[NU], hull_points_b(kin, 4 * i + 4, m.km), world)
        if hit.contact:
            x[ETA] = hit.eta
            x[NU] = hit.nu
            if not in_contact:
                contacts += 1
        in_contact = hit.contact
    x[2] = wrap_pi(float(x[2]))
    return PlantState(
        time_usec=state.time_usec + dt_us,
        eta=x[ETA],
        nu=x[NU],
        theta_rad=theta,
        wall_contacts=contacts,
        in_contact=in_contact,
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
        return TruthState.from_state(self.state)

    def sample(self) -> SensorSample:
        """The sensor frame for the current simulation time (call once per time)."""
        return self.sensors.sample(self.truth())

    def step(self, pwm_us: np.ndarray) -> SensorSample:
        """Hold `pwm_us` for one control period, then return the new frame."""
        self.state = step(self.state, pwm_us, self.config.control_period_s, self.config)
        return self.sample()
