"""Sweeps: the mission run over a grid of firmware parameters and seeds, ranked by RMSE.

This is the tuning procedure the repository keeps (README, "Tuning"; ``dolphin-sitl
sweep``): every combination of the given values, in-process and in parallel
(``batch.run_many``), one CSV row per run, and the combinations ranked by their mean RMSE
over the seeds — those that completed every run first.
"""

from __future__ import annotations

import csv
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from sitl_runner.batch import run_many
from sitl_runner.run import RunResult, RunSpec

Point = dict[str, float]  # one combination: parameter name → value


def parse_grid(items: Sequence[str]) -> list[Point]:
    """Every combination of ``NAME=V1,V2,...`` items (names upper-cased), in the order of
    ``itertools.product``. Raises ``ValueError`` for an item without ``=`` or a value that
    is not a number."""
    names, values = [], []
    for item in items:
        name, sep, text = item.partition("=")
        if not sep:
            raise ValueError(f"--param {item!r}: expected NAME=V1,V2,...")
        names.append(name.strip().upper())
        values.append([float(v) for v in text.split(",")])
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*values)]


def sweep_specs(base: RunSpec, grid: Sequence[Point], seeds: int) -> list[RunSpec]:
    """``base`` at every point of the grid, seeds 0 … seeds − 1 each."""
    return [
        RunSpec(**{**base.__dict__, "seed": seed, "params": tuple(point.items())})
        for point in grid
        for seed in range(seeds)
    ]


def run_sweep(
    base: RunSpec,
    grid: Sequence[Point],
    seeds: int,
    jobs: int = 0,
    scheduler: str | None = None,
) -> list[RunResult]:
    """Run every spec of the sweep (local workers, or the Dask cluster at ``scheduler``)."""
    return run_many(sweep_specs(base, grid, seeds), jobs, scheduler, what="sweep")


def csv_row(r: RunResult) -> dict[str, object]:
    """One run as a CSV row: its parameters, then seed and figures."""
    return {
        **dict(r.spec.params),
        "seed": r.spec.seed,
        "rmse_m": r.rmse_m,
        "mae_m": r.mae_m,
        "max_error_m": r.max_error_m,
        "completed": r.completed,
        "mission_s": r.mission_s,
        "est_rmse_m": r.est_rmse_m,
        "wall_contacts": r.wall_contacts,
        "fence_clearances": r.fence_clearances,
        "final_mode": r.final_mode,
        "failsafes": "; ".join(f.describe() for f in r.failsafes),
    }


def write_csv(path: Path, results: Sequence[RunResult]) -> None:
    rows = [csv_row(r) for r in results]
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


@dataclass(frozen=True)
class Ranked:
    """One point of the grid over its seeds."""

    rmse_m: float  # mean RMSE over the seeds [m]
    mae_m: float  # mean MAE [m]
    completed: bool  # every seed's run reached the last waypoint
    point: Point


def rank(results: Sequence[RunResult], grid: Sequence[Point]) -> list[Ranked]:
    """The grid's points best first: those that completed every run, then by mean RMSE."""
    ranked = []
    for point in grid:
        group = [r for r in results if dict(r.spec.params) == point]
        ranked.append(
            Ranked(
                sum(r.rmse_m for r in group) / len(group),
                sum(r.mae_m for r in group) / len(group),
                all(r.completed for r in group),
                point,
            )
        )
    return sorted(ranked, key=lambda row: (not row.completed, row.rmse_m))
