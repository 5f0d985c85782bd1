"""make bench: how fast the simulator and the controller run, as JSON.

Each figure is measured ``--repeat`` times; the JSON holds the median and the spread
(min, max) and names the machine. These are measurements, never pass/fail: CI does not run
them. Figures (simulated seconds per wall second = real-time factor, RTF):

    rtf_inprocess         the paper's mission, firmware and plant in one process
    rtf_lockstep_zenoh    the same mission, dolphin-fw and dolphin-plant over Zenoh lockstep
    tick_us_p50/p99/max   one full control tick (estimator, guidance, mapping, CPG, servos,
                          and encoding the answer), as the firmware's scheduler times it
    plant_step_us_p50/p99 one 20 ms plant step
    ekf_us_p50/p99        the EKF's share of a tick: one predict and that frame's updates
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from firmware_py.messages import NavState, SensorFrame
from groundstation.sitl_run import RunSpec, run_inprocess, run_processes

SPEC = RunSpec(guidance="alos", lookahead_L=1.75, amp_control=True, feedback="ekf", seed=0)


def machine() -> dict[str, Any]:
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "processor": platform.processor() or platform.machine(),
    }


def spread(values: list[float]) -> dict[str, float]:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def tick_and_step_costs() -> dict[str, float]:
    """Per-call costs over one in-process mission: the control task's own timing (the
    scheduler measures every run of it) and the wall time of each plant step."""
    from groundstation.client import VehicleClient
    from groundstation.inprocess import InMemoryTransport, InProcessSim
    from groundstation.sitl_run import fly_mission

    sim = InProcessSim(SPEC.scenario(), SPEC.firmware_params())
    sim.exchange()
    fly_mission(SPEC, VehicleClient(InMemoryTransport(sim)))
    controller = sim.vehicle.controller
    ekf_ns: list[int] = []
    update = controller.estimator.update

    def timed_update(frame: SensorFrame, dt_s: float) -> NavState:
        t0 = time.perf_counter_ns()  # one predict + the updates of this frame
        out = update(frame, dt_s)
        ekf_ns.append(time.perf_counter_ns() - t0)
        return out

    controller.estimator.update = timed_update  # type: ignore[method-assign]
    while controller.mission_completed_usec is None and sim.sim_s < SPEC.timeout_s:
        sim.advance()
    tick = sim.vehicle.control.stats["control"].time
    steps = np.array(sim.step_ns) / 1000.0
    ekf = np.array(ekf_ns) / 1000.0
    return {
        "tick_us_p50": tick.percentile(50),
        "tick_us_p99": tick.percentile(99),
        "tick_us_max": float(tick.max_us),
        "plant_step_us_p50": float(np.percentile(steps, 50)),
        "plant_step_us_p99": float(np.percentile(steps, 99)),
        "ekf_us_p50": float(np.percentile(ekf, 50)),
        "ekf_us_p99": float(np.percentile(ekf, 99)),
        "ticks": tick.count,
    }


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.run", description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("bench/results.json"))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    results: dict[str, Any] = {"machine": machine(), "spec": SPEC.label()}
    rtf_in = []
    for _ in range(args.repeat):
        r = run_inprocess(SPEC)
        assert r.completed, "the benchmark mission must complete"
        rtf_in.append(r.rtf)
    results["rtf_inprocess"] = spread(rtf_in)
    rtf_z = []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as tmp:
            r = run_processes(SPEC, Path(tmp))
        assert r.completed and r.frames_dropped == 0
        rtf_z.append(r.rtf)
    results["rtf_lockstep_zenoh"] = spread(rtf_z)
    costs = [tick_and_step_costs() for _ in range(args.repeat)]
    for key in costs[0]:
        results[key] = spread([c[key] for c in costs])
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1) + "\n")
    for key, value in results.items():
        print(f"{key}: {value}")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
