"""Where a step's CPU goes: the paper's mission with its parts timed by thread CPU time.

    python -m bench.split inprocess [--runs 3]
    python -m bench.split firmware

``inprocess``: ``run_inprocess``'s loop with the tick, the plant step, the firmware's frame
handling, the sensor model, the HIL codecs and the truth each wrapped by
``time.thread_time_ns``; prints the CPU per step of each (p50 and mean) and the run's
phases (set-up, upload, loop). The first run in a process also loads the compiled plant.

``firmware``: one lockstep mission over Zenoh with dolphin-fw started through this module
(``python -m bench.split --fw-child ARGS``), which wraps the firmware's main-thread parts
(the tick, frame handling, the link loop, waiting, the Zenoh put and callback, the codecs,
the flight log) the same way and writes their totals when the process ends; prints each
per step and per call beside the process's whole and main-thread CPU.

Thread CPU rather than wall time, so that the machine's other work moves the figures
less: read them as shares of one run (docs/performance.md, "Issue 29"). Diagnostics only:
``make bench`` does not run this, and nothing here changes what runs.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from bench.common import CONTROL_PERIOD_US, SPEC

Totals = dict[str, list[int]]  # label → [calls, CPU ns]


def wrap(owner: Any, name: str, totals: Totals, label: str | None = None) -> None:
    """Replace ``owner.name`` by a wrapper adding each call's thread CPU to ``totals``."""
    original: Callable[..., Any] = getattr(owner, name)
    key = label or f"{getattr(owner, '__name__', type(owner).__name__)}.{name}"
    entry = totals.setdefault(key, [0, 0])

    def timed(*args: Any, **kwargs: Any) -> Any:
        t0 = time.thread_time_ns()
        try:
            return original(*args, **kwargs)
        finally:
            entry[0] += 1
            entry[1] += time.thread_time_ns() - t0

    setattr(owner, name, timed)


def inprocess_run() -> None:
    import sitl_runner.inprocess as inprocess
    from groundstation.client import VehicleClient
    from sitl_runner.run import fly_mission

    t0 = time.thread_time()
    sim = inprocess.InProcessSim(SPEC.scenario(), SPEC.firmware_params())
    t_init = time.thread_time()
    sim.exchange()
    fly_mission(SPEC, VehicleClient(inprocess.InMemoryTransport(sim)))
    t_upload = time.thread_time()
    calls: dict[str, list[int]] = {}

    def per_call(owner: Any, name: str, label: str) -> None:
        original: Callable[..., Any] = getattr(owner, name)
        samples = calls.setdefault(label, [])

        def timed(*args: Any, **kwargs: Any) -> Any:
            c0 = time.thread_time_ns()
            try:
                return original(*args, **kwargs)
            finally:
                samples.append(time.thread_time_ns() - c0)

        setattr(owner, name, timed)

    step = inprocess.step
    per_call(inprocess, "step", "plant step")
    per_call(sim.vehicle.controller, "tick", "control tick")
    per_call(sim.vehicle, "on_sensor_payload", "firmware: frame in, tick, answer out")
    per_call(sim.plant, "sample", "plant: sensor model")
    per_call(sim.encoder, "sensors", "plant: HIL encode")
    per_call(sim.plant, "truth", "plant: truth")
    per_call(sim.decoder, "decode", "plant: servo decode")
    per_call(sim, "exchange", "one exchange (all but the step)")
    try:
        controller = sim.vehicle.controller
        period_s = sim.plant.config.control_period_s
        n = 0
        while (
            controller.mission_completed_usec is None
            and sim.sim_s + period_s < SPEC.timeout_s - 1e-9
        ):
            sim.advance()
            n += 1
    finally:
        inprocess.step = step
    t_end = time.thread_time()
    loop_us = (t_end - t_upload) / n * 1e6
    print(
        f"{sim.sim_s:.1f} s simulated, {n} steps: set-up {t_init - t0:.3f} s, frame 0 and "
        f"upload {t_upload - t_init:.3f} s, loop {t_end - t_upload:.3f} s of CPU = "
        f"{loop_us:.1f} µs a step (load {os.getloadavg()[0]:.1f})"
    )
    p50 = {}
    for label, samples in calls.items():
        us = np.array(samples) / 1e3
        p50[label] = float(np.median(us))
        per_step = us.sum() / n
        print(
            f"  {label:38s} p50 {p50[label]:7.1f}  mean {us.mean():7.1f} µs; "
            f"{per_step:7.1f} µs a step ({100 * per_step / loop_us:4.1f} %)"
        )
    bound = CONTROL_PERIOD_US / (p50["control tick"] + p50["plant step"])
    print(f"  loop ÷ the bound of the p50s: {sim.sim_s / (t_end - t_upload) / bound:.2f}")


