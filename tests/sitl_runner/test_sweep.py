"""The sweep: its grid, its ranking, and a small real one through dolphin-sitl sweep."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from sitl_runner.cli import main as sitl_main
from sitl_runner.run import RunResult, RunSpec
from sitl_runner.sweep import parse_grid, rank, sweep_specs

PATH = np.array([[0.0, 0.0], [1.0, 0.0]])


def result(point: dict[str, float], seed: int, rmse: float, completed: bool = True) -> RunResult:
    return RunResult(
        spec=RunSpec(seed=seed, params=tuple(point.items())), transport="inprocess",
        rmse_m=rmse, mae_m=0.8 * rmse, max_error_m=2 * rmse, completed=completed, sim_s=10.0,
        mission_s=9.0, wall_s=1.0, rtf=10.0, est_rmse_m=0.05, overruns=0, frames_dropped=0,
        wall_contacts=0, samples=500, path_xy=PATH, track_xy=PATH,
    )  # fmt: skip


def test_the_grid_is_every_combination() -> None:
    grid = parse_grid(["los_gamma=0.01,0.05", "MAP_K=1,2,3"])
    assert len(grid) == 6 and grid[0] == {"LOS_GAMMA": 0.01, "MAP_K": 1.0}
    assert grid[-1] == {"LOS_GAMMA": 0.05, "MAP_K": 3.0}
    specs = sweep_specs(RunSpec(guidance="los"), grid, seeds=2)
    assert [(s.seed, dict(s.params)) for s in specs[:2]] == [(0, grid[0]), (1, grid[0])]
    assert {s.guidance for s in specs} == {"los"} and len(specs) == 12


@pytest.mark.parametrize("bad", ["LOS_GAMMA", "LOS_GAMMA=a,b"])
def test_a_bad_grid_item_is_refused(bad: str) -> None:
    with pytest.raises(ValueError):
        parse_grid([bad])


def test_ranking_is_by_mean_rmse_with_incomplete_points_last() -> None:
    a, b, c = {"MAP_K": 1.0}, {"MAP_K": 2.0}, {"MAP_K": 3.0}
    results = [
        result(a, 0, 0.20), result(a, 1, 0.10),  # mean 0.15
        result(b, 0, 0.12), result(b, 1, 0.14),  # mean 0.13: best
        result(c, 0, 0.01), result(c, 1, 0.01, completed=False),  # best RMSE, not complete
    ]  # fmt: skip
    ranked = rank(results, [a, b, c])
    assert [r.point for r in ranked] == [b, a, c]
    assert ranked[0].rmse_m == pytest.approx(0.13) and ranked[0].completed
    assert not ranked[-1].completed


def test_dolphin_sitl_sweep_writes_one_row_per_run(tmp_path: Path, capsys) -> None:
    out = tmp_path / "sweep.csv"
    argv = ["sweep", "--param", "MAP_K=1,2", "--timeout", "3", "--jobs", "1", "--seeds", "2"]
    assert sitl_main([*argv, "--feedback", "truth", "--out", str(out)]) == 0
    with open(out) as handle:
        rows = list(csv.DictReader(handle))
    assert [(r["MAP_K"], r["seed"]) for r in rows] == [
        ("1.0", "0"), ("1.0", "1"), ("2.0", "0"), ("2.0", "1")
    ]  # fmt: skip
    assert {r["completed"] for r in rows} == {"False"}  # 3 s is too short to finish
    printed = capsys.readouterr().out
    assert "best first (mean over 2 seed(s))" in printed and printed.count("RMSE ") == 2
