"""Resident memory of dolphin-fw and dolphin-plant over a long lockstep run.

The two processes fly the paper's mission and then hold (the vehicle armed in HOLD: the
estimator, CPG and servo mapping still run every tick) for ``sim_s`` simulated seconds in
lockstep — one simulated hour by default — while the ground station stays connected and
telemetry flows. Every ``SAMPLE_S`` of wall clock the resident set of each process is read
from /proc while it runs (``read_while_running``: never after it has exited, when a zombie's
status has no memory lines). Every figure comes from those readings, the series the JSON
keeps (``rss_series_mb``): the growth is the median of the last ``WINDOW_FRACTION`` of the
readings minus the median of the first ``WINDOW_FRACTION`` after the warm-up (the first
``WARMUP_FRACTION`` of the readings: imports, first allocations, the sample buffers filling
up) — medians of windows, so that a spike in the last reading (+2 MB in the plant's on a
loaded run, as it finished) is not taken for growth over the hour; the slope is a
least-squares line through the readings after the warm-up, in MB per simulated hour; the
end is the last reading; the peak is the kernel's high-water mark at the last reading. A
figure the readings cannot give — no reading, fewer
than ``MIN_READINGS`` after the warm-up, or a last reading more than ``MAX_GAP_S`` before the
sampling stopped — is written as null with ``<name>_reason`` (``Figures.unmeasured``).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bench.common import SPEC, Figures, loopback_config, rss_kib
from groundstation.client import VehicleClient
from groundstation.link import UdpTransport
from sitl_runner.launcher import SitlProcesses
from sitl_runner.run import fly_mission

PROGRESS_S = 30.0  # wall time between progress lines
SAMPLE_S = 1.0  # wall clock between two readings of the resident sets
WARMUP_FRACTION = 0.1
WINDOW_FRACTION = 0.1  # of the readings: the growth's two windows, first and last
MIN_READINGS = 3  # after the warm-up, for a growth and a slope
MAX_GAP_S = 3.0 * SAMPLE_S  # the last reading at most this long before the sampling stopped
MIB = 1024.0
SERIES_POINTS = 60  # the series in the JSON, thinned to about this many readings
LABELS = {"fw": "firmware", "plant": "plant"}


@dataclass
class Readings:
    """One process's resident set, read only while it ran."""

    wall_s: list[float] = field(default_factory=list)  # since the run's start
    rss_kib: list[int] = field(default_factory=list)
    peak_kib: int = 0  # the kernel's high-water mark (VmHWM) at the last reading
    sampled_until_s: float = math.nan  # when the sampling stopped (the plant had finished)

    def add(self, wall_s: float, rss_kib: int, peak_kib: int) -> None:
        self.wall_s.append(wall_s)
        self.rss_kib.append(rss_kib)
        self.peak_kib = max(self.peak_kib, peak_kib)

    def series_mb(self) -> list[list[float]]:
        """[wall s, MB], thinned to about ``SERIES_POINTS``, the first and the last kept."""
        n = len(self.rss_kib)
        keep = list(range(0, n, max(1, n // SERIES_POINTS)))
        if n and keep[-1] != n - 1:
            keep.append(n - 1)
        return [[round(self.wall_s[i], 1), round(self.rss_kib[i] / MIB, 2)] for i in keep]


def read_while_running(proc: subprocess.Popen[bytes]) -> tuple[int, int] | None:
    """(resident, peak) [KiB] of ``proc`` while it runs; None once it has exited (reaped or
    a zombie) — an exited process has no resident set to report."""
    if proc.poll() is not None:
        return None
    try:
        return rss_kib(proc.pid)
    except OSError:  # ProcessLookupError: it exited between poll() and the read
        return None


def add_process_figures(
    figures: Figures, name: str, r: Readings, wall_s: float, sim_s: float
) -> None:
    """``rss_<name>_{growth_mb, slope_mb_per_sim_h, end_mb, peak_mb}`` from ``r``, each null
    with its reason where the readings cannot give it."""
    label = LABELS.get(name, name)
    growth, slope = f"rss_{name}_growth_mb", f"rss_{name}_slope_mb_per_sim_h"
    end, peak = f"rss_{name}_end_mb", f"rss_{name}_peak_mb"
    if not r.rss_kib:
        for key in (growth, slope, end, peak):
            figures.unmeasured(key, f"no reading of the {label}'s resident set while it ran")
        return
    figures.add(peak, [r.peak_kib / MIB])
    gap = r.sampled_until_s - r.wall_s[-1]
    if not gap <= MAX_GAP_S:  # NaN too: the end of the sampling is not known
        reason = (
            f"the last reading of the {label} was {gap:.1f} s before the sampling stopped "
            f"(more than {MAX_GAP_S:g} s): its end is not known"
        )
        for key in (growth, slope, end):
            figures.unmeasured(key, reason)
        return
    figures.add(end, [r.rss_kib[-1] / MIB])
    first = int(len(r.rss_kib) * WARMUP_FRACTION)
    t = np.array(r.wall_s[first:])
    mb = np.array(r.rss_kib[first:]) / MIB
    if len(mb) < MIN_READINGS:
        reason = f"{len(mb)} readings of the {label} after the warm-up (fewer than {MIN_READINGS})"
        figures.unmeasured(growth, reason)
        figures.unmeasured(slope, reason)
        return
    window = max(1, round(len(r.rss_kib) * WINDOW_FRACTION))
    figures.add(growth, [float(np.median(mb[-window:]) - np.median(mb[:window]))])
    slope_per_wall_s = float(np.polyfit(t, mb, 1)[0])
    figures.add(slope, [slope_per_wall_s * wall_s / sim_s * 3600])


def add_growth_figure(figures: Figures) -> None:
    """``rss_growth_mb``: the larger of the two processes' growth, when both were measured."""
    missing = [n for n in LABELS if f"rss_{n}_growth_mb" not in figures.values]
    if missing:
        names = " and ".join(LABELS[n] for n in missing)
        figures.unmeasured("rss_growth_mb", f"the {names}'s growth was not measured")
        return
    growth = max(figures.values["rss_fw_growth_mb"], figures.values["rss_plant_growth_mb"])
    figures.add("rss_growth_mb", [growth], note="the larger of the two processes' growth")


def measure(sim_s: float) -> tuple[Figures, dict[str, list[list[float]]]]:
    """The figures, and the readings they come from ([wall s, MB], thinned to ~60)."""
    figures = Figures()
    series: dict[str, list[list[float]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        config, gcs_in = loopback_config(
            Path(tmp),
            scenario=SPEC.scenario(),
            fw_params=SPEC.firmware_params(),
            duration_s=sim_s,
            start_paused=True,
        )
        readings = {name: Readings() for name in LABELS}
        t0 = time.perf_counter()
        with UdpTransport(gcs_in) as link, SitlProcesses(config) as procs:
            client = VehicleClient(link)
            fly_mission(SPEC, client)
            procs.release()
            assert procs.firmware is not None and procs.plant is not None
            running = {"fw": procs.firmware, "plant": procs.plant}
            next_sample = next_progress = time.perf_counter()
            while not procs.plant_finished():
                procs.check_alive_firmware()
                client.pump(0.2)
                now = time.perf_counter()
                if now >= next_sample:
                    next_sample = now + SAMPLE_S
                    for name, proc in running.items():
                        reading = read_while_running(proc)
                        if reading is not None:
                            readings[name].add(now - t0, *reading)
                if now >= next_progress:  # a long run says how it goes
                    next_progress = now + PROGRESS_S
                    resident = ", ".join(f"{n} {r.rss_kib[-1] / MIB:.1f} MB" for n, r in
                                         readings.items() if r.rss_kib)  # fmt: skip
                    print(f"bench memory: {now - t0:.0f} s wall, resident {resident}",
                          file=sys.stderr, flush=True)  # fmt: skip
            for r in readings.values():
                r.sampled_until_s = time.perf_counter() - t0
            codes = procs.stop()
        wall_s = time.perf_counter() - t0
        if codes.get("dolphin-plant") != 0 or codes.get("dolphin-fw") != 0:
            raise RuntimeError(f"a process failed during the memory run: {codes}")
        plant = json.loads(config.plant_stats.read_text())
        if abs(float(plant["sim_s"]) - sim_s) > 0.05 or int(plant["frames_dropped"]) != 0:
            raise AssertionError(f"the memory run did not complete cleanly: {plant}")
    for name, r in readings.items():
        add_process_figures(figures, name, r, wall_s, sim_s)
        series[name] = r.series_mb()
    add_growth_figure(figures)
    figures.add("memory_run_sim_s", [sim_s])
    figures.add("memory_run_wall_s", [wall_s])
    return figures, series
