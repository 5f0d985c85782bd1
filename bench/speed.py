"""Speed of the paper's mission: real-time factors, the time split of one control step, and
the per-call costs of the firmware's tick and the plant's step.

    rtf_inprocess         firmware and plant objects stepped by one loop (``run_inprocess``),
                          the whole run: set-up, upload, mission to its last waypoint
    rtf_lockstep_zenoh    dolphin-fw and dolphin-plant over Zenoh lockstep
                          (``run_processes``), process start-up included
    rtf_lockstep_zenoh_loop   the same run from the release at t = 0 to the end: the loop alone
    step_split_*_us       one lockstep control step of that loop, split into the plant (the
                          plant process's own work: physics, sensors, encoding, truth log,
                          publishing), the firmware (its control loop's work: the tick,
                          encoding and publishing the answer) and transport (the rest: Zenoh
                          both ways, the firmware's decoding and waking up)
    step_cpu_*_us         CPU time per lockstep step of the plant and of the firmware process,
                          every thread (Zenoh's own included): unlike the split, it does not
                          grow when other work on the machine takes the cores;
                          step_cpu_*_main_us the same of each process's main thread alone
    tick_us_p50/p99/max   one full control tick (estimator, guidance, mapping, CPG, servos,
                          and encoding the answer), as the firmware's scheduler times it,
                          against the 20 ms period (``tick_period_fraction_p99``)
    plant_step_us_p50/p99 one 20 ms plant step (three RK4 substeps; compiled, loaded from
                          numba's cache: sitl_plant/compiled.py)
    plant_compile_s       compiling the plant from nothing (`python -m sitl_plant.compile`
                          into an empty cache, in a process of its own; once, not repeated)
    plant_cache_load_s    the same command with that cache in place: what a process pays to
                          load the compiled plant (interpreter start and imports excluded)
    ekf_us_p50/p99        the EKF's share of a tick: one predict and that frame's updates
    tick_policy_us_p50/p99   the tick flying the shipped learned look-ahead
                          (``LOS_DELTA_MODE`` 2, docs/gym/lookahead-policy.npz): the policy
                          decides every 25th tick, so p99 holds the deciding ticks
    policy_decision_us_p50   one decision: the observation and the MLP's forward pass
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.common import CONTROL_PERIOD_US, SPEC, Figures
from firmware_py.messages import NavState, SensorFrame
from sitl_runner.run import run_inprocess, run_processes


def rtf_inprocess(repeat: int) -> Figures:
    figures = Figures()
    rtf = []
    for _ in range(repeat):
        r = run_inprocess(SPEC)
        if not r.completed:
            raise AssertionError("the benchmark mission must complete")
        rtf.append(r.rtf)
    figures.add("rtf_inprocess", rtf)
    return figures


def lockstep(repeat: int) -> Figures:
    figures = Figures()
    rows = []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            r = run_processes(SPEC, Path(tmp))
            plant = json.loads((Path(tmp) / "plant-stats.json").read_text())
            fw = json.loads((Path(tmp) / "fw-stats.json").read_text())
        if not r.completed:
            raise AssertionError(f"the lockstep mission must complete: {plant}")
        steps = int(plant["steps"])
        step_us = float(plant["stepping_wall_s"]) / steps * 1e6
        plant_us = (float(plant["stepping_wall_s"]) - float(plant["waiting_s"])) / steps * 1e6
        fw_us = float(fw["control_loop"]["work_us_mean"])
        rows.append(
            {
                "rtf_lockstep_zenoh": r.rtf,
                "rtf_lockstep_zenoh_loop": float(plant["sim_s"]) / float(plant["stepping_wall_s"]),
                "step_split_total_us": step_us,
                "step_split_plant_us": plant_us,
                "step_split_plant_physics_us": float(plant["step_us_mean"]),
                "step_split_firmware_us": fw_us,
                "step_split_transport_us": step_us - plant_us - fw_us,
                # CPU time per step of each process, all its threads (Zenoh's included):
                # what the step costs whatever else the machine runs
                "step_cpu_plant_us": float(plant["stepping_cpu_s"]) / steps * 1e6,
                "step_cpu_firmware_us": float(fw["loop_cpu_s"]) / steps * 1e6,
                # of which the main thread (decode, tick, encode, publish; the link loop):
                # the rest is Zenoh's threads and the flight log's writer
                "step_cpu_plant_main_us": float(plant["stepping_main_cpu_s"]) / steps * 1e6,
                "step_cpu_firmware_main_us": float(fw["loop_main_cpu_s"]) / steps * 1e6,
                # a frame resent after 0.2 s without an answer (a stalled process on a busy
                # machine): lockstep stays deterministic, but the run's time includes the wait
                "lockstep_frames_dropped": float(r.frames_dropped),
            }
        )
    figures.add_repeats(rows)
    return figures


def tick_and_step_costs(policy_file: Path | None = None) -> dict[str, float]:
    """Per-call costs over one in-process mission: the control task's own timing (the
    scheduler measures every run of it) and the wall time of each plant step; with
    ``policy_file`` the firmware flies that learned look-ahead."""
    from dataclasses import replace

    from firmware_py.learned.mlp import load_policy
    from groundstation.client import VehicleClient
    from sitl_runner.inprocess import InMemoryTransport, InProcessSim
    from sitl_runner.run import fly_mission

    spec = replace(SPEC, policy_file=policy_file)
    policy = load_policy(policy_file) if policy_file is not None else None
    sim = InProcessSim(spec.scenario(), spec.firmware_params(), policy=policy)
    sim.exchange()
    fly_mission(spec, VehicleClient(InMemoryTransport(sim)))
    controller = sim.vehicle.controller
    ekf_ns: list[int] = []
    update = controller.estimator.update

    def timed_update(frame: SensorFrame, dt_s: float) -> NavState:
        t0 = time.perf_counter_ns()  # one predict + the updates of this frame
        out = update(frame, dt_s)
        ekf_ns.append(time.perf_counter_ns() - t0)
        return out

    controller.estimator.update = timed_update  # type: ignore[method-assign]
    while controller.mission_completed_usec is None and sim.sim_s < spec.timeout_s:
        sim.advance()
    tick = sim.vehicle.control.stats["control"].time
    steps = np.array(sim.step_ns) / 1000.0
    ekf = np.array(ekf_ns) / 1000.0
    return {
        "tick_us_p50": tick.percentile(50),
        "tick_us_p99": tick.percentile(99),
        "tick_us_max": float(tick.max_us),
        "tick_period_fraction_p99": tick.percentile(99) / CONTROL_PERIOD_US,
        "plant_step_us_p50": float(np.percentile(steps, 50)),
        "plant_step_us_p99": float(np.percentile(steps, 99)),
        "ekf_us_p50": float(np.percentile(ekf, 50)),
        "ekf_us_p99": float(np.percentile(ekf, 99)),
        "ticks": float(tick.count),
    }


SHIPPED_POLICY = Path(__file__).resolve().parent.parent / "docs" / "gym" / "lookahead-policy.npz"


def policy_costs(policy_file: Path = SHIPPED_POLICY) -> dict[str, float]:
    """The tick flying a learned look-ahead, and one decision's cost (the observation and
    the MLP's forward pass) timed alone, 500 times, on a state of the paper's mission."""
    from firmware_py.guidance.los import GuidanceOutput
    from firmware_py.guidance.path import WaypointPath, sine_path
    from firmware_py.learned.mlp import load_policy
    from firmware_py.learned.observation import lookahead_observation

    flown = tick_and_step_costs(policy_file)
    policy = load_policy(policy_file)
    nav = NavState(0, 1.0, 1.0, 0.1, 0.2, True, 0.2, 0.01)
    path = WaypointPath(sine_path(0.5, 3, 10.0, 31))
    guidance = GuidanceOutput(0.1, 0.05, 0.2, 0, 0.0, 0.01, (), False)
    times = []
    for _ in range(500):
        t0 = time.perf_counter_ns()
        policy.act(lookahead_observation(nav, 0.1, guidance, path, 0.758))
        times.append(time.perf_counter_ns() - t0)
    return {
        "tick_policy_us_p50": flown["tick_us_p50"],
        "tick_policy_us_p99": flown["tick_us_p99"],
        "policy_decision_us_p50": float(np.percentile(times, 50)) / 1000.0,
    }


def costs(repeat: int) -> Figures:
    figures = Figures()
    figures.add_repeats([tick_and_step_costs() for _ in range(repeat)])
    if SHIPPED_POLICY.exists():
        figures.add_repeats([policy_costs() for _ in range(repeat)])
    return figures


def plant_compile() -> Figures:
    """Compile time of the plant from an empty cache, and the load time from a full one."""
    figures = Figures()
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": tmp}  # sitl_plant/compiled.py caches below it
        seconds = []
        for _ in range(2):  # compile, then load what was compiled
            out = Path(tmp) / "compile.json"
            cmd = [sys.executable, "-m", "sitl_plant.compile", "--json", str(out)]
            subprocess.run(cmd, env=env, check=True, capture_output=True)
            seconds.append(float(json.loads(out.read_text())["compile_s"]))
    figures.add("plant_compile_s", seconds[:1], "once, into an empty cache")
    figures.add("plant_cache_load_s", seconds[1:], "once, from the cache the compile wrote")
    return figures
