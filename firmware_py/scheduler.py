"""Fixed-rate task scheduler on an injected clock, modelled on ArduPilot's AP_Scheduler.

The scheduler is a table you can read: each ``Task`` has a rate [Hz] and a time budget [µs].
The driver calls ``run_loop(now_us)`` once per loop period — in lockstep ``now_us`` is the
simulation time of the sensor frame, in real time it is the wall-clock timer — and the
scheduler runs every task that is due, the first task (the control tick) on every loop.
A due task whose budget no longer fits in what is left of the period waits for the next
loop, and that wait is counted as a slip; a task that takes longer than its budget counts
an overrun. Work time is measured with a separate injected ``timer`` (µs) so that tests can
drive both clocks by hand.

Statistics use fixed-size histograms: nothing grows while the vehicle runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

LONG_LOOP_FACTOR = 1.2  # a loop period longer than this × nominal is a "long loop"


@dataclass(frozen=True)
class Task:
    name: str
    rate_hz: float  # how often it should run [Hz], ≤ the loop rate
    budget_us: int  # longest it may take [µs]
    run: Callable[[int], None]  # called with the schedule time now_us [µs]


class Histogram:
    """Durations [µs] in fixed bins, for percentiles without storing samples."""

    def __init__(self, bin_us: int = 10, n_bins: int = 10_000) -> None:
        self.bin_us = bin_us
        self.counts: npt.NDArray[np.int64] = np.zeros(n_bins + 1, dtype=np.int64)
        self.count = 0
        self.total_us = 0
        self.max_us = 0
        self.min_us = math.inf

    def add(self, value_us: int) -> None:
        self.counts[min(max(value_us, 0) // self.bin_us, len(self.counts) - 1)] += 1
        self.count += 1
        self.total_us += value_us
        self.max_us = max(self.max_us, value_us)
        self.min_us = min(self.min_us, value_us)

    def percentile(self, q: float) -> float:
        """Upper edge of the bin holding the q-th percentile [µs] (NaN when empty)."""
        if self.count == 0:
            return math.nan
        rank = math.ceil(q / 100.0 * self.count)
        cumulative = np.cumsum(self.counts)
        index = int(np.searchsorted(cumulative, max(rank, 1)))
        return float(min((index + 1) * self.bin_us, self.max_us))

    @property
    def mean_us(self) -> float:
        return self.total_us / self.count if self.count else math.nan


@dataclass
class TaskStats:
    runs: int = 0
    overruns: int = 0  # runs longer than the budget
    slips: int = 0  # loops in which the task was due but had to wait
    time: Histogram = field(default_factory=Histogram)


@dataclass(frozen=True)
class LoopReport:
    loops: int
    long_loops: int  # periods longer than 1.2 × nominal
    overruns: int  # loops whose work took longer than the period
    period_us_p50: float
    period_us_p99: float
    period_us_max: float
    period_dev_us_p50: float  # |period − nominal| [µs of the schedule clock]
    period_dev_us_p99: float
    period_dev_us_max: float
    work_us_p50: float
    work_us_p99: float
    work_us_max: float
    work_us_mean: float


class Scheduler:
    def __init__(self, tasks: Sequence[Task], loop_hz: int, timer: Callable[[], int]) -> None:
        if not tasks:
            raise ValueError("the scheduler needs at least the control task")
        if loop_hz <= 0:
            raise ValueError(f"loop rate must be positive, got {loop_hz}")
        self.tasks = tuple(tasks)
        self.loop_hz = loop_hz
        self.period_us = 1_000_000 // loop_hz
        self._timer = timer
        self._interval = []
        for task in self.tasks:
            if not 0.0 < task.rate_hz <= loop_hz:
                raise ValueError(f"task {task.name}: rate must be in (0, {loop_hz}] Hz")
            self._interval.append(max(1, round(loop_hz / task.rate_hz)))
        self.stats = {task.name: TaskStats() for task in self.tasks}
        self._last_run_loop = [-(10**9)] * len(self.tasks)
        self._loop = 0
        self._last_now_us: int | None = None
        self.period = Histogram(bin_us=50, n_bins=20_000)
        self.period_dev = Histogram(bin_us=10, n_bins=10_000)  # how steady the loop is
        self.work = Histogram(bin_us=5, n_bins=20_000)
        self.long_loops = 0
        self.loop_overruns = 0

    def run_loop(self, now_us: int) -> None:
        """Run one loop: the first task always, then every due task that fits."""
        start = self._timer()
        if self._last_now_us is not None:
            period = now_us - self._last_now_us
            self.period.add(period)
            self.period_dev.add(abs(period - self.period_us))
            if period > LONG_LOOP_FACTOR * self.period_us:
                self.long_loops += 1
        self._last_now_us = now_us
        for n, task in enumerate(self.tasks):
            if self._loop - self._last_run_loop[n] < self._interval[n]:
                continue
            stats = self.stats[task.name]
            if n > 0 and self._timer() - start + task.budget_us > self.period_us:
                stats.slips += 1
                continue
            t0 = self._timer()
            task.run(now_us)
            took = self._timer() - t0
            stats.runs += 1
            stats.time.add(took)
            if took > task.budget_us:
                stats.overruns += 1
            self._last_run_loop[n] = self._loop
        work = self._timer() - start
        self.work.add(work)
        if work > self.period_us:
            self.loop_overruns += 1
        self._loop += 1

    def report(self) -> LoopReport:
        return LoopReport(
            loops=self._loop,
            long_loops=self.long_loops,
            overruns=self.loop_overruns,
            period_us_p50=self.period.percentile(50),
            period_us_p99=self.period.percentile(99),
            period_us_max=float(self.period.max_us),
            period_dev_us_p50=self.period_dev.percentile(50),
            period_dev_us_p99=self.period_dev.percentile(99),
            period_dev_us_max=float(self.period_dev.max_us),
            work_us_p50=self.work.percentile(50),
            work_us_p99=self.work.percentile(99),
            work_us_max=float(self.work.max_us),
            work_us_mean=self.work.mean_us,
        )

    def table(self) -> str:
        """The task table with its counters, for logs and the ground station."""
        rows = [f"{'task':<16}{'Hz':>7}{'budget µs':>11}{'runs':>9}{'overruns':>10}{'slips':>7}"]
        for task in self.tasks:
            s = self.stats[task.name]
            rows.append(
                f"{task.name:<16}{task.rate_hz:>7g}{task.budget_us:>11}"
                f"{s.runs:>9}{s.overruns:>10}{s.slips:>7}"
            )
        return "\n".join(rows)
