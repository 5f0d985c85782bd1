"""Transport must not change physics: the same mission and seed give bit-identical truth
in-process (one loop, no transport) and over Zenoh lockstep between the two processes."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from firmware_py.comms.geo import Home
from groundstation.mission import waypoints_from_ned, write_wpl
from sitl_runner.run import RunSpec, run_inprocess, run_processes

HOME = Home(47.397742, 8.545594, 488.0)  # the firmware's default home parameters


def test_inprocess_and_zenoh_lockstep_trajectories_are_identical(tmp_path) -> None:
    spec = RunSpec(seed=7, feedback="ekf", guidance="alos", timeout_s=25.0)
    over_zenoh = run_processes(spec, tmp_path / "zenoh")
    in_process = run_inprocess(spec)
    assert over_zenoh.transport == "zenoh-lockstep" and in_process.transport == "inprocess"
    assert over_zenoh.samples == in_process.samples > 1000
    assert np.array_equal(over_zenoh.path_xy, in_process.path_xy)
    assert np.array_equal(over_zenoh.track_xy, in_process.track_xy)
    assert over_zenoh.rmse_m == in_process.rmse_m
    assert over_zenoh.est_rmse_m == in_process.est_rmse_m
    assert over_zenoh.frames_dropped == 0


def test_another_seed_changes_the_noise_and_therefore_the_track() -> None:
    a = run_inprocess(RunSpec(seed=1, timeout_s=10.0))
    b = run_inprocess(RunSpec(seed=2, timeout_s=10.0))
    again = run_inprocess(RunSpec(seed=1, timeout_s=10.0))
    assert np.array_equal(a.track_xy, again.track_xy)
    assert not np.array_equal(a.track_xy, b.track_xy)


# -- as a user runs it: the CLI, several times, with the other core busy (issue 14, 11–12) --
# The only fields allowed to differ between runs: the wall clock's (``overruns`` counts ticks
# whose work took longer than a period of wall time, 2 in one run beside a busy core).
VARYING = {"wall_s", "rtf", "transport", "overruns"}


def _cli_run(tmp_path: Path, name: str, *args: str) -> dict[str, Any]:
    out = tmp_path / f"{name}.json"
    cmd = [sys.executable, "-m", "sitl_runner.cli", "run", *args, "--json", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    body: dict[str, Any] = json.loads(out.read_text())
    return {k: v for k, v in body.items() if k not in VARYING}


@contextmanager
def busy_other_core() -> Iterator[None]:
    """A process spinning on the CPU, as another user's simulation would."""
    spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        yield
    finally:
        spinner.kill()
        spinner.wait()


def test_the_cli_reproduces_a_seed_over_zenoh_under_load_as_in_process(tmp_path: Path) -> None:
    # A mission file in the default two-process mode (item 12: its arm used to come before
    # the firmware had an estimate), flown to its end (item 11: sim_s used to run on until
    # the launcher noticed the end on the wall clock), three times with the other core busy.
    mission = tmp_path / "line.waypoints"
    write_wpl(mission, waypoints_from_ned(HOME, [(1.0, 1.0), (2.0, 1.1), (3.0, 1.0)]))
    args = ("--mission", str(mission), "--seed", "42", "--feedback", "ekf", "--timeout", "60")
    reference = _cli_run(tmp_path, "inprocess", *args, "--inprocess")
    assert reference["completed"] and reference["samples"] > 500
    with busy_other_core():
        runs = [_cli_run(tmp_path, f"zenoh{i}", *args) for i in range(3)]
    for run in runs:
        assert run == reference


def test_another_loop_rate_is_applied_to_plant_and_firmware_alike(tmp_path: Path) -> None:
    # Issue 14 item 9: SCHED_LOOP_HZ was sized before the --param overrides and the plant's
    # period was fixed at 20 ms; now both run at the rate asked, and the run is the same
    # in-process and over Zenoh.
    spec = RunSpec(seed=3, timeout_s=6.0, params=(("SCHED_LOOP_HZ", 25.0),))
    over_zenoh = run_processes(spec, tmp_path / "zenoh")
    in_process = run_inprocess(spec)
    fw = json.loads((tmp_path / "zenoh" / "fw-stats.json").read_text())
    assert fw["frames"]["missed"] == 0 and fw["control_loop"]["loops"] > 0
    assert over_zenoh.samples == in_process.samples > 100
    assert np.array_equal(over_zenoh.track_xy, in_process.track_xy)
    truth = np.loadtxt(tmp_path / "zenoh" / "truth.csv", delimiter=",", skiprows=1, ndmin=2)
    assert set(np.diff(truth[:, 0]).astype(int)) == {40_000}  # 25 Hz frames


def test_a_learned_lookahead_flies_the_same_in_process_and_over_zenoh(tmp_path: Path) -> None:
    # dolphin-sitl run --policy FILE: the firmware loads the weight file in both (dolphin-fw
    # --policy over Zenoh), flies it (LOS_DELTA_MODE 2), and transport changes nothing.
    from tests.gym.test_learning_envs import random_policy_file

    policy = random_policy_file(tmp_path / "lookahead-policy.npz", seed=2)
    spec = RunSpec(seed=4, timeout_s=20.0, policy_file=policy)
    assert spec.firmware_params()["LOS_DELTA_MODE"] == 2.0
    over_zenoh = run_processes(spec, tmp_path / "zenoh")
    in_process = run_inprocess(spec)
    fixed = run_inprocess(RunSpec(seed=4, timeout_s=20.0))
    assert over_zenoh.samples == in_process.samples > 500
    assert np.array_equal(over_zenoh.track_xy, in_process.track_xy)
    assert over_zenoh.rmse_m == in_process.rmse_m
    assert not np.array_equal(in_process.track_xy, fixed.track_xy[: len(in_process.track_xy)])
