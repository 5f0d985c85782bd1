"""Runs recorded for animation, and the experiment's videos (``--animate``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from groundstation.web.replay import load_replay
from sitl_runner.animation import animate_experiment, animated_runs, record_inprocess
from sitl_runner.cli import build_parser
from sitl_runner.experiment import LOOKAHEADS_L, ExperimentSettings
from sitl_runner.run import RunSpec, run_inprocess


def test_a_recorded_run_is_the_plain_run_with_telemetry_on_the_simulated_clock(
    tmp_path: Path,
) -> None:
    spec = RunSpec(timeout_s=12.0)
    run_dir = record_inprocess(spec, tmp_path / "run")
    truth = np.genfromtxt(run_dir / "truth.csv", delimiter=",", names=True)
    plain = run_inprocess(spec)
    # pumping the link every period changes nothing in the physics: the same true track
    track = np.column_stack((truth["x_m"], truth["y_m"]))
    n = len(plain.track_xy)
    gaps = [float(np.abs(track[k : k + n] - plain.track_xy).max()) for k in range(20)]
    # the same track, to rounding: the plain run's window, one frame in (the frame the
    # recording ground station's first exchange adds)
    assert min(gaps) < 1e-3, gaps
    replay = load_replay(run_dir / "gcs.tlog", rate_hz=20.0)
    servo = [f for f in replay.frames if f["mode"] == "AUTO" and f["pwm_us"] is not None]
    pulses = {tuple(f["pwm_us"]) for f in servo}
    seconds = servo[-1]["t_s"] - servo[0]["t_s"]
    assert seconds > 10.0 and len(pulses) / seconds > 15.0  # new pulses at > 15 Hz of sim time
    assert replay.frames[-1]["geometry_source"] == "vehicle"


def test_experiment_animate_writes_one_video_per_lookahead(tmp_path: Path) -> None:
    args = build_parser().parse_args(["experiment", "--out", str(tmp_path), "--animate"])
    assert args.animate is True
    specs = animated_runs(ExperimentSettings(feedback="truth", timeout_s=8.0))
    assert [(s.lookahead_L, s.guidance, s.amp_control, s.seed) for s in specs] == [
        (d, "alos", True, 0) for d in LOOKAHEADS_L
    ]
    assert {(s.plant_model, s.current_n_mps) for s in specs} == {("full", (0.0, 0.0))}
    videos = animate_experiment(tmp_path, specs[1:2], speed=8.0, fps=5)
    assert videos == [tmp_path / "anim_1.75L.mp4"]
    assert videos[0].read_bytes()[4:8] == b"ftyp"
    assert (tmp_path / "run_1.75L" / "gcs.tlog").stat().st_size > 0
    assert (tmp_path / "run_1.75L" / "truth.csv").is_file()
