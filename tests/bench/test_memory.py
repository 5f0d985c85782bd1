"""make bench's memory figures (bench/memory.py, issue 28 item 5): a process is read only
while it runs, every figure comes from the readings, and a figure the readings cannot give
is written as null with its reason — never as a number that was not read.

The last run wrote the plant's end as 0 MB and its growth as −237 MB beside a series flat
at 237 MB: the last reading was of the exited plant, a zombie whose /proc status has no
memory lines, read as 0."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bench.common import Figures, rss_kib
from bench.memory import (
    MAX_GAP_S,
    MIB,
    MIN_READINGS,
    Readings,
    add_growth_figure,
    add_process_figures,
    read_while_running,
)
from bench.report import markdown
from bench.run import keep_previous

FLAT_KIB = 237 * 1024


def flat(n: int = 100, kib: int = FLAT_KIB, every_s: float = 1.0) -> Readings:
    r = Readings()
    for i in range(n):
        r.add(1.0 + i * every_s, kib, kib)
    r.sampled_until_s = r.wall_s[-1] + 0.5
    return r


def test_an_exited_process_is_not_read_as_zero_megabytes() -> None:
    # Given a child that has exited but is not yet reaped (a zombie; WNOWAIT leaves it so)
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    try:
        os.waitid(os.P_PID, proc.pid, os.WEXITED | os.WNOWAIT)  # blocks until it exits
        assert "Z" in Path(f"/proc/{proc.pid}/stat").read_text().split(")")[1][:3]
        # then its status has no resident set: refused, not 0
        with pytest.raises(ProcessLookupError):
            rss_kib(proc.pid)
        assert read_while_running(proc) is None
    finally:
        proc.wait()
    assert read_while_running(proc) is None  # reaped: gone
    rss, peak = rss_kib(os.getpid())  # a running process has both
    assert 0 < rss <= peak


def test_a_running_process_is_read() -> None:
    proc = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"],
                            stdin=subprocess.PIPE)  # fmt: skip
    try:
        reading = read_while_running(proc)
        assert reading is not None and 0 < reading[0] <= reading[1]
    finally:
        assert proc.stdin is not None
        proc.stdin.close()
        proc.wait()


def test_a_flat_series_gives_no_growth_and_its_last_reading_as_the_end() -> None:
    figures = Figures()
    add_process_figures(figures, "plant", flat(), wall_s=100.0, sim_s=3600.0)
    assert figures.values["rss_plant_growth_mb"] == 0.0
    assert figures.values["rss_plant_end_mb"] == figures.values["rss_plant_peak_mb"] == 237.0
    assert figures.values["rss_plant_slope_mb_per_sim_h"] == pytest.approx(0.0, abs=1e-9)
    assert not figures.reasons


def test_growth_is_the_last_readings_less_the_first_after_the_warm_up() -> None:
    r = Readings()
    for i in range(100):  # 10 MB over the run, one reading a second, linear
        kib = FLAT_KIB + round(i * 10 * MIB / 99)
        r.add(float(i), kib, kib)
    r.sampled_until_s = 99.5
    figures = Figures()
    add_process_figures(figures, "fw", r, wall_s=100.0, sim_s=3600.0)
    # medians of readings 10–19 (after the 10 % warm-up) and 90–99
    expected = (np.median(r.rss_kib[90:]) - np.median(r.rss_kib[10:20])) / MIB
    assert figures.values["rss_fw_growth_mb"] == pytest.approx(expected)
    assert 7.5 < expected < 8.5
    assert figures.values["rss_fw_end_mb"] == pytest.approx(r.rss_kib[-1] / MIB)
    series = r.series_mb()
    assert series[0][0] == 0.0 and series[-1] == [99.0, round(r.rss_kib[-1] / MIB, 2)]


def test_a_last_second_spike_is_the_end_not_growth() -> None:
    # The loaded run: flat at 194.5 MB for 2200 readings, 196.5 MB in the last one (as
    # it finished) — the end says so, the growth does not count it.
    r = flat(2200, kib=round(194.5 * MIB))
    r.rss_kib[-1] = round(196.5 * MIB)
    figures = Figures()
    add_process_figures(figures, "plant", r, wall_s=2200.0, sim_s=3600.0)
    assert figures.values["rss_plant_end_mb"] == 196.5
    assert figures.values["rss_plant_growth_mb"] == 0.0


def test_no_reading_gives_null_figures_with_the_reason() -> None:
    figures = Figures()
    add_process_figures(figures, "plant", Readings(), wall_s=100.0, sim_s=3600.0)
    add_process_figures(figures, "fw", flat(), wall_s=100.0, sim_s=3600.0)
    add_growth_figure(figures)
    out = figures.as_json()
    for key in ("rss_plant_growth_mb", "rss_plant_end_mb", "rss_plant_peak_mb"):
        assert out[key] is None and "no reading of the plant" in out[f"{key}_reason"]
        assert f"{key}_spread" not in out
    assert out["rss_growth_mb"] is None
    assert out["rss_growth_mb_reason"] == "the plant's growth was not measured"
    assert out["rss_fw_growth_mb"] == 0.0  # the firmware's were measured
    text = json.dumps(out)  # null in the file, not NaN and not 0
    assert '"rss_plant_end_mb": null' in text


def test_a_last_reading_long_before_the_end_gives_no_end_and_no_growth() -> None:
    r = flat(20)
    r.sampled_until_s = r.wall_s[-1] + MAX_GAP_S + 5.0  # sampling failed for the last 8 s
    figures = Figures()
    add_process_figures(figures, "plant", r, wall_s=30.0, sim_s=3600.0)
    assert figures.values["rss_plant_peak_mb"] == 237.0  # the high-water mark holds
    for key in ("rss_plant_growth_mb", "rss_plant_end_mb", "rss_plant_slope_mb_per_sim_h"):
        assert key not in figures.values and "before the sampling stopped" in figures.reasons[key]


def test_too_few_readings_after_the_warm_up_give_no_growth() -> None:
    figures = Figures()
    add_process_figures(figures, "fw", flat(MIN_READINGS - 1), wall_s=3.0, sim_s=60.0)
    assert figures.values["rss_fw_end_mb"] == 237.0
    assert "fewer than" in figures.reasons["rss_fw_growth_mb"]


def test_the_table_says_not_measured_and_why() -> None:
    figures = Figures()
    add_process_figures(figures, "plant", Readings(), wall_s=100.0, sim_s=3600.0)
    add_process_figures(figures, "fw", flat(), wall_s=100.0, sim_s=3600.0)
    table = markdown({**figures.as_json(), "memory_run_sim_s": 3600.0, "repeat": 1})
    assert "| 0.00 / not measured¹ MB |" in table
    assert "* `rss_plant_growth_mb`: no reading of the plant's resident set while it ran" in table


def test_a_partial_run_keeps_no_old_spread_or_reason_beside_a_new_figure() -> None:
    previous = {
        "rtf_inprocess": 60.0, "rtf_inprocess_spread": {"min": 59.0, "max": 61.0, "n": 3},
        "rss_plant_end_mb": None, "rss_plant_end_mb_reason": "no reading",
        "rss_fw_end_mb": 80.0, "rss_fw_end_mb_spread": {"min": 80.0, "max": 80.0, "n": 1},
        "notes": {"a": "old"},
    }  # fmt: skip
    results = {
        "rss_plant_end_mb": 187.3, "rss_plant_end_mb_spread": {"min": 187.3, "max": 187.3},
        "rss_fw_end_mb": None, "rss_fw_end_mb_reason": "no reading of the firmware",
        "notes": {"b": "new"},
    }  # fmt: skip
    keep_previous(results, previous)
    assert results["rtf_inprocess"] == 60.0 and "rtf_inprocess_spread" in results
    assert "rss_plant_end_mb_reason" not in results  # measured now
    assert "rss_fw_end_mb_spread" not in results  # not measured now: no old spread
    assert results["notes"] == {"a": "old", "b": "new"}
