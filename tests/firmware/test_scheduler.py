import pytest

from firmware_py.scheduler import Scheduler, Task


class FakeTimer:
    """Work-time clock driven by the tasks themselves: each task advances it by its cost."""

    def __init__(self) -> None:
        self.now_us = 0

    def __call__(self) -> int:
        return self.now_us


def make(costs: dict[str, int], timer: FakeTimer, log: list[str]):
    def task(name: str):
        def run(now_us: int) -> None:
            log.append(name)
            timer.now_us += costs[name]

        return run

    return [
        Task("control", 50, 2000, task("control")),
        Task("telemetry", 10, 3000, task("telemetry")),
        Task("heartbeat", 1, 500, task("heartbeat")),
    ]


def test_tasks_run_at_their_rates() -> None:
    timer, log = FakeTimer(), []
    sched = Scheduler(
        make({"control": 100, "telemetry": 50, "heartbeat": 10}, timer, log), 50, timer
    )
    for k in range(100):  # 2 s of loops
        sched.run_loop(k * 20_000)
    assert sched.stats["control"].runs == 100
    assert sched.stats["telemetry"].runs == 20
    assert sched.stats["heartbeat"].runs == 2
    assert all(s.overruns == 0 and s.slips == 0 for s in sched.stats.values())
    report = sched.report()
    assert report.loops == 100 and report.long_loops == 0 and report.overruns == 0
    assert report.period_us_p50 == pytest.approx(20_000, abs=50)


def test_overruns_are_counted_per_task() -> None:
    timer, log = FakeTimer(), []
    sched = Scheduler(
        make({"control": 2500, "telemetry": 50, "heartbeat": 10}, timer, log), 50, timer
    )
    for k in range(10):
        sched.run_loop(k * 20_000)
    assert sched.stats["control"].overruns == 10
    assert sched.stats["telemetry"].overruns == 0


def test_a_task_that_does_not_fit_slips_to_the_next_loop() -> None:
    timer, log = FakeTimer(), []
    costs = {"control": 18_000, "telemetry": 50, "heartbeat": 10}
    sched = Scheduler(make(costs, timer, log), 50, timer)
    sched.run_loop(0)  # control leaves 2 ms; telemetry's 3 ms budget does not fit
    assert log == ["control", "heartbeat"]
    assert sched.stats["telemetry"].slips == 1
    costs["control"] = 100
    sched.run_loop(20_000)
    assert log[-2:] == ["control", "telemetry"]  # ran one loop late


def test_long_loops_and_loop_overruns() -> None:
    timer, log = FakeTimer(), []
    costs = {"control": 100, "telemetry": 50, "heartbeat": 10}
    sched = Scheduler(make(costs, timer, log), 50, timer)
    times = [0, 20_000, 40_000, 65_000, 85_000, 105_000]  # one period of 25 ms > 1.2 × 20 ms
    for t in times:
        sched.run_loop(t)
    costs["control"] = 21_000
    sched.run_loop(125_000)
    report = sched.report()
    assert report.long_loops == 1
    assert report.overruns == 1
    assert report.period_us_max == 25_000
    assert "control" in sched.table() and "slips" in sched.table()


def test_period_deviation_is_measured_both_ways_from_the_nominal_period() -> None:
    timer, log = FakeTimer(), []
    sched = Scheduler(
        make({"control": 100, "telemetry": 50, "heartbeat": 10}, timer, log), 50, timer
    )
    # periods 20.0, 19.7 (early), 20.4 (late), 20.0 ms: deviations 0, 300, 400, 0 µs
    for t in (0, 20_000, 39_700, 60_100, 80_100):
        sched.run_loop(t)
    report = sched.report()
    assert report.period_dev_us_max == 400
    assert report.period_dev_us_p50 <= 10  # half the loops were on time (10 µs bins)
    assert 300 <= report.period_dev_us_p99 <= 400
    assert report.long_loops == 0


def test_bad_tables_are_refused() -> None:
    timer = FakeTimer()
    with pytest.raises(ValueError, match="at least"):
        Scheduler([], 50, timer)
    with pytest.raises(ValueError, match="rate"):
        Scheduler([Task("fast", 100, 10, lambda now: None)], 50, timer)
