"""Resident memory of dolphin-fw and dolphin-plant over a long lockstep run.

The two processes fly the paper's mission and then hold (the vehicle armed in HOLD: the
estimator, CPG and servo mapping still run every tick) for ``sim_s`` simulated seconds in
lockstep — one simulated hour by default — while the ground station stays connected and
telemetry flows. Every ``SAMPLE_S`` of wall clock the resident
set of both is read from /proc. The growth is the resident set at the end minus the one
after the warm-up (the first ``WARMUP_FRACTION`` of the run: imports, first allocations,
the sample buffers filling up); the slope is a least-squares line through the readings
after the warm-up, in MB per simulated hour; the peak is the kernel's high-water mark.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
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
MIB = 1024.0


def measure(sim_s: float) -> tuple[Figures, dict[str, list[list[float]]]]:
    """The figures, and the resident sets over the run ([wall s, MB], thinned to ~60)."""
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
        samples: dict[str, list[tuple[float, int]]] = {"fw": [], "plant": []}
        hwm: dict[str, int] = {}
        t0 = time.perf_counter()
        with UdpTransport(gcs_in) as link, SitlProcesses(config) as procs:
            client = VehicleClient(link)
            fly_mission(SPEC, client)
            procs.release()
            assert procs.firmware is not None and procs.plant is not None
            pids = {"fw": procs.firmware.pid, "plant": procs.plant.pid}
            next_sample = next_progress = time.perf_counter()
            while not procs.plant_finished():
                procs.check_alive_firmware()
                client.pump(0.2)
                now = time.perf_counter()
                if now >= next_sample:
                    next_sample = now + SAMPLE_S
                    for name, pid in pids.items():
                        try:
                            rss, peak = rss_kib(pid)
                        except OSError:
                            continue  # it has just exited
                        samples[name].append((now - t0, rss))
                        hwm[name] = peak
                if now >= next_progress:  # a long run says how it goes
                    next_progress = now + PROGRESS_S
                    resident = ", ".join(f"{n} {rows[-1][1] / MIB:.1f} MB" for n, rows in
                                         samples.items() if rows)  # fmt: skip
                    print(f"bench memory: {now - t0:.0f} s wall, resident {resident}",
                          file=sys.stderr, flush=True)  # fmt: skip
            codes = procs.stop()
        wall_s = time.perf_counter() - t0
        if codes.get("dolphin-plant") != 0 or codes.get("dolphin-fw") != 0:
            raise RuntimeError(f"a process failed during the memory run: {codes}")
        plant = json.loads(config.plant_stats.read_text())
        if abs(float(plant["sim_s"]) - sim_s) > 0.05 or int(plant["frames_dropped"]) != 0:
            raise AssertionError(f"the memory run did not complete cleanly: {plant}")
    for name, rows in samples.items():
        warm = rows[int(len(rows) * WARMUP_FRACTION) :]
        start, end = warm[0][1], warm[-1][1]
        figures.add(f"rss_{name}_growth_mb", [(end - start) / MIB])
        t = np.array([r[0] for r in warm])
        mb = np.array([r[1] for r in warm]) / MIB
        slope_per_wall_s = float(np.polyfit(t, mb, 1)[0]) if len(warm) > 2 else float("nan")
        figures.add(f"rss_{name}_slope_mb_per_sim_h", [slope_per_wall_s * wall_s / sim_s * 3600])
        series[name] = [
            [round(a, 1), round(b / MIB, 2)] for a, b in rows[:: max(1, len(rows) // 60)]
        ]
        figures.add(f"rss_{name}_end_mb", [end / MIB])
        figures.add(f"rss_{name}_peak_mb", [hwm[name] / MIB])
    growth = max(figures.values["rss_fw_growth_mb"], figures.values["rss_plant_growth_mb"])
    figures.add("rss_growth_mb", [growth], note="the larger of the two processes' growth")
    figures.add("memory_run_sim_s", [sim_s])
    figures.add("memory_run_wall_s", [wall_s])
    return figures, series
