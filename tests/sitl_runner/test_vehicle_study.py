"""The cross-vehicle look-ahead study's verdicts, on runs whose errors are known."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sitl_runner.run import RunResult, RunSpec
from sitl_runner.vehicle_study import StudySettings, answer, study_specs, summary_markdown, verdicts

LENGTH = {"dolphin": 0.758, "fish": 0.255, "eel": 0.9}


def _result(
    vehicle: str, lookahead: float, seed: int, rmse_L: float, done: bool = True
) -> RunResult:
    empty = np.empty((0, 2))
    return RunResult(
        spec=RunSpec(vehicle=vehicle, lookahead_L=lookahead, seed=seed),
        transport="inprocess",
        rmse_m=rmse_L * LENGTH[vehicle],
        mae_m=0.0,
        max_error_m=0.0,
        completed=done,
        sim_s=1.0,
        mission_s=1.0,
        wall_s=1.0,
        rtf=1.0,
        est_rmse_m=0.0,
        overruns=0,
        frames_dropped=0,
        wall_contacts=0,
        samples=10,
        path_xy=empty,
        track_xy=empty,
    )


SETTINGS = StudySettings(vehicles=("dolphin", "fish"), lookaheads_L=(1.0, 1.75, 3.0), seeds=5)


def _runs(curves: dict[str, dict[float, float]], noise: float = 0.002) -> list[RunResult]:
    rng = np.random.default_rng(0)
    return [
        _result(v, d, s, err + noise * rng.standard_normal())
        for v, curve in curves.items()
        for d, err in curve.items()
        for s in range(SETTINGS.seeds)
    ]


def test_the_study_runs_every_vehicle_lookahead_and_seed() -> None:
    specs = study_specs(SETTINGS)
    assert len(specs) == 2 * 3 * 5
    assert {(s.vehicle, s.lookahead_L) for s in specs} == {
        (v, d) for v in ("dolphin", "fish") for d in (1.0, 1.75, 3.0)
    }
    assert all(s.guidance == "alos" and s.amp_control for s in specs)


def test_a_shared_best_band_is_a_property_of_body_length() -> None:
    curves = {
        "dolphin": {1.0: 0.10, 1.75: 0.05, 3.0: 0.09},
        "fish": {1.0: 0.12, 1.75: 0.06, 3.0: 0.11},
    }
    found = verdicts(_runs(curves), SETTINGS)
    assert [v.best_L for v in found] == [1.75, 1.75]
    assert all(v.band_L == (1.75,) for v in found)  # the others are shown worse
    assert answer(found).startswith("Consistent with a property of body length")
    assert "1.75 L is among them" in answer(found)
    text = summary_markdown(found, SETTINGS)
    assert "| 1.75 | 0.05" in text and "vs the best" in text


def test_a_vehicle_that_tracks_alike_at_every_lookahead_constrains_nothing() -> None:
    # the study's own outcome (docs/tuning.md): two vehicles flat, one sensitive at the edge
    curves = {
        "dolphin": {1.0: 0.05, 1.75: 0.05, 3.0: 0.05},
        "fish": {1.0: 0.20, 1.75: 0.20, 3.0: 0.20},
        "eel": {1.0: 0.32, 1.75: 0.30, 3.0: 0.28},
    }
    settings = replace(SETTINGS, vehicles=("dolphin", "fish", "eel"))
    # seeds differ from each other far more than look-aheads do (as in the study), and a
    # flat curve's look-aheads differ by a sign that alternates with the seed
    runs = [
        _result(v, d, seed, err + 0.01 * seed + 0.001 * (-1) ** (seed + i))
        for v, curve in curves.items()
        for i, (d, err) in enumerate(curve.items())
        for seed in range(settings.seeds)
    ]
    found = verdicts(runs, settings)
    assert [v.band_L for v in found[:2]] == [(1.0, 1.75, 3.0)] * 2 and found[2].band_L == (3.0,)
    text = answer(found)
    assert text.startswith("Not decided across bodies: only the eel's tracking depends")
    assert "The dolphin and fish track as well at every look-ahead" in text
    assert "The eel's best, 3 L, is at the sweep's edge" in text


def test_disjoint_bands_say_the_best_depends_on_the_robot() -> None:
    curves = {
        "dolphin": {1.0: 0.05, 1.75: 0.08, 3.0: 0.12},
        "fish": {1.0: 0.12, 1.75: 0.09, 3.0: 0.05},
    }
    found = verdicts(_runs(curves), SETTINGS)
    assert [v.best_L for v in found] == [1.0, 3.0]
    assert answer(found).startswith("The best look-ahead depends on the robot")


def test_a_lookahead_whose_runs_did_not_finish_cannot_be_the_best() -> None:
    runs = _runs({"dolphin": {1.0: 0.02, 1.75: 0.05, 3.0: 0.09}})
    runs = [
        _result(r.spec.vehicle, r.spec.lookahead_L, r.spec.seed, 0.02, done=r.spec.seed != 0)
        if r.spec.lookahead_L == 1.0
        else r
        for r in runs
    ]
    (found,) = verdicts(runs, StudySettings(vehicles=("dolphin",), lookaheads_L=(1.0, 1.75, 3.0)))
    assert found.best_L == 1.75 and found.completed[1.0] == 4
    assert found.mean_rmse_L[1.75] == pytest.approx(0.05, abs=0.003)
