"""SCHED_LOOP_HZ (issue 14, item 9): read once, after the saved parameters and the start-up
overrides, reboot-required afterwards; the plant's frame period must agree with it."""

from __future__ import annotations

from firmware_py.app.vehicle import VehicleOptions
from tests.firmware.vehicle_bench import FRAME_US, VehicleBench


def test_the_loop_rate_comes_from_the_overrides_and_sizes_everything() -> None:
    # dolphin-fw used to size the schedulers before applying --param, so an override
    # reached the real-time timer but not the scheduler or the frame tracker.
    bench = VehicleBench(VehicleOptions(param_overrides=(("SCHED_LOOP_HZ", 25.0),)))
    vehicle = bench.vehicle
    assert vehicle.loop_hz == 25
    assert vehicle.control.period_us == 40_000 and vehicle.frames.period_us == 40_000


def test_a_loop_rate_set_while_running_waits_for_the_next_start() -> None:
    bench = VehicleBench()
    assert bench.controller.params.set("SCHED_LOOP_HZ", 100).ok
    bench.link(0.5)
    assert bench.vehicle.loop_hz == 50 and bench.vehicle.control.period_us == 20_000
    assert any("SCHED_LOOP_HZ" in t and "next start" in t for t in bench.texts())


def test_a_plant_stepping_at_another_period_is_refused() -> None:
    bench = VehicleBench(VehicleOptions(param_overrides=(("SCHED_LOOP_HZ", 100.0),)))
    bench.frames(0.1)  # frames FRAME_US = 20 ms apart; we run at 10 ms
    assert FRAME_US == 20_000
    assert "20 ms" in bench.vehicle.period_error and "10 ms" in bench.vehicle.period_error
    answered = len(bench.servo_out)
    bench.frames(0.1)
    assert len(bench.servo_out) == answered  # no more answers: the plant times out
    assert any("SCHED_LOOP_HZ" in t for t in bench.texts())


def test_a_real_time_loop_that_cannot_keep_up_says_so() -> None:
    # Issue 18: a busy machine made a real-time run slow without a word from the vehicle.
    bench = VehicleBench()
    vehicle = bench.vehicle
    now_us = 0

    def loops(n: int, period_us: int) -> None:
        nonlocal now_us
        for _ in range(n):
            now_us += period_us
            vehicle.control.run_loop(now_us)

    vehicle.check_realtime_pace(0.0, 4.0)
    loops(250, 20_000)  # 5 s on time
    vehicle.check_realtime_pace(5.0, 4.0)
    assert vehicle.pace_warnings == 0
    loops(200, 20_000)
    loops(50, 30_000)  # 50 of the next 250 periods run long
    vehicle.check_realtime_pace(7.0, 4.0)  # within the window: not yet judged
    assert vehicle.pace_warnings == 0
    vehicle.check_realtime_pace(10.0, 4.0)
    assert vehicle.pace_warnings == 1
    bench.link(0.5)  # the STATUSTEXT goes out on the link loop
    assert any("real time x4 not kept: 50/250 loops late" in t for t in bench.texts())
