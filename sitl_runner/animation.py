"""Runs recorded for animation: an in-process run whose ground station keeps a .tlog on the
simulated clock, and the experiment's one video per look-ahead (``experiment --animate``).

An ordinary in-process run (``run.run_inprocess``) services the vehicle's link only while
the ground station waits, so during the mission no telemetry flows. Here the ground
station pumps once per control period (each pump is one link loop of 20 ms, the control
period at the default 50 Hz), so the link clock advances with the simulated one, and
the streams the drawing needs (SERVO_OUTPUT_RAW, the pose, the guidance state) are asked
for at ``telemetry_hz`` of simulated time: the log then holds the body's pulses at that
rate whatever the speed of the machine. The ground-station half is ``run.fly_mission``, as
in every run; the plant's truth is written beside the log (``truth.csv``, the columns of
dolphin-plant's truth log), so ``dolphin-gcs animate RUN_DIR`` can draw the true track.
"""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from groundstation.client import GcsError, VehicleClient
from groundstation.link import MavMessage, mavlink
from groundstation.tlog import TlogWriter
from groundstation.web.live import PAGE_STREAMS
from sitl_runner.experiment import ExperimentSettings, grid_specs
from sitl_runner.inprocess import InMemoryTransport, InProcessSim
from sitl_runner.progress import Progress
from sitl_runner.run import RunSpec, fly_mission

LOG_EPOCH_S = 1_700_000_000.0  # the log's stamps: this UNIX time + the simulated link clock
TLOG_NAME = "gcs.tlog"
TRUTH_NAME = "truth.csv"


class _LoggedTransport:
    """The in-memory ground-station link, every packet both ways written to a .tlog."""

    def __init__(self, inner: InMemoryTransport, tlog: TlogWriter) -> None:
        self.inner = inner
        self.tlog = tlog

    def send(self, msg: MavMessage) -> None:
        self.inner.send(msg)
        self.tlog.hook(self.inner.sent_packets[-1], "tx")

    def recv(self, timeout_s: float) -> MavMessage | None:
        msg = self.inner.recv(timeout_s)
        if msg is not None:
            self.tlog.hook(bytes(msg.get_msgbuf()), "rx")
        return msg


def record_inprocess(spec: RunSpec, run_dir: Path, telemetry_hz: float = 20.0) -> Path:
    """Fly ``spec`` in-process with a logging ground station; the run directory (module
    docstring) with ``gcs.tlog`` and ``truth.csv``."""
    run_dir.mkdir(parents=True, exist_ok=True)
    sim = InProcessSim(spec.scenario(), spec.firmware_params())
    sim.exchange()
    period_s = sim.plant.config.control_period_s
    with TlogWriter(run_dir / TLOG_NAME, clock=lambda: LOG_EPOCH_S + sim.link_clock_s) as tlog:
        link = _LoggedTransport(InMemoryTransport(sim), tlog)
        client = VehicleClient(link, clock=lambda: sim.link_clock_s)
        client.wait_heartbeat(5.0)
        with contextlib.suppress(GcsError):
            client.param_list()  # the body's geometry and servo mapping, into the log
        for msg_id in PAGE_STREAMS:
            client.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / telemetry_hz)
        fly_mission(spec, client)
        controller = sim.vehicle.controller
        while (
            controller.mission_completed_usec is None
            and sim.sim_s + period_s < spec.timeout_s - 1e-9
        ):
            sim.advance()
            client.pump(0.0)  # one link loop per control period (InMemoryTransport.recv)
        for _ in range(25):  # half a second more: the moment it ended
            sim.advance()
            client.pump(0.0)
    _write_truth(run_dir / TRUTH_NAME, sim.truth)
    return run_dir


def _write_truth(path: Path, rows: list[tuple[int, float, float, float]]) -> None:
    with path.open("w") as handle:
        handle.write("time_usec,x_m,y_m,psi_rad\n")
        handle.writelines(f"{t},{x!r},{y!r},{psi!r}\n" for t, x, y, psi in rows)


def animated_runs(settings: ExperimentSettings) -> list[RunSpec]:
    """The runs ``experiment --animate`` films: ALOS with amplitude control (the paper's
    proposed method), seed 0, on the full plant model (else the first of ``settings``) and the
    first current, one per look-ahead — runs of the Fig. 8 plots, with the experiment's
    steering and parameters."""
    models = settings.plant_models
    model = "full" if "full" in models else models[0]
    current = settings.cross_currents_mps[0]
    return [
        spec
        for spec in grid_specs(replace(settings, seeds=1))
        if spec.guidance == "alos"
        and spec.amp_control
        and spec.plant_model == model
        and spec.current_n_mps == (0.0, current)
    ]


def animate_experiment(
    out_dir: Path, specs: Sequence[RunSpec], speed: float = 4.0, fps: int = 20
) -> list[Path]:
    """One video per run of ``specs`` (``animated_runs``): each recorded in
    ``out_dir/run_<Δ>L/`` and rendered to ``out_dir/anim_<Δ>L.mp4`` at ``speed`` × its own
    pace (the ~80 s mission in ~20 s)."""
    from groundstation.animate import render, run_source

    videos = []
    for spec in specs:
        lookahead = spec.lookahead_L
        run_dir = record_inprocess(spec, out_dir / f"run_{lookahead}L")
        video = out_dir / f"anim_{lookahead}L.mp4"
        bar: dict[str, Any] = {}

        def progress(done: int, total: int, bar: dict[str, Any] = bar, name: str = video.name):
            if "p" not in bar:
                bar["p"] = Progress(total, f"rendering {name}")
            bar["p"].advance(done - bar["p"].done)

        render(
            run_source(run_dir), video, fps=fps, speed=speed, title=spec.label(), progress=progress
        )
        videos.append(video)
    return videos
