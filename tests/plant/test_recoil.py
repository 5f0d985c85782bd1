"""Recoil of the articulated body: momentum conserved in vacuum, the head answering its joints."""

import math
from dataclasses import replace

import numpy as np

from sitl_plant import PlantConfig, PlantState, step
from sitl_plant.gait import nominal_pwm_us
from sitl_plant.validate import ValidationSettings, vacuum_momentum
from sitl_plant.world import WorldConfig

VACUUM = replace(PlantConfig(), world=replace(WorldConfig.open_water(), rho_kg_m3=0.0))


def test_in_vacuum_the_centre_of_mass_stays_put_and_the_angular_momentum_at_zero() -> None:
    """10 s of the paper's gait with the yaw offsets swinging ±20°: the head moves and turns,
    the chain's centre of mass moves < 1 mm and its angular momentum — computed from the
    bodies' own motion, not from the plant's momentum state — stays at zero."""
    report = vacuum_momentum(VACUUM, ValidationSettings(vacuum_s=10.0))
    assert report["com_drift_m"] < 1e-3
    assert report["head_yaw_range_deg"] > 20.0  # the head recoils: it turned that much
    assert report["angular_momentum_max_kg_m2_s"] < 1e-3 * report["angular_momentum_scale_kg_m2_s"]


def _swing_j1(config: PlantConfig, seconds: float = 3.0) -> np.ndarray:
    state = PlantState.initial(x_m=0.0, y_m=0.0)
    out = []
    for k in range(round(seconds / 0.02)):
        theta = np.zeros(9)
        theta[0] = math.radians(30.0) * math.sin(2.0 * math.pi * 0.6 * k * 0.02)
        state = step(state, nominal_pwm_us(theta), 0.02, config)
        out.append((*state.eta, *state.nu))
    return np.array(out)


def test_the_head_recoils_from_a_swinging_joint_only_in_the_full_model() -> None:
    """J1 swinging in vacuum: the full model's head yaws and sways against the tail; the
    paper's straight-body model has no link inertia, so with no water nothing moves it."""
    full = _swing_j1(VACUUM)
    paper = _swing_j1(VACUUM.with_model("paper"))
    assert np.ptp(np.degrees(full[:, 2])) > 10.0 and np.ptp(full[:, 4]) > 0.01
    np.testing.assert_array_equal(paper[:, :6], 0.0)


def test_in_water_the_recoil_adds_to_what_the_links_drag_does() -> None:
    """In water both models yaw and sway when J1 swings — the links push on the water — but
    the full model's head swings more: the tail's own momentum (and the water's) kicks it."""
    full = _swing_j1(PlantConfig(world=WorldConfig.open_water()), 6.0)
    paper = _swing_j1(PlantConfig(world=WorldConfig.open_water()).with_model("paper"), 6.0)
    assert np.ptp(full[:, 2]) > 1.3 * np.ptp(paper[:, 2]) > 0.0
    assert np.ptp(full[:, 4]) > 2.0 * np.ptp(paper[:, 4]) > 0.0
