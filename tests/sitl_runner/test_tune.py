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
    # and the resumed run sampled new points: seeded as the first run, its sampler had
    # drawn the first run's random points again
    trials = tune._study(tune.TuneSettings(base=RunSpec(), storage=storage), 0).trials
    points = {tuple(sorted(t.params.items())) for t in trials}
    assert len(points) == 4


def test_overlapping_seeds_are_refused(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exit_info:
        sitl_main(["tune", "--train-seeds", "0,1", "--test-seeds", "1,2",
                   "--storage", str(tmp_path / "s.journal")])  # fmt: skip
    assert exit_info.value.code == 2


def test_a_best_point_at_the_ranges_edge_and_a_failing_run_still_give_the_report(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # Issue 28 item 9: a best Δ near LOS_DELTA_L's floor, times 0.8, fell outside its range;
    # the ValueError came out of a held-out run and no report was written.
    import optuna

    from sitl_runner import batch

    storage = tmp_path / "edge.journal"
    study = optuna.create_study(study_name="robodolphin", storage=tune._storage(storage))
    study.enqueue_trial({"LOS_DELTA_L": 0.25})  # the one trial: the best, at the floor
    fails_at = 0.25 * 1.2  # and one held-out run of the profile raises

    def run_inprocess(spec: RunSpec) -> object:
        if spec.seed == 6 and spec.lookahead_L == pytest.approx(fails_at):
            raise RuntimeError("the plant blew up")
        return real(spec)

    real = batch.run_inprocess
    monkeypatch.setattr(batch, "run_inprocess", run_inprocess)
    report = tmp_path / "edge.json"
    argv = [
        "tune", "--feedback", "truth", "--guidance", "los", "--timeout", "5", "--trials", "1",
        "--train-seeds", "0", "--test-seeds", "5,6,7", "--space", "LOS_DELTA_L",
        "--storage", str(storage), "--json", str(report), "--jobs", "1",
    ]  # fmt: skip
    assert sitl_main(argv) == 1  # the report is written; the failed run sets the exit code
    body = json.loads(report.read_text())
    assert body["best_lookahead_L"] == 0.25
    verdicts = {p["factor"]: p["verdict"] for p in body["lookahead_profile"]}
    assert verdicts[0.8] == verdicts[0.9] == "skipped"
    assert "outside [0.25, 10.0]" in body["lookahead_profile"][0]["reason"]
    assert verdicts[1.1] in ("not told apart", "better", "worse")
    assert body["failed_runs"] == [
        {"what": "Δ × 1.2", "seed": 6, "error": "RuntimeError: the plant blew up"}
    ]
    by_factor = {p["factor"]: p for p in body["lookahead_profile"]}
    assert by_factor[1.2]["seeds"] == 2  # compared on the two seeds that ran
    assert all(d >= 0.25 for d in body["lookahead_L_indistinguishable"])
    out = capsys.readouterr().out
    assert "profile point Δ × 0.8 = 0.200 L skipped: LOS_DELTA_L: 0.2 outside" in out
    assert "Δ × 1.2, seed 6: RuntimeError: the plant blew up" in out
