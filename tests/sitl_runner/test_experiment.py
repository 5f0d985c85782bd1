"""The experiment's bookkeeping (on synthetic results) and a small real grid."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from sitl_runner import experiment
from sitl_runner.cli import main as sitl_main
from sitl_runner.comparisons import bootstrap_mean_interval, paired_difference
from sitl_runner.experiment import ExperimentSettings
from sitl_runner.run import RunResult, RunSpec, run_inprocess

PATH = np.array([[0.0, 0.0], [1.0, 0.0]])


def fake(spec: RunSpec, rmse: float) -> RunResult:
    return RunResult(
        spec=spec, transport="inprocess", rmse_m=rmse, mae_m=0.8 * rmse, max_error_m=2 * rmse,
        completed=True, sim_s=60.0, mission_s=59.0, wall_s=3.0, rtf=20.0, est_rmse_m=0.06,
        overruns=0, frames_dropped=0, wall_contacts=0, samples=3000,
        rmse_first_period_m=1.5 * rmse, rmse_after_first_period_m=0.7 * rmse, path_xy=PATH,
        track_xy=PATH,
    )  # fmt: skip


def paper_like(spec: RunSpec) -> float:
    """An error landscape shaped as the paper claims: 1.75 L best, ALOS and amplitude
    control each lower the error — with a little seed-to-seed noise shared by all."""
    base = 0.10 + 0.05 * abs(spec.lookahead_L - 1.75) + 0.004 * math.sin(3.0 * spec.seed)
    return base - 0.01 * (spec.guidance == "alos") - 0.005 * spec.amp_control


def test_grid_is_the_papers_in_both_waters_on_the_models_asked() -> None:
    specs = experiment.grid_specs(ExperimentSettings(seeds=2))
    assert len(specs) == 12 * 2 * 2  # by default the full model only
    assert {s.plant_model for s in specs} == {"full"}
    both = experiment.grid_specs(ExperimentSettings(seeds=2, plant_models=("paper", "full")))
    assert len(both) == 12 * 2 * 2 * 2 and {s.plant_model for s in both} == {"paper", "full"}
    keys = {(s.lookahead_L, s.guidance, s.amp_control) for s in specs}
    assert keys == {
        (la, g, a) for la in (1.5, 1.75, 2.0) for g in ("los", "alos") for a in (False, True)
    }
    assert {s.plant_model for s in specs} == {"full"}
    assert {s.current_n_mps for s in specs} == {(0.0, 0.0), (0.0, 0.05)}  # across the path
    assert {s.seed for s in specs} == {0, 1} and {s.feedback for s in specs} == {"ekf"}
    assert ExperimentSettings().seeds == 5


SETTINGS = ExperimentSettings(seeds=5, plant_models=("full",), cross_currents_mps=(0.0,))


def test_summary_verdicts_follow_the_paired_numbers() -> None:
    results = [fake(s, paper_like(s)) for s in experiment.grid_specs(SETTINGS)]
    grid = experiment.cells(results)
    comparisons = experiment.claim_comparisons(grid, SETTINGS)
    alos = [d for d in comparisons if d.label.startswith("ALOS vs LOS")]
    assert len(alos) == 6 and all(d.verdict == "a smaller" for d in alos)
    text = experiment.summary_markdown(grid, comparisons, SETTINGS)
    assert "smaller in 6, larger in 0, no difference shown in 0" in text
    assert "ALOS vs LOS at 1.75 L, amp control: −" in text
    # the same runs with ALOS 0.05 m worse: every comparison turns
    flipped = [
        fake(s, paper_like(s) + (0.05 if s.guidance == "alos" else 0.0))
        for s in experiment.grid_specs(SETTINGS)
    ]
    grid = experiment.cells(flipped)
    text = experiment.summary_markdown(grid, experiment.claim_comparisons(grid, SETTINGS), SETTINGS)
    assert "smaller in 0, larger in 6" in text


def test_pairing_removes_the_seed_noise_a_comparison_of_means_would_keep() -> None:
    # seeds differ by ±20 %, b is always 2 % worse than a: paired, the interval excludes 0
    a = {seed: 0.1 * (1 + 0.2 * math.sin(seed)) for seed in range(5)}
    b = {seed: 1.02 * value for seed, value in a.items()}
    d = paired_difference("a vs b", a, b)
    assert d.excludes_zero and d.verdict == "a smaller" and d.shown() == "−2 % [−2, −2]"
    assert bootstrap_mean_interval([1.0, 2.0, 3.0]) == bootstrap_mean_interval([1.0, 2.0, 3.0])
    few = paired_difference("two seeds", {0: 1.0, 1: 1.0}, {0: 2.0, 1: 2.1})
    assert not few.excludes_zero  # two seeds are too few for a verdict


def test_table2_shows_the_paper_beside_ours_per_model_and_water() -> None:
    s = ExperimentSettings(seeds=2, feedback="truth", plant_models=("paper", "full"))
    results = [fake(spec, paper_like(spec)) for spec in experiment.grid_specs(s)]
    md = experiment.table2_markdown(experiment.cells(results), s)
    rows = [line for line in md.splitlines() if line.startswith("| Adaptive LOS with")]
    assert len(rows) == 4 and all("| 0.0893 | 0.0712 |" in r and " ± " in r for r in rows)
    for heading in ("## full plant model, still water", "## paper plant model, 0.05 m/s cross"):
        assert heading in md
    assert "TRUTH feedback, steering on the course" in md and "2 seeds" in md


def test_a_short_real_grid_writes_every_file(tmp_path: Path) -> None:
    # Given a grid cut to 6 simulated seconds per run (the files are under test, not the
    # physics), one model, still water and a current, when it runs on two local workers
    settings = ExperimentSettings(
        seeds=1, feedback="truth", plant_models=("full",), timeout_s=6.0, run_up_s=2.0
    )
    results = experiment.run_experiment(tmp_path, settings, jobs=2)
    # then one CSV row per run with the columns, and every figure and table exist
    with open(tmp_path / "table2.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 24 == len(results)
    for column in experiment.CSV_FIELDS:
        assert column in rows[0]
    assert {r["plant_model"] for r in rows} == {"full"}
    assert {r["current_mps"] for r in rows} == {"0.0", "0.05"}
    assert {r["completed"] for r in rows} == {"False"}  # 6 s is too short to finish
    for name in ("table2.md", "summary.md", "forest.png", "fig8_1.75L.png",
                 "fig8_full_2.0L.png", "error_full_1.5L.png"):  # fmt: skip
        assert (tmp_path / name).stat().st_size > 0


def test_dolphin_sitl_run_inprocess_writes_the_json_keys(tmp_path: Path) -> None:
    out = tmp_path / "run.json"
    code = sitl_main(
        ["run", "--inprocess", "--timeout", "6", "--seed", "3", "--json", str(out),
         "--guidance", "los", "--no-amp-control", "--feedback", "truth"]
    )  # fmt: skip
    assert code == 1  # not completed in 6 s, and it says so
    body = json.loads(out.read_text())
    for key in ("rmse_m", "mae_m", "completed", "sim_s", "wall_s", "rtf", "est_rmse_m",
                "overruns", "frames_dropped"):  # fmt: skip
        assert key in body
    assert body["completed"] is False and body["spec"]["guidance"] == "los"
    assert body["spec"]["amp_control"] is False and body["frames_dropped"] == 0


def test_bad_run_options_are_refused_with_a_usage_error(capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        sitl_main(["run", "--inprocess", "--current", "1,2,3"])
    assert exit_info.value.code == 2
    assert "--current" in capsys.readouterr().err


def test_same_spec_same_result() -> None:
    spec = RunSpec(seed=4, timeout_s=5.0)
    a, b = run_inprocess(spec), run_inprocess(spec)
    assert np.array_equal(a.track_xy, b.track_xy) and a.rmse_m == b.rmse_m


def test_the_grid_runs_on_a_dask_cluster_as_it_does_locally() -> None:
    from dask.distributed import LocalCluster

    from sitl_runner.batch import run_many

    specs = [RunSpec(seed=s, timeout_s=4.0, feedback="truth") for s in (0, 1, 2)]
    local = run_many(specs, jobs=1)
    # a cluster on loopback with no dashboard, as every cluster in the tests must be
    with LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        remote = run_many(specs, scheduler=cluster.scheduler_address)
    assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
    assert [r.spec.seed for r in remote] == [0, 1, 2]
    for a, b in zip(local, remote, strict=True):
        assert np.array_equal(a.track_xy, b.track_xy)


@pytest.mark.parametrize("program", ["dolphin-sitl", "dolphin-gcs"])
def test_the_experiment_command_is_the_same_under_both_names(
    program: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    # Given the grid replaced by a record of how it was asked for
    asked: list[dict[str, object]] = []

    def fake_run(out: Path, settings: ExperimentSettings, **options: object) -> list[RunResult]:
        asked.append({"out": out, "settings": settings, **options})
        (out / "table2.md").write_text("Table II\n## The whole grid\n")
        return [fake(RunSpec(), 0.1)]

    monkeypatch.setattr(experiment, "run_experiment", fake_run)
    from groundstation.cli import main as gcs_main

    main = sitl_main if program == "dolphin-sitl" else gcs_main
    # when either program's experiment command runs with options
    argv = ["experiment", "--out", str(tmp_path), "--feedback", "truth", "--seeds", "2"]
    assert main([*argv, "--jobs", "1", "--timeout", "50", "--course", "--run-up", "5",
                 "--models", "full", "--currents", "0.03"]) == 0  # fmt: skip
    # then the grid is run as asked, and the table printed
    expected = ExperimentSettings(
        seeds=2, feedback="truth", plant_models=("full",), cross_currents_mps=(0.03,),
        steer_on="course", run_up_s=5.0, timeout_s=50.0,
    )  # fmt: skip
    assert asked == [
        {"out": tmp_path, "settings": expected, "jobs": 1, "scheduler": None, "paper_set": False}
    ]
    assert "Table II" in capsys.readouterr().out
    # and a bad option is a usage error (exit 2) that runs nothing
    for bad in (["--seeds", "0"], ["--models", "webots"], ["--run-up", "99"]):
        with pytest.raises(SystemExit) as exit_info:
            main(["experiment", "--out", str(tmp_path), *bad])
        assert exit_info.value.code == 2 and len(asked) == 1


def test_the_papers_set_is_the_papers_controller_on_the_papers_plant() -> None:
    s = ExperimentSettings(seeds=3, params=(("MAP_K", 2.0),))
    paper = experiment.papers_setting(s)
    assert paper.plant_models == ("paper",)
    assert (paper.steer_on, paper.amp_mode) == ("heading", "paper")
    params = dict(paper.params)
    assert params["MAP_X1"] == 30.0 and params["WP_RADIUS"] == 0.25
    assert params["MAP_K"] == 2.0  # a parameter given for the experiment still overrides
    assert (paper.seeds, paper.cross_currents_mps, paper.feedback) == (3, (0.0, 0.05), "ekf")
    specs = experiment.grid_specs(paper)
    assert len(specs) == 12 * 2 * 3 and {r.plant_model for r in specs} == {"paper"}


def test_the_claims_table_says_which_claim_holds_in_which_setting() -> None:
    mine = [fake(s, paper_like(s)) for s in experiment.grid_specs(SETTINGS)]
    paper_s = experiment.papers_setting(SETTINGS)
    # the paper's setting with ALOS 0.05 m worse: that claim goes against the paper there
    papers = [
        fake(s, paper_like(s) + (0.05 if s.guidance == "alos" else 0.0))
        for s in experiment.grid_specs(paper_s)
    ]
    md = experiment.claims_markdown(
        (
            experiment.Setting.of("tuned defaults", mine, SETTINGS),
            experiment.Setting.of("the paper's controller", papers, paper_s),
        )
    )
    header = md.splitlines()[4]
    assert "tuned defaults, full plant, still water" in header
    assert "the paper's controller, paper plant, still water" in header
    alos = next(line for line in md.splitlines() if line.startswith("| ALOS beats LOS"))
    mine_cell, paper_cell = alos.split(" | ")[1:3]
    assert mine_cell.startswith("**holds**: 6 of 6 for, 0 against (1.5 L, max amplitude −")
    assert paper_cell.startswith("**against**: 0 of 6 for, 6 against (1.5 L, max amplitude +")
    best = next(line for line in md.splitlines() if line.startswith("| ALOS with amplitude"))
    assert best.split(" | ")[1].startswith("yes") and best.split(" | ")[2].startswith("no")


def test_make_runs_grid_writes_both_verdict_sets(tmp_path: Path) -> None:
    # Given both sets cut to 4 simulated seconds a run, one seed, still water
    settings = ExperimentSettings(seeds=1, cross_currents_mps=(0.0,), timeout_s=4.0)
    results = experiment.run_experiment(tmp_path, settings, jobs=2, paper_set=True)
    assert len(results) == 24
    # then the default set keeps its files' names, and the paper's set has the same in paper/
    for out in (tmp_path, tmp_path / "paper"):
        for name in ("table2.csv", "table2.md", "summary.md", "forest.png", "fig8_1.75L.png"):
            assert (out / name).stat().st_size > 0
    with open(tmp_path / "paper" / "table2.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert {(r["plant_model"], r["steer_on"], r["amp_mode"]) for r in rows} == {
        ("paper", "heading", "paper")
    }
    with open(tmp_path / "table2.csv") as handle:
        assert {r["plant_model"] for r in csv.DictReader(handle)} == {"full"}
    summary = (tmp_path / "summary.md").read_text()
    assert summary.index("## The paper's claims in each setting") < summary.index(
        "## full plant model, still water"
    )
    assert "the paper's controller, paper plant, still water" in summary
