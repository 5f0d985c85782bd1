"""`dolphin-sitl run --model 6dof` (issue 25): the 6-DOF truth reaches the firmware through
HIL (the pressure port's depth, the IMU's attitude), the run reports its depth error, and
DEPTH_HOLD holds a depth on the 6-DOF plant. All on simulation time, in-process."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from firmware_py.comms.geo import Home
from firmware_py.hil import HilDecoder
from groundstation.mission import waypoints_from_ned, write_wpl
from sitl_plant.hil import HilEncoder
from sitl_plant.hil import Home as PlantHome
from sitl_plant.plant import Plant
from sitl_plant.scenario import Scenario
from sitl_plant.six_dof_state import SixDofState
from sitl_runner.depth_trials import hold_steady
from sitl_runner.run import RunSpec, depth_figures, run_inprocess

RHO_G_HPA_PER_M = 998.2 * 9.80665 / 100.0


def test_the_hil_pressure_depth_is_the_states_port_depth() -> None:
    # Given the 6-DOF dolphin 0.2 m down, nose 10° up, rolled 15°, its servos at trim
    config = Scenario(plant_model="6dof").plant_config()
    start = SixDofState.at((1.0, 1.0, 0.2), (math.radians(15.0), math.radians(10.0), 0.3))
    plant = Plant(config, seed=4, initial=start)
    encoder, decoder = HilEncoder(1), HilDecoder(lambda lat, lon: (0.0, 0.0), sysid=1)
    trim = np.full(config.n_joints, 1500.0)
    pairs, attitude = [], []
    sample = plant.sample()
    for _ in range(100):  # 2 s
        truth = plant.depth()
        frames = decoder.decode(encoder.sensors(sample))
        assert len(frames) == 1
        frame = frames[0]
        attitude.append((frame.roll_rad - truth.roll_rad, frame.pitch_rad - truth.pitch_rad))
        if math.isfinite(frame.pressure_hpa):
            pairs.append(((frame.pressure_hpa - 1013.25) / RHO_G_HPA_PER_M, truth.depth_m))
        sample = plant.step(trim)
    # then every reading is the port's depth to the Bar30's noise (0.2 mbar ≈ 2 mm, 1σ)
    measured, true = np.array(pairs).T
    assert len(pairs) == 50 and true.min() > 0.1  # under water, at 25 Hz
    assert np.max(np.abs(measured - true)) < 0.01
    assert abs(np.mean(measured - true)) < 0.002
    # and the accelerometer's roll and pitch are the state's (the body at rest: gravity)
    assert np.max(np.abs(attitude)) < math.radians(1.0)


def test_depth_figures_use_the_ticks_with_a_target() -> None:
    t = np.arange(5, dtype=np.int64) * 20_000
    depth = np.array([0.0, 0.21, 0.19, 0.23, 0.5])
    target = np.array([math.nan, 0.2, 0.2, 0.2, 0.2])
    rmse, worst = depth_figures(t, depth, target, 0, 60_000)
    assert rmse == pytest.approx(math.sqrt((0.01**2 + 0.01**2 + 0.03**2) / 3))
    assert worst == pytest.approx(0.03)
    assert all(math.isnan(v) for v in depth_figures(t, depth, target * math.nan, 0, 80_000))


def test_a_six_dof_depth_hold_holds_its_depth() -> None:
    # Given the 6-DOF dolphin swimming on its heading in DEPTH_HOLD at 0.20 m (EKF feedback)
    result = hold_steady(seed=2, depth_m=0.20, seconds=50.0)
    # then it gets there from the surface (the dive planes are slow: about 30 s, README
    # "Depth") and stays near it: bounds a vehicle left at the surface (0.14 m away), a
    # sinking one or an unstable loop fails
    assert result.final_mode == "DEPTH_HOLD"
    assert result.arrival_s < 40.0
    assert result.depth_rmse_m < 0.035 and result.depth_max_error_m < 0.07


def test_a_short_3d_mission_reports_depth_rmse_in_its_json(tmp_path: Path) -> None:
    # Given a two-waypoint mission 3 m north at 0.15 m depth, flown on the 6-DOF plant
    home = PlantHome()
    points = [(1.0, 1.0), (4.0, 1.0)]
    items = waypoints_from_ned(Home(home.lat_deg, home.lon_deg, home.alt_m), points, alt_m=-0.15)
    write_wpl(tmp_path / "short.waypoints", items)
    spec = RunSpec(seed=3, plant_model="6dof", mission_file=tmp_path / "short.waypoints")
    result = run_inprocess(replace(spec, timeout_s=60.0))
    # then the JSON has the depth error beside the horizontal one, finite and plausible
    summary = json.loads(result.to_json())
    assert result.completed, result.why_not_completed()
    assert math.isfinite(summary["depth_rmse_m"]) and summary["depth_rmse_m"] < 0.15
    assert summary["depth_max_error_m"] >= summary["depth_rmse_m"]
    assert math.isfinite(summary["rmse_m"])


def test_only_the_six_dof_runs_tilt_compensate() -> None:
    assert math.isnan(RunSpec().firmware_params().get("EKF_TILT", math.nan))
    assert RunSpec(plant_model="6dof").firmware_params()["EKF_TILT"] == 1.0
