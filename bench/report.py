"""The Markdown table of ``bench/results.json`` for the README's Benchmarks section."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from bench.common import machine_label
from bench.ratios import RATIO_ROWS


def _fmt(value: Any, digits: int = 0) -> str:
    if not isinstance(value, int | float) or not math.isfinite(value):
        return "–"
    return f"{value:,.{digits}f}"


def markdown(r: dict[str, Any]) -> str:
    """One row per figure: the median of the repeats, and its range where it was repeated."""

    def v(key: str, digits: int = 0) -> str:
        if r.get(f"{key}_reason"):
            return "not measured¹"
        return _fmt(r.get(key), digits)

    def rng(key: str, digits: int = 0) -> str:
        spread = r.get(f"{key}_spread")
        if not spread or spread.get("n", 1) < 2:
            return v(key, digits)
        return f"{v(key, digits)} ({_fmt(spread['min'], digits)}–{_fmt(spread['max'], digits)})"

    rows: list[tuple[str, Callable[[], str]]] = [
        ("real-time factor, in-process (the paper's mission)", lambda: rng("rtf_inprocess", 1)),
        (
            "real-time factor, two processes over Zenoh lockstep (start-up included; loop alone)",
            lambda: f"{rng('rtf_lockstep_zenoh', 1)}; {v('rtf_lockstep_zenoh_loop', 1)}",
        ),
        (
            "real time: largest steady speed-up (measured real-time factor there)",
            lambda: f"×{v('rtf_realtime_steady', 1)} ({v('rtf_realtime', 2)})",
        ),
        (
            "one lockstep step: plant + firmware + transport",
            lambda: (
                f"{v('step_split_total_us')} µs = {v('step_split_plant_us')} + "
                f"{v('step_split_firmware_us')} + {v('step_split_transport_us')} µs"
            ),
        ),
        (
            "control tick (EKF, guidance, mapping, CPG, servos), p50 / p99 / max",
            lambda: (
                f"{v('tick_us_p50')} / {v('tick_us_p99')} / {v('tick_us_max')} µs of "
                "the 20 ms period"
            ),
        ),
        ("the EKF's part of it, p50 / p99", lambda: f"{v('ekf_us_p50')} / {v('ekf_us_p99')} µs"),
        (
            "plant step (20 ms), p50 / p99",
            lambda: f"{v('plant_step_us_p50')} / {v('plant_step_us_p99')} µs",
        ),
        (
            "plant step on its open-loop gait, p50: dolphin / fish / eel",
            lambda: (
                f"{v('plant_step_gait_us_p50_dolphin')} / {v('plant_step_gait_us_p50_fish')} / "
                f"{v('plant_step_gait_us_p50_eel')} µs"
            ),
        ),
        (
            "the 6-DOF plant step, dolphin's gait, p50: under water / at the surface / planar",
            lambda: (
                f"{v('plant_step_6dof_us')} / {v('plant_step_6dof_surface_us')} / "
                f"{v('plant_step_planar_us')} µs"
            ),
        ),
        (
            "the REMUS 100 step of PythonVehicleSimulator beside ours, one process",
            lambda: f"{v('peer_step_us_p50', 1)} µs against {v('peer_plant_step_us_p50', 1)} µs",
        ),
        (
            "a process ready for its first frame: firmware / plant / sweep worker",
            lambda: (
                f"{v('process_ready_fw_s', 2)} / {v('process_ready_plant_s', 2)} / "
                f"{v('process_ready_worker_s', 2)} s"
            ),
        ),
        (
            "compiling the plant once (empty cache); loading it in each process",
            lambda: f"{v('plant_compile_s', 1)} s; {v('plant_cache_load_s', 2)} s",
        ),
        (
            "50 Hz real-time loop, idle: period deviation p50 / p99 / max; long loops; overruns",
            lambda: (
                f"{v('rt_idle_dev_us_p50')} / {v('rt_idle_dev_us_p99')} / "
                f"{v('rt_idle_dev_us_max')} µs; {v('rt_idle_long_loops')}; {v('rt_idle_overruns')} "
                f"(of {v('rt_idle_loops')} loops)"
            ),
        ),
        (
            "the same with the other core loaded",
            lambda: (
                f"{v('rt_loaded_dev_us_p50')} / {v('rt_loaded_dev_us_p99')} / "
                f"{v('rt_loaded_dev_us_max')} µs; {v('rt_loaded_long_loops')}; "
                f"{v('rt_loaded_overruns')}"
            ),
        ),
        (
            "the paper's 12-run grid: serial / both cores",
            lambda: f"{rng('sweep12_serial_wall_s', 1)} s / {rng('sweep12_wall_s', 1)} s",
        ),
        (
            f"sweep throughput, runs per minute for 12 / 48 / 192 runs "
            f"({v('sweep_scaling_timeout_s')} s missions)",
            lambda: (
                f"{v('sweep_runs_per_min_12')} / {v('sweep_runs_per_min_48')} / "
                f"{v('sweep_runs_per_min_192')}"
            ),
        ),
        (
            "mission upload over UDP, 10 / 100 / 1000 waypoints",
            lambda: f"{v('upload10_s', 3)} / {v('upload100_s', 3)} / {v('upload1000_s', 3)} s",
        ),
        (
            f"peak resident memory over {v('memory_run_sim_s')} simulated s: firmware / plant",
            lambda: f"{v('rss_fw_peak_mb', 1)} / {v('rss_plant_peak_mb', 1)} MB",
        ),
        (
            "resident memory growth over that run (after 10 % warm-up): firmware / plant",
            lambda: f"{v('rss_fw_growth_mb', 2)} / {v('rss_plant_growth_mb', 2)} MB",
        ),
        (
            "Gymnasium PathFollow-v1 steps per second (0.5 s each): one env / one per core",
            lambda: f"{rng('gym_steps_per_s')} / {rng('gym_vec_steps_per_s')}",
        ),
        (
            "vectorised ÷ alone; workers busy; at the barrier; CPU per step alone / in a "
            "worker; a perfectly parallel job's scaling then",
            lambda: (
                f"{v('gym_vec_scaling', 2)}; {v('gym_vec_worker_busy', 2)}; "
                f"{v('gym_vec_barrier', 2)}; {v('gym_cpu_ms_per_step', 1)} / "
                f"{v('gym_vec_cpu_ms_per_step', 1)} ms; {v('gym_vec_yardstick', 2)}"
            ),
        ),
        (
            "control tick flying the learned look-ahead, p50 / p99; one decision",
            lambda: (
                f"{v('tick_policy_us_p50')} / {v('tick_policy_us_p99')} µs; "
                f"{v('policy_decision_us_p50')} µs"
            ),
        ),
    ]
    m = r.get("machine", {})
    lines = [
        f"Measured by `make bench` on {machine_label(m) if m else 'an unnamed machine'}; "
        f"medians of {r.get('repeat', '?')} (range in brackets).",
        "",
        "| figure | value |",
        "|---|---|",
    ]
    lines += [f"| {name} | {cell()} |" for name, cell in rows]
    lines += ["", *ratio_table(r, v)]
    unmeasured = sorted(k.removesuffix("_reason") for k in r if k.endswith("_reason"))
    if unmeasured:
        lines += ["", "¹ not measured:"]
        lines += [f"* `{key}`: {r[f'{key}_reason']}" for key in unmeasured]
    return "\n".join(lines) + "\n"


def ratio_table(r: dict[str, Any], v: Callable[[str, int], str]) -> list[str]:
    """Issue 29's ratios, each with its goal and the absolute figures it comes from, and the
    load average before each section."""
    lines = [
        "| ratio | value | goal | from |",
        "|---|---|---|---|",
    ]
    for key, label, goal, inputs in RATIO_ROWS:
        beside = ", ".join(f"{name} {v(name, _digits(name))}" for name in inputs)
        lines.append(f"| {label} (`{key}`) | {v(key, 2)} | {goal} | {beside} |")
    loads = r.get("load_avg") or {}
    if loads:
        parts = [f"{name} {_fmt(values[0], 1)}" for name, values in loads.items() if values]
        lines += ["", "Load average (1 min) before each section: " + ", ".join(parts) + "."]
    return lines


def _digits(key: str) -> int:
    if key.startswith("process_ready") or key.endswith(("_busy", "_barrier", "_yardstick")):
        return 2
    return 0 if key.endswith(("_per_s", "_us")) else 1
