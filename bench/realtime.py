"""Real time: how steady the firmware's 50 Hz loop is, and how far the speed-up can go.

Both processes run with ``--realtime`` (the plant steps on the wall clock, the firmware on
its own fixed-rate timer with the latest frame) while the ground station uploads the
paper's mission, arms and starts it, so the loop does its full work. The firmware's
scheduler measures every loop period on the wall clock; the figures are the deviation of
the period from nominal (p50, p99, max), long loops (> 1.2 × period) and overruns (work
longer than the period), from its ``--stats-json``.

**Steady** at speed-up X (nominal period P = 20 ms / X of wall clock) means all of:

* the firmware's period deviation p99 ≤ 10 % of P (``STEADY_DEV_FRACTION``),
* long loops ≤ 1 % of the firmware's loops (``STEADY_LONG_FRACTION``),
* the plant kept up: its real-time factor ≥ 95 % of X (``STEADY_RTF_FRACTION``) and at
  most 1 % of its steps started more than a period late (``STEADY_OVERRUN_FRACTION``).

The plant's steps that found no new answer ("missed") are reported but not part of the
verdict: plant and firmware run two free-running clocks of the same period, and how often
an answer lands just after the plant's step depends on their phase, which is different in
every run (0–15 % of the steps at 1× here), not on how steady either loop is.

The search doubles X from 1 while the run is steady, then bisects (geometrically) between
the last steady and the first unsteady speed-up ``BISECTIONS`` times.
"""

from __future__ import annotations

import json
import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bench.common import CONTROL_PERIOD_US, SPEC, Figures, cpu_burner, loopback_config
from groundstation.client import VehicleClient
from groundstation.link import UdpTransport
from sitl_runner.launcher import SitlProcesses
from sitl_runner.run import fly_mission

STEADY_DEV_FRACTION = 0.10
STEADY_LONG_FRACTION = 0.01
STEADY_RTF_FRACTION = 0.95
STEADY_OVERRUN_FRACTION = 0.01
STEADY_DEFINITION = (
    "steady at speed-up X (period P = 20 ms / X): firmware loop period deviation p99 <= "
    f"{STEADY_DEV_FRACTION:.0%} of P, long loops (> 1.2 P) <= {STEADY_LONG_FRACTION:.0%} of "
    f"loops, plant real-time factor >= {STEADY_RTF_FRACTION:.0%} of X, plant steps started "
    f"over a period late <= {STEADY_OVERRUN_FRACTION:.0%}"
)
MAX_SPEEDUP = 64.0
BISECTIONS = 3


@dataclass(frozen=True)
class RealtimeRun:
    speedup: float
    wall_s: float
    dev_us_p50: float  # firmware loop period deviation from nominal, wall clock [µs]
    dev_us_p99: float
    dev_us_max: float
    loops: int
    long_loops: int
    overruns: int
    plant_rtf: float
    plant_steps: int
    plant_missed: int
    plant_overruns: int

    @property
    def period_us(self) -> float:
        return CONTROL_PERIOD_US / self.speedup

    @property
    def steady(self) -> bool:
        return (
            self.dev_us_p99 <= STEADY_DEV_FRACTION * self.period_us
            and self.long_loops <= STEADY_LONG_FRACTION * max(self.loops, 1)
            and self.plant_rtf >= STEADY_RTF_FRACTION * self.speedup
            and self.plant_overruns <= STEADY_OVERRUN_FRACTION * max(self.plant_steps, 1)
        )

    def figures(self) -> dict[str, float]:
        return {
            "dev_us_p50": self.dev_us_p50,
            "dev_us_p99": self.dev_us_p99,
            "dev_us_max": self.dev_us_max,
            "long_loops": float(self.long_loops),
            "overruns": float(self.overruns),
            "loops": float(self.loops),
            "plant_missed": float(self.plant_missed),
            "plant_overruns": float(self.plant_overruns),
            "plant_rtf": self.plant_rtf,
        }


