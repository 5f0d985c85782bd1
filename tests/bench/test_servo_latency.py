"""bench/servo_latency.py: the plant applies the newest answer that has arrived."""

import numpy as np
import pytest

from bench.servo_latency import LateServoSim, parse_histogram
from sitl_runner.run import RunSpec


def test_the_plant_applies_the_newest_answer_arrived() -> None:
    delays = iter([2, 0, 3, 1, 0, 0])
    spec = RunSpec(seed=0)
    sim = LateServoSim(lambda: next(delays), spec.scenario(), spec.firmware_params())
    sim.exchange()
    applied = []
    for _ in range(6):
        sim.advance()
        applied.append(sim.applied[0] if sim.applied is not None else None)
    # frame 0 arrives at 2, frame 1 at 1, frame 2 at 5, frame 3 at 4, frames 4 and 5 at once
    assert applied == [None, 1, 1, 1, 4, 5]
    assert len(sim.yaw_radps) == 6 and np.isfinite(sim.yaw_radps).all()


def test_a_histogram_is_checked() -> None:
    ages, p = parse_histogram("0:1,2:3")
    assert list(ages) == [0, 2] and list(p) == [0.25, 0.75]
    for bad in ("", "-1:3", "0:0", "1:-2"):
        with pytest.raises(ValueError):
            parse_histogram(bad)
