"""make bench: how fast and how steady the simulator and the controller run, as JSON.

    python -m bench.run [--out bench/results.json] [--repeat 3] [--only SECTION ...] [--quick]

Each figure is measured ``--repeat`` times (the one-hour memory run, the speed-up search
and the sweep scaling once); the JSON holds the median under the figure's name, as a number, and
``<name>_spread`` = {min, max, n} beside it — or, for a figure that could not be measured,
null and ``<name>_reason`` beside it (never a number that was not read) — and names the
machine (``machine``) and its load average before each section (``load_avg``). These are
measurements, never pass/fail: CI does not run them, and only correctness checks inside
them (a mission that must complete, a mission that must come back as it was uploaded) can
fail. Sections, in order:

    speed     plant_compile_s, plant_cache_load_s, rtf_inprocess, rtf_lockstep_zenoh, the
              time split of a lockstep step, tick_us_*, plant_step_us_*, ekf_us_*
                                                                           (bench/speed.py);
              process_ready_s and its parts: firmware, plant, sweep worker (bench/startup.py);
              plant_step_gait_us_p50_<vehicle>: the dolphin's, the fish's, the eel's plant
              step on its open-loop gait, plant_step_6dof_us, six_dof_over_planar_step: the
              6-DOF step beside the planar one (bench/plant_step.py); peer_step_ratio: our
              plant step ÷ PythonVehicleSimulator's REMUS 100 step, one process
                                                                           (bench/peer.py)
    realtime  rt_period_dev_us_* idle and with the other core loaded, and the largest
              steady real-time speed-up                                  (bench/realtime.py)
    sweep     sweep12_wall_s serial and on all cores; runs per minute for 12, 48, 192 runs
              (shortened missions, measured once)                           (bench/sweep.py)
    upload    upload10_s, upload100_s, upload1000_s over UDP loopback       (bench/upload.py)
    memory    rss_growth_mb and the peak resident memory of both processes over one
              simulated hour in lockstep                                   (bench/memory.py)
    gym       gym_steps_per_s, gym_vec_steps_per_s, gym_vec_scaling and where the time goes:
              PathFollow-v1 alone and one copy per core in AsyncVectorEnv     (bench/gym_steps.py)

After the sections, the ratios of issue 29 from the figures (bench/ratios.py):
``inprocess_efficiency``, ``lockstep_over_inprocess``, ``tick_p99_over_p50``.

It also writes ``bench/results.md``, the table that the README's Benchmarks section shows.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bench import (
    gym_steps,
    memory,
    peer,
    plant_step,
    ratios,
    realtime,
    speed,
    startup,
    sweep,
    upload,
)
from bench.common import SPEC, Figures, machine
from bench.report import markdown

SECTIONS = ("speed", "realtime", "sweep", "upload", "memory", "gym")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m bench.run",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--out", type=Path, default=Path("bench/results.json"))
    parser.add_argument("--markdown", type=Path, help="default: --out with .md")
    parser.add_argument("--repeat", type=int, default=3, help="measurements per figure")
    parser.add_argument("--only", nargs="+", choices=SECTIONS, help="run only these sections")
    parser.add_argument(
        "--memory-sim-s", type=float, default=3600.0, help="simulated length of the memory run"
    )
    parser.add_argument(
        "--rt-wall-s", type=float, default=20.0, help="wall length of each 1× real-time run"
    )
    parser.add_argument(
        "--search-wall-s", type=float, default=8.0, help="wall length of each speed-up trial"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a smoke run: 1 repeat, 5-minute memory run, short real-time runs",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.quick:
        args.repeat, args.memory_sim_s, args.rt_wall_s, args.search_wall_s = 1, 300.0, 6.0, 4.0
    sections = args.only or SECTIONS
    results: dict[str, Any] = {
        "machine": machine(),
        "spec": SPEC.label(),
        "repeat": args.repeat,
        "load_avg": {},
        "notes": {},
    }
    previous: dict[str, Any] = {}
    if args.only and args.out.exists():  # a partial run keeps the other sections' figures
        previous = json.loads(args.out.read_text())
    plan: dict[str, Callable[[], Figures]] = {
        "speed": lambda: merge(
            speed.plant_compile(),
            speed.rtf_inprocess(args.repeat),
            speed.lockstep(args.repeat),
            speed.costs(args.repeat),
            startup.measure(args.repeat),
            plant_step.vehicle_costs(args.repeat),
            plant_step.six_dof_costs(args.repeat),
            peer.measure(),
        ),
        "realtime": lambda: run_realtime(args, results),
        "sweep": lambda: merge(sweep.grid(args.repeat), sweep.scaling()),
        "upload": lambda: upload.measure(args.repeat),
        "memory": lambda: run_memory(args, results),
        "gym": lambda: gym_steps.measure(args.repeat),
    }
    for name in SECTIONS:
        if name not in sections:
            continue
        results["load_avg"][name] = list(os.getloadavg())
        t0 = time.perf_counter()
        print(f"bench: {name} …", file=sys.stderr, flush=True)
        figures = plan[name]()
        results.update(figures.as_json())
        results["notes"].update(figures.notes)
        print(f"bench: {name} took {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    keep_previous(results, previous)
    add_ratios(results)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1, default=float) + "\n")
    table = markdown(results)
    md_path = args.markdown if args.markdown is not None else args.out.with_suffix(".md")
    md_path.write_text(table)
    print(table)
    print(f"wrote {args.out} and {md_path}")
    return 0


def keep_previous(results: dict[str, Any], previous: dict[str, Any]) -> None:
    """Into ``results``, the figures of ``previous`` (a partial run's other sections) that
    this run did not measure — but never a figure's old spread or reason beside its new
    value or null (``X_spread``, ``X_reason`` go with ``X``)."""
    this_run = set(results)
    for key, value in previous.items():
        base = key.removesuffix("_spread").removesuffix("_reason")
        if key not in this_run and base not in this_run:
            results[key] = value
        elif isinstance(value, dict) and key in ("load_avg", "notes"):
            results[key] = {**value, **results[key]}


def add_ratios(results: dict[str, Any]) -> None:
    """The ratios of bench/ratios.py from every figure so far, replacing old ones (with
    their spread or reason)."""
    figures = ratios.derived(results)
    for key in (*figures.values, *figures.reasons):
        for stale in (key, f"{key}_spread", f"{key}_reason"):
            results.pop(stale, None)
    results.update(figures.as_json())


def merge(*parts: Figures) -> Figures:
    out = Figures()
    for part in parts:
        out.values.update(part.values)
        out.spreads.update(part.spreads)
        out.notes.update(part.notes)
        out.reasons.update(part.reasons)
    return out


def run_memory(args: argparse.Namespace, results: dict[str, Any]) -> Figures:
    figures, series = memory.measure(args.memory_sim_s)
    results["rss_series_mb"] = series
    return figures


def run_realtime(args: argparse.Namespace, results: dict[str, Any]) -> Figures:
    steady = realtime.steadiness(args.repeat, args.rt_wall_s)
    search, trials = realtime.search(args.repeat, args.search_wall_s)
    results["realtime_search_trials"] = trials
    results["notes"]["steady"] = realtime.STEADY_DEFINITION
    return merge(steady, search)


if __name__ == "__main__":
    raise SystemExit(main())
