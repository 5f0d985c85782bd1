"""Transport must not change physics: the same mission and seed give bit-identical truth
in-process (one loop, no transport) and over Zenoh lockstep between the two processes."""

from __future__ import annotations

import numpy as np

from sitl_runner.run import RunSpec, run_inprocess, run_processes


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
