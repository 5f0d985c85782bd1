"""Real time runs on the frames' clock (issue 28, item 3; docs/reliability.md).

In real time the plant steps on the wall clock and does not wait for the firmware, so a tick
may come late (frames pile up, the newest wins) or with no new frame at all (the plant was
late). Each tick must integrate the time that passed on the vehicle — the difference of
the frames' ``time_usec`` — not the time of a timer of the firmware's own: the two drift
apart on a busy machine (a ×4 run measured 298 s of firmware clock against 200 s simulated),
and then the estimator predicts a heading the compass, stamped on the plant's clock, never
confirms. These tests drive the vehicle by hand, on simulated time only.
"""

import math

import numpy as np

from firmware_py.app.vehicle import LINK_HZ
from firmware_py.comms.geo import ned_to_global, to_e7
from firmware_py.ekf import EkfEstimator
from firmware_py.guidance import WaypointPath
from firmware_py.modes import ModeId
from tests.firmware.vehicle_bench import FRAME_US, MAG_GAUSS, VehicleBench

TURN_RADPS = 3.0  # the head yaws this fast within a tail beat (up to 4.5 rad/s in lockstep)


def turning_payload(bench: VehicleBench, t_us: int) -> bytes:
    """A frame of a vehicle at (5, 1) m turning at TURN_RADPS: compass and gyro agree."""
    psi = math.remainder(TURN_RADPS * t_us * 1e-6, 2 * math.pi)
    lat, lon = ned_to_global(bench.home, 5.0, 1.0)
    tx = bench.plant_tx
    gps = tx.hil_gps_encode(
        t_us, 3, to_e7(lat), to_e7(lon), 488000, 10, 65535, 65535, 0, 0, 0, 65535, 10
    )
    sensor = tx.hil_sensor_encode(
        t_us, 0.0, 0.0, -9.8, 0.0, 0.0, TURN_RADPS,
        MAG_GAUSS * math.cos(psi), -MAG_GAUSS * math.sin(psi), 0.4,
        1013.0, 0.0, 0.0, 20.0, 0x1FFF,
    )  # fmt: skip
    return bytes(gps.pack(tx)) + bytes(sensor.pack(tx))


class Timer:
    """The firmware's own clock: one loop period of 20 ms per tick, whatever the frames say."""

    def __init__(self) -> None:
        self.us = 0

    def __call__(self) -> int:
        self.us += FRAME_US
        return self.us


def late_and_stale(seed: int, ticks: int) -> list[int]:
    """Frames arriving before each tick of a busy machine: none (the plant was late: a
    stale tick), one, or up to four (the firmware was late: the newest wins)."""
    rng = np.random.default_rng(seed)
    return [int(n) for n in rng.choice([0, 1, 1, 2, 3, 4], size=ticks)]


def test_a_late_tick_integrates_the_frames_time_and_a_stale_tick_none() -> None:
    bench = VehicleBench()
    bench.frames(0.5)
    ctrl = bench.controller
    ctrl.set_mission(WaypointPath(np.array([[5.0, 1.0], [12.0, 1.0]])))
    assert ctrl.arm() == "" and ctrl.start_mission() == ""
    bench.frames(1.0)
    assert ctrl.modes.id == ModeId.AUTO
    vehicle, timer = bench.vehicle, Timer()
    omega = 2 * math.pi * ctrl.config.cpg.freq_hz
    ticked_usec = ctrl.last.time_usec if ctrl.last is not None else 0
    for arriving in late_and_stale(seed=1, ticks=200):
        for _ in range(arriving):
            vehicle.on_sensor_payload_realtime(bench.payload(bench.t_us, 5.0, 1.0, 0.0))
            bench.t_us += FRAME_US
        phase = ctrl._cpg.phase_rad[0]
        vehicle.tick_realtime(timer())
        frame_usec = bench.t_us - FRAME_US  # the newest frame
        advanced = (ctrl._cpg.phase_rad[0] - phase) % (2 * math.pi)
        # the phases start locked to their lag pattern: the first advances at exactly ω
        expected = (omega * (frame_usec - ticked_usec) * 1e-6) % (2 * math.pi)
        assert math.isclose(advanced, expected, abs_tol=1e-9), (arriving, advanced, expected)
        ticked_usec = frame_usec
        bench.link(1.0 / LINK_HZ)
    counters = vehicle.frames.counters
    assert counters.stale_ticks > 20 and counters.skipped > 50  # both cases were met


def test_the_estimator_keeps_a_fast_turn_through_late_and_stale_ticks() -> None:
    bench = VehicleBench(EST_TYPE=1)
    vehicle, timer = bench.vehicle, Timer()
    for _ in range(50):  # the filter starts on the first frames, one tick each
        vehicle.on_sensor_payload_realtime(turning_payload(bench, bench.t_us))
        bench.t_us += FRAME_US
        vehicle.tick_realtime(timer())
    estimator = bench.controller.estimator
    assert isinstance(estimator, EkfEstimator) and estimator.valid
    accepted = estimator.heading.accepted
    errors = []
    for arriving in late_and_stale(seed=2, ticks=500):
        for _ in range(arriving):
            vehicle.on_sensor_payload_realtime(turning_payload(bench, bench.t_us))
            bench.t_us += FRAME_US
        vehicle.tick_realtime(timer())
        truth_rad = TURN_RADPS * (bench.t_us - FRAME_US) * 1e-6  # at the newest frame
        errors.append(math.remainder(estimator.estimate.psi_rad - truth_rad, 2 * math.pi))
        bench.link(1.0 / LINK_HZ)
    # every compass sample a tick saw was fused, none rejected; the estimate turns with it
    assert estimator.heading.rejected == 0
    assert estimator.heading.accepted - accepted == sum(1 for n in late_and_stale(2, 500) if n)
    assert max(abs(e) for e in errors) < math.radians(1.0)
    assert estimator.valid and bench.controller.failsafes == {}
