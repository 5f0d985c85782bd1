"""Step-size convergence: the reason for PlantConfig.max_substep_s."""

from dataclasses import replace

import numpy as np

from sitl_plant import Gait, PlantConfig, PlantState, gait_pwm_us, step
from sitl_plant.world import WorldConfig


def _trajectory(substep_s: float) -> np.ndarray:
    cfg = replace(PlantConfig(world=WorldConfig.open_water()), max_substep_s=substep_s)
    s = PlantState.initial(x_m=0.0, y_m=0.0)
    xy = []
    for k in range(1000):  # 20 s: 10 s straight, then 10 s turning (offset step at 10 s)
        gait = Gait(yaw_offset_deg=0.0 if k < 500 else 30.0)
        s = step(s, gait_pwm_us(gait, k * 0.02), 0.02, cfg)
        xy.append(s.eta[:2].copy())
    return np.array(xy)


def test_halving_the_substep_changes_a_20s_trajectory_by_less_than_1mm() -> None:
    default = PlantConfig().max_substep_s
    coarse = _trajectory(default)
    fine = _trajectory(default / 2)
    finer = _trajectory(default / 4)
    err_default = float(np.max(np.hypot(*(coarse - fine).T)))
    err_half = float(np.max(np.hypot(*(fine - finer).T)))
    assert err_default < 1e-3, err_default
    assert err_half < err_default  # converging
    assert np.hypot(*coarse[-1]) > 1.0  # it went somewhere
