"""dolphin-sitl tune: a real (tiny) Optuna study, stored, resumed and judged on held-out seeds."""

import json
from pathlib import Path

import pytest

from sitl_runner import tune
from sitl_runner.cli import main as sitl_main
from sitl_runner.run import RunSpec


def test_the_space_follows_the_scenario() -> None:
    assert "LOS_GAMMA" in tune.space_for(RunSpec(guidance="alos"))
    assert "LOS_GAMMA" not in tune.space_for(RunSpec(guidance="los"))
    assert "MAP_PREV_TAU" in tune.space_for(RunSpec(amp_mode="preview"))
    assert "MAP_GAUSS_B" not in tune.space_for(RunSpec(amp_control=False))
    with pytest.raises(ValueError, match="cannot tune"):
        tune.space_for(RunSpec(), ["HULL_DRAG"])  # only the controller, never the plant
    assert tune.firmware_params({"MAP_X": 45.0}) == (
        ("MAP_X1", 45.0), ("MAP_X3", 45.0), ("MAP_X4", 45.0)
    )  # fmt: skip
    assert tune.with_point(RunSpec(), {"LOS_DELTA_L": 1.2}, 7).lookahead_L == 1.2


def test_a_tiny_study_runs_resumes_and_reports_the_issue_keys(tmp_path: Path, capsys) -> None:
    # Given missions cut short (the machinery is under test here, not the tuned values)
    storage = tmp_path / "study.journal"
    report = tmp_path / "tune.json"
    argv = [
        "tune", "--feedback", "truth", "--guidance", "los", "--timeout", "5", "--trials", "2",
        "--train-seeds", "0,1", "--test-seeds", "5,6,7", "--space", "LOS_DELTA_L,MAP_K",
        "--storage", str(storage), "--json", str(report), "--jobs", "1",
    ]  # fmt: skip
    # when it runs, then the report has the issue's keys, named as docs/parameters.md
    assert sitl_main(argv) == 0
    body = json.loads(report.read_text())
    for key in ("best_params", "best_rmse_m", "default_rmse_m", "best_lookahead_L",
                "lookahead_L_indistinguishable", "improvement"):  # fmt: skip
        assert key in body
    assert set(body["best_params"]) == {"LOS_DELTA_L", "MAP_K"}
    assert body["test_seeds"] == [5, 6, 7] and body["trials_complete"] + body["trials_pruned"] == 2
    # and running it again resumes the stored study: two more trials, four in all
    assert sitl_main(argv) == 0
    body = json.loads(report.read_text())
    assert body["trials_complete"] + body["trials_pruned"] == 4
    assert "held-out seeds [5, 6, 7]" in capsys.readouterr().out


def test_overlapping_seeds_are_refused(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exit_info:
        sitl_main(["tune", "--train-seeds", "0,1", "--test-seeds", "1,2",
                   "--storage", str(tmp_path / "s.journal")])  # fmt: skip
    assert exit_info.value.code == 2