def firmware_child(argv: list[str]) -> int:
    """dolphin-fw with its main-thread parts timed; totals to $BENCH_SPLIT_OUT at exit."""
    from firmware_py.app import main as fw_main
    from firmware_py.app.flightlog import FlightLog
    from firmware_py.app.vehicle import Vehicle
    from firmware_py.controller import Controller
    from firmware_py.hil import HilDecoder, ServoEncoder
    from mavzenoh.link import FrameLink, RingQueue

    totals: Totals = {}
    for owner, name in (
        (Vehicle, "on_sensor_payload"),
        (Controller, "tick"),
        (HilDecoder, "decode"),
        (ServoEncoder, "encode"),
        (FlightLog, "write"),
        (FrameLink, "send"),
        (Vehicle, "service_link"),
        (Vehicle, "service_gcs_input"),
        (fw_main.InputWait, "wait"),
        (RingQueue, "clear_wakeup"),
        (FrameLink, "recv_nowait"),
        (FrameLink, "_on_sample"),  # in Zenoh's thread
    ):
        wrap(owner, name, totals)
    main_cpu0 = time.thread_time_ns()
    try:
        return fw_main.main(argv)
    finally:
        totals["main thread"] = [1, time.thread_time_ns() - main_cpu0]
        Path(os.environ["BENCH_SPLIT_OUT"]).write_text(json.dumps(totals))


def firmware_run() -> None:
    import sitl_runner.launcher as launcher
    from sitl_runner.run import run_processes

    fw_command = launcher.SitlConfig.fw_command

    def command(config: launcher.SitlConfig) -> list[str]:
        cmd = fw_command(config)  # [python, "-m", "firmware_py.app.main", ...]
        return [cmd[0], "-m", "bench.split", "--fw-child", *cmd[3:]]

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "split.json"
        os.environ["BENCH_SPLIT_OUT"] = str(out)
        repo = str(Path(__file__).resolve().parent.parent)  # bench is not installed
        os.environ["PYTHONPATH"] = os.pathsep.join(
            p for p in (repo, os.environ.get("PYTHONPATH", "")) if p
        )
        launcher.SitlConfig.fw_command = command  # type: ignore[method-assign, assignment]
        try:
            run_processes(SPEC, Path(tmp))
        finally:
            launcher.SitlConfig.fw_command = fw_command  # type: ignore[method-assign]
        totals: Totals = json.loads(out.read_text())
        fw = json.loads((Path(tmp) / "fw-stats.json").read_text())
        plant = json.loads((Path(tmp) / "plant-stats.json").read_text())
    steps = int(plant["steps"])
    print(
        f"{steps} lockstep steps, loop real-time factor "
        f"{float(plant['sim_s']) / float(plant['stepping_wall_s']):.1f}; dolphin-fw CPU "
        f"{float(fw['loop_cpu_s']) / steps * 1e6:.0f} µs a step, its main thread "
        f"{float(fw['loop_main_cpu_s']) / steps * 1e6:.0f} (load {os.getloadavg()[0]:.1f})"
    )
    main_ns = totals["main thread"][1]
    for label, (n, ns) in sorted(totals.items(), key=lambda kv: -kv[1][1]):
        print(
            f"  {label:28s} {n:6d} calls {ns / 1e3 / steps:8.1f} µs a step "
            f"({100 * ns / main_ns:5.1f} % of the main thread), {ns / 1e3 / max(n, 1):7.1f} "
            "µs a call"
        )


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--fw-child"]:
        return firmware_child(argv[1:])
    parser = argparse.ArgumentParser(
        prog="python -m bench.split",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("what", choices=("inprocess", "firmware"))
    parser.add_argument("--runs", type=int, default=3, help="in-process runs (default 3)")
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error("--runs must be ≥ 1")
    if args.what == "inprocess":
        for _ in range(args.runs):
            inprocess_run()
    else:
        firmware_run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
