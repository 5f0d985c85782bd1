"""Sweep throughput: the paper's 12-run grid, serial and on every core, and how throughput
scales as the grid grows (``sitl_runner.batch.run_many``, in-process runs).

    sweep12_serial_wall_s   the 12-configuration grid (full missions, one seed), one process
    sweep12_wall_s          the same grid on all cores (worker processes, start-up included)
    sweep_runs_per_min_N    N = 12, 48, 192 runs on all cores: the grid repeated with N / 12
                            seeds, each mission SHORTENED to ``SCALING_TIMEOUT_S`` simulated
                            seconds (``RunSpec.timeout_s``) so that 192 runs stay affordable;
                            measured once, not ``--repeat`` times (each figure is already the
                            mean of N runs; three repeats were 5 of make bench's 17 minutes)
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace

from bench.common import Figures
from sitl_runner.batch import run_many
from sitl_runner.experiment import ExperimentSettings, grid_specs
from sitl_runner.run import RunSpec

SCALING_RUNS = (12, 48, 192)
SCALING_TIMEOUT_S = 10.0  # simulated seconds per run in the scaling part (not a full mission)


def _wall(specs: Sequence[RunSpec], jobs: int) -> float:
    t0 = time.perf_counter()
    results = run_many(specs, jobs=jobs, what="bench sweep")
    wall = time.perf_counter() - t0
    if len(results) != len(specs):
        raise AssertionError("a sweep lost runs")
    return wall


def grid(repeat: int) -> Figures:
    figures = Figures()
    specs = grid_specs(PAPER_GRID)
    serial = [_wall(specs, jobs=1) for _ in range(repeat)]
    parallel = [_wall(specs, jobs=0) for _ in range(repeat)]
    figures.add("sweep12_serial_wall_s", serial)
    figures.add("sweep12_wall_s", parallel, note="all cores, worker start-up included")
    figures.add("sweep12_speedup", [s / p for s, p in zip(serial, parallel, strict=True)])
    return figures


# The paper's 12 configurations, one seed, one plant model, still water: what the sweep
# figures have measured since issue 8.
PAPER_GRID = ExperimentSettings(seeds=1, plant_models=("full",), cross_currents_mps=(0.0,))


def scaling() -> Figures:
    figures = Figures()
    note = f"missions shortened to {SCALING_TIMEOUT_S:g} s simulated (RunSpec.timeout_s), once"
    for n in SCALING_RUNS:
        specs = grid_specs(replace(PAPER_GRID, seeds=n // 12, timeout_s=SCALING_TIMEOUT_S))
        walls = [_wall(specs, jobs=0)]
        figures.add(f"sweep_runs_per_min_{n}", [60.0 * n / w for w in walls], note=note)
        figures.add(f"sweep_wall_s_{n}", walls, note=note)
    figures.values["sweep_scaling_timeout_s"] = SCALING_TIMEOUT_S
    figures.spreads["sweep_scaling_timeout_s"] = {"min": SCALING_TIMEOUT_S,
                                                 "max": SCALING_TIMEOUT_S, "n": 1}  # fmt: skip
    return figures
