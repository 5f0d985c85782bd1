import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from firmware_py.servo import ServoChannel, ServoConfig, ServoState, neutral_pulses, servo_step


def test_nominal_mapping_10_us_per_degree() -> None:
    cfg = ServoConfig()
    angles = np.radians([0, 10, -10, 30, -30, 45, 60, 0, 0])
    _, pwm = servo_step(ServoState.initial(), angles, 0.02, cfg)
    assert pwm == (1500, 1600, 1400, 1800, 1200, 1950, 2100, 1500, 1500)


def test_reversed_channel_and_own_trim() -> None:
    channels = list(ServoConfig().channels)
    channels[0] = ServoChannel(min_us=900, trim_us=1520, max_us=2100, reversed=True)
    cfg = ServoConfig(channels=tuple(channels))
    _, pwm = servo_step(ServoState.initial(), np.radians([20, 0, 0, 0, 0, 0, 0, 0, 0]), 0.02, cfg)
    assert pwm[0] == 1320


def test_angles_past_the_mechanical_limit_are_clamped_and_counted() -> None:
    cfg = ServoConfig()  # 800–2200 µs = ±70°
    state = ServoState.initial()
    angles = np.radians([80, -90, 0, 0, 0, 0, 0, 0, 0])
    state, pwm = servo_step(state, angles, 0.02, cfg)
    assert pwm[:2] == (2200, 800)
    assert list(state.clamped) == [1, 1, 0, 0, 0, 0, 0, 0, 0]
    state, _ = servo_step(state, angles, 0.02, cfg)
    assert list(state.clamped[:2]) == [2, 2]


def test_slew_limit() -> None:
    channels = tuple(ServoChannel(slew_dps=100.0) for _ in range(9))
    cfg = ServoConfig(channels=channels)
    state = ServoState.initial()
    target = np.radians(np.full(9, 50.0))
    pulses = []
    for _ in range(30):
        state, pwm = servo_step(state, target, 0.02, cfg)
        pulses.append(pwm[0])
    assert pulses[0] == 1520  # 100 °/s × 20 ms = 2° = 20 µs
    assert pulses[9] == 1700
    assert pulses[-1] == 2000  # reaches the target and stays


def test_nan_holds_the_previous_command_and_counts_a_fault() -> None:
    cfg = ServoConfig()
    state, _ = servo_step(ServoState.initial(), np.radians(np.full(9, 10.0)), 0.02, cfg)
    angles = np.radians(np.full(9, 20.0))
    angles[3] = math.nan
    state, pwm = servo_step(state, angles, 0.02, cfg)
    assert pwm[3] == 1600 and pwm[0] == 1700
    assert state.faults[3] == 1 and sum(state.faults) == 1


@given(st.lists(st.floats(-10, 10), min_size=9, max_size=9))
def test_pulses_always_within_limits(angles: list[float]) -> None:
    cfg = ServoConfig()
    _, pwm = servo_step(ServoState.initial(), np.array(angles), 0.02, cfg)
    for p, ch in zip(pwm, cfg.channels, strict=True):
        assert ch.min_us <= p <= ch.max_us


def test_invalid_configuration_is_refused() -> None:
    with pytest.raises(ValueError, match="min < trim < max"):
        ServoChannel(min_us=1600, trim_us=1500, max_us=2000)
    with pytest.raises(ValueError, match="at least one channel"):
        ServoConfig(channels=())
    three = ServoConfig(channels=(ServoChannel(),) * 3)  # any vehicle's count
    assert servo_step(ServoState.initial(3), [0.1, 0.0, -0.1], 0.02, three)[1] == (1557, 1500, 1443)
    with pytest.raises(ValueError, match="shape"):
        servo_step(ServoState.initial(), np.zeros(7), 0.02, ServoConfig())
    assert neutral_pulses(ServoConfig()) == (1500,) * 9