def run(speedup: float, wall_s: float) -> RealtimeRun:
    """Both processes in real time at ``speedup`` for ``wall_s`` of wall clock."""
    with tempfile.TemporaryDirectory() as tmp:
        config, gcs_in = loopback_config(
            Path(tmp),
            realtime=True,
            speedup=speedup,
            scenario=SPEC.scenario(),
            fw_params=SPEC.firmware_params(),
            duration_s=wall_s * speedup,
        )
        with UdpTransport(gcs_in) as link, SitlProcesses(config) as procs:
            client = VehicleClient(link)
            fly_mission(SPEC, client)
            deadline = time.monotonic() + 2.0 * wall_s + 30.0
            while not procs.plant_finished():
                procs.check_alive_firmware()
                client.pump(0.2)
                if time.monotonic() > deadline:
                    raise TimeoutError(f"the real-time run at ×{speedup:g} did not end")
            codes = procs.stop()
        if codes.get("dolphin-plant") != 0 or codes.get("dolphin-fw") != 0:
            raise RuntimeError(f"a process failed in the real-time run: {codes}")
        fw: dict[str, Any] = json.loads(config.fw_stats.read_text())
        plant: dict[str, Any] = json.loads(config.plant_stats.read_text())
    loop = fw["control_loop"]
    return RealtimeRun(
        speedup=speedup,
        wall_s=wall_s,
        # the scheduler's clock runs at the speed-up: its µs are 1/X wall µs
        dev_us_p50=float(loop["period_dev_us_p50"]) / speedup,
        dev_us_p99=float(loop["period_dev_us_p99"]) / speedup,
        dev_us_max=float(loop["period_dev_us_max"]) / speedup,
        loops=int(loop["loops"]),
        long_loops=int(loop["long_loops"]),
        overruns=int(loop["overruns"]),
        plant_rtf=float(plant["rtf"]),
        plant_steps=int(plant["steps"]),
        plant_missed=int(plant["counters"]["missed"]),
        plant_overruns=int(plant["overruns"]),
    )


def steadiness(repeat: int, wall_s: float) -> Figures:
    """The loop at 1× for ``wall_s``, idle and with the other core loaded."""
    figures = Figures()
    for label in ("idle", "loaded"):
        rows = []
        for _ in range(repeat):
            if label == "loaded":
                with cpu_burner():
                    rows.append(run(1.0, wall_s).figures())
            else:
                rows.append(run(1.0, wall_s).figures())
        for key in rows[0]:
            figures.add(f"rt_{label}_{key}", [r[key] for r in rows])
    for key in ("dev_us_p50", "dev_us_p99", "dev_us_max", "long_loops", "overruns"):
        figures.values[f"rt_period_{key}"] = figures.values[f"rt_idle_{key}"]
        figures.spreads[f"rt_period_{key}"] = figures.spreads[f"rt_idle_{key}"]
    return figures


def search(repeat: int, wall_s: float) -> tuple[Figures, list[dict[str, float]]]:
    """The largest steady speed-up, then ``repeat`` runs at it; and the trials made."""
    trials: list[dict[str, float]] = []

    def trial(x: float) -> bool:
        r = run(x, wall_s)
        trials.append({"speedup": x, "steady": float(r.steady), **r.figures()})
        return r.steady

    steady, unsteady = 0.0, math.inf
    x = 1.0
    while x <= MAX_SPEEDUP:
        if trial(x):
            steady, x = x, 2.0 * x
        else:
            unsteady = x
            break
    if steady > 0.0 and math.isfinite(unsteady):
        for _ in range(BISECTIONS):
            mid = round(math.sqrt(steady * unsteady), 1)
            if not steady < mid < unsteady:
                break
            if trial(mid):
                steady = mid
            else:
                unsteady = mid
    figures = Figures()
    figures.add("rtf_realtime_steady", [steady], note="the largest steady speed-up found")
    if steady > 0.0:
        runs = [run(steady, wall_s) for _ in range(repeat)]
        figures.add("rtf_realtime", [r.plant_rtf for r in runs])
        figures.add("rtf_realtime_steady_runs", [float(sum(r.steady for r in runs))])
        figures.add("rtf_realtime_dev_us_p99", [r.dev_us_p99 for r in runs])
    return figures, trials
