"""What every figure of ``make bench`` shares: the machine it ran on, repeated measurements
with their median and spread, and the processes a figure needs (started and stopped here)."""

from __future__ import annotations

import math
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sitl_runner.launcher import SitlConfig, free_udp_port
from sitl_runner.run import RunSpec

# The paper's mission, as every speed figure flies it.
SPEC = RunSpec(guidance="alos", lookahead_L=1.75, amp_control=True, feedback="ekf", seed=0)
CONTROL_PERIOD_US = 20_000  # the firmware's 50 Hz loop


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict[str, Any]:
    """The machine every figure was measured on."""
    return {
        "node": platform.node(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "cpu_model": _cpu_model(),
        "load_avg_at_start": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }


def machine_label(m: dict[str, Any]) -> str:
    return f"{m['cpus']}-core {m['cpu_model']}, Python {m['python']}, {m['platform']}"


@dataclass
class Figures:
    """Flat numeric figures (the median of the repeats) and, beside each, its spread; and
    the figures that could not be measured, each with its reason (``unmeasured``): the JSON
    holds null for them and ``<name>_reason`` beside, never a number that was not read."""

    values: dict[str, float] = field(default_factory=dict)
    spreads: dict[str, dict[str, float]] = field(default_factory=dict)
    notes: dict[str, str] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)  # unmeasured figure → why

    def unmeasured(self, key: str, reason: str) -> None:
        """``key`` was not measured: null in the JSON, ``key_reason`` saying why."""
        self.values.pop(key, None)
        self.spreads.pop(key, None)
        self.reasons[key] = reason

    def add(self, key: str, samples: Sequence[float], note: str = "") -> float:
        """Record the median of ``samples`` under ``key`` and min/max/n under key_spread."""
        finite = [float(s) for s in samples if math.isfinite(float(s))]
        median = statistics.median(finite) if finite else math.nan
        self.values[key] = median
        self.spreads[key] = {
            "min": min(finite) if finite else math.nan,
            "max": max(finite) if finite else math.nan,
            "n": len(samples),
        }
        if note:
            self.notes[key] = note
        return median

    def add_repeats(self, rows: Sequence[dict[str, float]], note: str = "") -> None:
        """``rows`` are the repeats of one measurement, each a dict of figures."""
        for key in rows[0]:
            self.add(key, [row[key] for row in rows], note)

    def as_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in self.values.items():
            out[key] = value
            out[f"{key}_spread"] = self.spreads[key]
        for key, reason in self.reasons.items():
            out[key] = None
            out[f"{key}_reason"] = reason
        return out


def repeat(n: int, measure: Callable[[], dict[str, float]]) -> list[dict[str, float]]:
    return [measure() for _ in range(n)]


def percentile(values: Sequence[float], q: float) -> float:
    """The q-th percentile (nearest rank) of ``values``; NaN when empty."""
    if not values:
        return math.nan
    ordered = sorted(values)
    rank = max(1, math.ceil(q / 100.0 * len(ordered)))
    return float(ordered[min(rank, len(ordered)) - 1])


@contextmanager
def cpu_burner() -> Iterator[subprocess.Popen[bytes]]:
    """A subprocess that keeps one core busy (pure Python loop) until the block ends."""
    proc = subprocess.Popen(
        [sys.executable, "-c", "while True:\n    pass\n"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        time.sleep(0.5)  # let it get going before the measurement starts
        yield proc
    finally:
        proc.terminate()
        try:
            proc.wait(5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def rss_kib(pid: int) -> tuple[int, int]:
    """(resident now, peak resident) of process ``pid`` [KiB], from /proc (Linux).

    ProcessLookupError when ``pid`` is not running: gone, or exited but not yet reaped (a
    zombie's status has no memory lines — read as 0 they made an exited plant's last
    reading 0 MB and its growth −237 MB, issue 28 item 5)."""
    rss = hwm = None
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            rss = int(line.split()[1])
        elif line.startswith("VmHWM:"):
            hwm = int(line.split()[1])
    if rss is None or hwm is None:
        raise ProcessLookupError(f"process {pid} is not running (no resident set)")
    return rss, hwm


def loopback_config(run_dir: Path, **settings: Any) -> tuple[SitlConfig, str]:
    """Both processes on free loopback ports in ``run_dir``, with ``settings``; and the
    ``udpin:`` address where the ground station listens for the firmware."""
    gcs_port = free_udp_port()
    config = SitlConfig(
        run_dir=run_dir,
        zenoh_port=0,  # a free one (SitlProcesses.start)
        gcs_urls=(f"udpout:127.0.0.1:{gcs_port}",),
        **settings,
    )
    return config, f"udpin:127.0.0.1:{gcs_port}"
