"""What the water does to the body at one instant: power, the tail foil's flow, the tail
tip (`dolphin-plant validate`; not used by the step)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sitl_plant.foils import N_FOIL_STATES, fold_angle
from sitl_plant.forces import (
    foil_coefficients,
    foil_pitch_rates,
    hull_friction_coefficient,
    link_forces_l,
    n_segments,
)
from sitl_plant.kinematics import link_kinematics, link_velocity_l
from sitl_plant.plant import PlantConfig, plant_model
from sitl_plant.state import PlantState
from sitl_plant.world import current_b


class StepDiagnostics(NamedTuple):
    """What the water does to the body at one instant (validation; not used by `step`)."""

    power_to_water_w: float  # −Σ F·v over every hull segment and foil [W] (≥ 0 on average)
    fluke_alpha_rad: float  # the tail foil's angle of attack at its quarter chord [rad]
    fluke_alpha_e_rad: float  # its effective (circulation-lagged) angle α_E [rad]
    fluke_attached: float  # its attached-flow fraction x₄ [-]
    tail_tip_b: np.ndarray  # (3,) tail tip in {b} [m]


def tail_foil_index(config: PlantConfig) -> int | None:
    """Index of the tail foil (the fluke, a caudal fin) among the foils, or None."""
    tail = config.geometry.tail_foil
    return None if tail is None else config.geometry.foils.index(tail)


def step_diagnostics(state: PlantState, config: PlantConfig) -> StepDiagnostics:
    """Forces, power and the tail foil's flow at `state` (one evaluation of stages 2–3);
    the foil's figures are NaN for a vehicle without one."""
    m = plant_model(config)
    kin = link_kinematics(np.array([state.theta_rad]), np.array([state.theta_dot_radps]), m.km)
    nu_r = np.array(state.nu, dtype=float)
    if m.world.has_current:
        nu_r[:2] -= current_b(float(state.eta[2]), m.world)
    v_l = link_velocity_l(kin, 0, nu_r)
    rates = foil_pitch_rates(kin, 0, float(nu_r[2]), m.hm)
    f_l, _ = link_forces_l(
        v_l, rates, np.array(state.foil_states), hull_friction_coefficient(nu_r[0], m.hm), m.hm
    )
    power = -float(np.dot(f_l, v_l))
    j = tail_foil_index(config)
    if j is None:
        nan = math.nan
        return StepDiagnostics(power, nan, nan, nan, kin.tail_b[0].copy())
    base = 3 * (n_segments(m.hm) + j)
    x1, x2, _, x4 = state.foil_states[N_FOIL_STATES * j : N_FOIL_STATES * (j + 1)].tolist()
    fc, dyn = foil_coefficients(m.hm, j), m.hm.foil_dynamics
    wx, wz = -float(v_l[base]), -float(v_l[base + 2])
    alpha_34 = fold_angle(wz - fc.half_chord_m * float(rates[j]), wx)
    return StepDiagnostics(
        power_to_water_w=power,
        fluke_alpha_rad=fold_angle(wz, wx),
        fluke_alpha_e_rad=(1.0 - dyn.wagner_a1 - dyn.wagner_a2) * alpha_34 + x1 + x2,
        fluke_attached=x4,
        tail_tip_b=kin.tail_b[0].copy(),
    )
