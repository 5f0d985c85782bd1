"""The benchmark's own logic (no timing here: benchmarks are measured by make bench, never
asserted): figures and their spread, the steadiness verdict, the README table."""

from __future__ import annotations

import math

import pytest

from bench import ratios
from bench.common import Figures, percentile
from bench.realtime import RealtimeRun
from bench.report import markdown
from bench.run import add_ratios


def test_a_figure_is_the_median_with_its_spread_beside_it() -> None:
    f = Figures()
    assert f.add("rtf_inprocess", [30.0, 10.0, 20.0]) == 20.0
    out = f.as_json()
    assert out["rtf_inprocess"] == 20.0
    assert out["rtf_inprocess_spread"] == {"min": 10.0, "max": 30.0, "n": 3}
    f.add_repeats([{"a": 1.0, "b": 4.0}, {"a": 3.0, "b": math.nan}])
    assert f.values["a"] == 2.0 and f.values["b"] == 4.0  # NaN repeats are left out
    assert f.spreads["b"]["n"] == 2


def test_percentile_is_nearest_rank() -> None:
    assert percentile([5.0, 1.0, 3.0, 2.0, 4.0], 50) == 3.0
    assert percentile([5.0, 1.0, 3.0, 2.0, 4.0], 99) == 5.0
    assert math.isnan(percentile([], 50))


def run(speedup: float, dev_p99: float, long_loops: int = 0, rtf: float | None = None,
        missed: int = 0, overruns: int = 0) -> RealtimeRun:  # fmt: skip
    return RealtimeRun(
        speedup=speedup, wall_s=10.0, dev_us_p50=10.0, dev_us_p99=dev_p99, dev_us_max=dev_p99,
        loops=500, long_loops=long_loops, overruns=0,
        plant_rtf=speedup if rtf is None else rtf, plant_steps=500, plant_missed=missed,
        plant_overruns=overruns,
    )  # fmt: skip


def test_steady_means_every_criterion_holds_at_that_speedup() -> None:
    assert run(1.0, 1_900.0).steady  # 1.9 ms of a 20 ms period
    assert not run(1.0, 2_100.0).steady  # over 10 % of the period
    assert not run(4.0, 600.0).steady  # the period is 5 ms there: 12 %
    assert not run(1.0, 100.0, long_loops=6).steady  # 1.2 % long loops
    assert not run(2.0, 100.0, rtf=1.8).steady  # the plant fell behind
    assert not run(1.0, 100.0, overruns=6).steady  # the plant's steps started late
    assert run(1.0, 100.0, missed=60).steady  # a phase effect of two clocks: reported only


def test_the_table_names_the_machine_and_shows_missing_figures_as_dashes() -> None:
    results = {
        "machine": {"cpus": 2, "cpu_model": "Test CPU", "python": "3.11", "platform": "Linux"},
        "repeat": 3,
        "rtf_inprocess": 25.0,
        "rtf_inprocess_spread": {"min": 24.0, "max": 26.0, "n": 3},
        "upload1000_s": 0.2,
    }
    table = markdown(results)
    assert "2-core Test CPU" in table
    assert "| real-time factor, in-process (the paper's mission) | 25.0 (24.0–26.0) |" in table
    assert "0.200 s" in table and "–" in table


def test_the_table_shows_the_gym_throughput() -> None:
    results = {"gym_steps_per_s": 55.9, "gym_vec_steps_per_s": 101.2, "repeat": 1,
               "gym_vec_scaling": 1.81, "gym_vec_worker_busy": 0.93,
               "gym_cpu_ms_per_step": 9.4, "gym_vec_cpu_ms_per_step": 9.9,
               "gym_vec_barrier": 0.96, "gym_vec_yardstick": 1.95,
               "tick_policy_us_p50": 161.0, "tick_policy_us_p99": 420.0,
               "policy_decision_us_p50": 88.0}  # fmt: skip
    table = markdown(results)
    assert "PathFollow-v1 steps per second" in table
    assert "| 56 / 101 |" in table
    assert "| 1.81; 0.93; 0.96; 9.4 / 9.9 ms; 1.95 |" in table
    assert "| 161 / 420 µs; 88 µs |" in table


def test_the_ratios_come_from_the_figures_and_say_which_input_is_missing() -> None:
    # given the figures of a run (tick 150 + step 50 µs: the bound is 20 ms / 200 µs = 100)
    results = {"rtf_inprocess": 70.0, "tick_us_p50": 150.0, "plant_step_us_p50": 50.0,
               "tick_us_p99": 360.0}  # fmt: skip
    # when the ratios are derived
    r = ratios.derived(results).as_json()
    # then each is its quotient, and one whose input is missing is null with the reason
    assert r["inprocess_efficiency"] == pytest.approx(0.70)
    assert r["tick_p99_over_p50"] == pytest.approx(2.4)
    assert r["lockstep_over_inprocess"] is None
    assert "rtf_lockstep_zenoh_loop" in r["lockstep_over_inprocess_reason"]


def test_the_ratio_table_shows_the_six_dof_step_beside_the_planar_one() -> None:
    results = {"six_dof_over_planar_step": 2.14, "plant_step_6dof_us": 215.2,
               "plant_step_planar_us": 100.4, "six_dof_surface_over_planar_step": 10.39,
               "plant_step_6dof_surface_us": 994.3, "repeat": 1}  # fmt: skip
    table = markdown(results)
    assert "(`six_dof_over_planar_step`) | 2.14 | ≤ 2 |" in table
    assert "plant_step_6dof_us 215, plant_step_planar_us 100" in table
    assert "| 215 / 994 / 100 µs |" in table


def test_a_partial_run_replaces_the_old_ratios() -> None:
    results = {"rtf_inprocess": 40.0, "rtf_lockstep_zenoh_loop": 20.0,
               "lockstep_over_inprocess": 0.1, "lockstep_over_inprocess_reason": "old",
               "inprocess_efficiency": 0.3}  # fmt: skip
    add_ratios(results)
    assert results["lockstep_over_inprocess"] == pytest.approx(0.5)
    assert "lockstep_over_inprocess_reason" not in results
    assert results["inprocess_efficiency"] is None  # no tick or step figure: not kept
    table = markdown(results)
    assert "| lockstep over Zenoh (loop) ÷ in-process (`lockstep_over_inprocess`) | 0.50 |" in (
        table
    )
