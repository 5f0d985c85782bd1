"""Another robot is a file away: the fish and the eel fly the paper's mission in their own
body lengths, in-process and over Zenoh alike; the firmware and the plant take their frames
from the same file; a bad file stops every command before it starts (issue 24)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import vehicles
from firmware_py.config import new_param_store
from firmware_py.frame import Frame
from firmware_py.guidance.path import paper_path_for, sine_path
from sitl_plant.plant import PlantConfig
from sitl_plant.scenario import Scenario
from sitl_runner.run import RunSpec, run_inprocess, run_processes

POOL = (0.0, 15.0, 0.0, 2.0)  # x min, max; y min, max [m] (the fence's defaults)


@pytest.mark.parametrize("name", vehicles.shipped())
def test_the_papers_path_in_body_lengths_fits_the_pool(name: str) -> None:
    v = vehicles.load(name)
    amplitude, length = paper_path_for(v.length_m)
    assert amplitude / v.length_m == pytest.approx(0.5 / 0.758)
    start = Scenario(vehicle=name)
    path = sine_path(amplitude, 3, length, 31, start.x_m, start.y_m, 0.0)
    x, y = path[:, 0], path[:, 1]
    # the body's half-width and the nose's reach stay inside, with the tail behind the start
    half = 0.5 * v.hull.width_m
    assert POOL[0] < start.x_m - (v.length_m - v.sensors.gps_antenna_station_m)
    assert x.max() + v.sensors.gps_antenna_station_m < POOL[1] - 0.5
    assert POOL[2] + 0.3 < y.min() - half and y.max() + half < POOL[3] - 0.3


@pytest.mark.parametrize("name", ["fish", "eel"])
def test_the_firmware_and_the_plant_take_their_frames_from_the_file(name: str) -> None:
    v = vehicles.load(name)
    frame = Frame.from_vehicle(v)
    params = new_param_store(frame).values()
    plant = PlantConfig.from_vehicle(v)
    assert frame.n_joints == plant.n_joints == v.n_joints == int(params["VEH_NJOINT"])
    assert params["VEH_LENGTH"] == v.length_m and params["SCHED_LOOP_HZ"] == frame.loop_hz
    assert [params[f"CPG_AMP{j}"] for j in frame.gait_numbers] == list(v.gait.amplitude_deg)
    assert plant.control_period_s == pytest.approx(1.0 / v.control.control_rate_hz)
    assert not any(f"SRV{c}_TRIM" in params for c in range(v.n_joints + 1, 17))
    # the structure is the file's, not a setting
    store = new_param_store(frame)
    assert not store.set("VEH_N_BODY", frame.n_body + 1).ok
    assert not store.set("VEH_J1_CH", 16).ok


@pytest.mark.parametrize("name", ["fish", "eel"])
def test_each_completes_the_papers_mission_scaled_to_it_in_process(name: str) -> None:
    result = run_inprocess(RunSpec(vehicle=name, seed=0, timeout_s=200.0))
    length = vehicles.load(name).length_m
    assert result.completed, result.summary()
    assert result.wall_contacts == 0
    # the scored path is the paper's in this vehicle's lengths
    base = np.linalg.norm(result.path_xy[-1] - result.path_xy[0])  # (its items in 1e-7°)
    assert base == pytest.approx(paper_path_for(length)[1], abs=0.02)
    assert math.isfinite(result.rmse_m) and result.rmse_m < 0.5 * length


@pytest.mark.parametrize("name", ["fish", "eel"])
def test_in_process_and_over_zenoh_are_bit_identical(name: str, tmp_path: Path) -> None:
    spec = RunSpec(vehicle=name, seed=3, timeout_s=6.0)  # the first seconds of the mission
    over_zenoh = run_processes(spec, tmp_path / "zenoh")
    in_process = run_inprocess(spec)
    assert over_zenoh.samples == in_process.samples > 200
    assert np.array_equal(over_zenoh.track_xy, in_process.track_xy)
    assert over_zenoh.rmse_m == in_process.rmse_m
    assert over_zenoh.frames_dropped == 0


BAD = '[vehicle]\nname = "x"\nlength_mm = 758\n'


@pytest.mark.parametrize(
    "command",
    [
        ["-m", "sitl_plant.cli", "validate", "--vehicle", "{bad}"],
        ["-m", "sitl_plant.cli", "run", "--vehicle", "{bad}"],
        ["-m", "firmware_py.app.main", "--vehicle", "{bad}"],
        ["-m", "sitl_runner.cli", "run", "--inprocess", "--vehicle", "{bad}"],
        ["-m", "sitl_runner.cli", "experiment", "--out", "{tmp}/x", "--vehicles", "dolphin,{bad}"],
    ],
)
def test_a_bad_vehicle_file_stops_every_command_before_it_starts(
    command: list[str], tmp_path: Path
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD)
    argv = [a.replace("{tmp}", str(tmp_path)).replace("{bad}", str(bad)) for a in command]
    done = subprocess.run([sys.executable, *argv], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stdout + done.stderr
    assert "vehicle.length_mm: wrong unit" in done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "x").exists()  # nothing started, nothing written


def test_the_gymnasium_environments_take_a_vehicle() -> None:
    import gymnasium as gym

    import robodolphin_gym  # noqa: F401  (registers the environments)
    from robodolphin_gym.envs import GaitEnv

    eel = vehicles.load("eel")
    assert GaitEnv(vehicle="eel").action_space.shape == (2 * len(eel.gait.joints),)
    env = gym.make("robodolphin/PathFollow-v1", vehicle="fish", path="sine", time_limit_s=2.0)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    episode = env.unwrapped.episode  # type: ignore[attr-defined]
    base = np.linalg.norm(episode.path_xy[-1] - episode.path_xy[0])
    assert base == pytest.approx(paper_path_for(0.255)[1], abs=0.02)  # the fish's lengths
    for _ in range(3):
        obs, reward, _, _, _ = env.step(env.action_space.sample() * 0.0)
        assert math.isfinite(reward)
    env.close()
