"""Depth over the ground-station link (issue 25), as ArduSub does it: the depth as a
negative altitude in GLOBAL_POSITION_INT and VFR_HUD, roll and pitch in ATTITUDE, the
external pressure sensor as SCALED_PRESSURE2, DEPTH_HOLD by its ArduSub number, and a
target depth by SET_POSITION_TARGET_GLOBAL_INT's altitude."""

from __future__ import annotations

import math

import pytest

from firmware_py.comms.codec import mavlink
from tests.firmware.vehicle_bench import VehicleBench

RHO_G_HPA_PER_M = 998.2 * 9.80665 / 100.0


def at_depth(depth_m: float) -> VehicleBench:
    bench = VehicleBench()
    bench.pressure_hpa = 1013.25 + RHO_G_HPA_PER_M * depth_m
    pitch = math.radians(4.0)
    bench.accel = (9.80665 * math.sin(pitch), 0.0, -9.80665 * math.cos(pitch))
    bench.frames(1.0)
    return bench


def test_telemetry_carries_depth_as_a_negative_altitude_and_the_attitude() -> None:
    bench = at_depth(0.2)
    gpi = bench.last("GLOBAL_POSITION_INT")
    assert gpi.relative_alt == -200 and gpi.alt == 488_000 - 200
    assert bench.last("VFR_HUD").alt == pytest.approx(-0.2, abs=1e-3)
    assert bench.last("LOCAL_POSITION_NED").z == pytest.approx(0.2, abs=1e-3)
    assert bench.last("ATTITUDE").pitch == pytest.approx(math.radians(4.0), abs=1e-4)
    pressure = bench.last("SCALED_PRESSURE2")
    assert pressure.press_abs == pytest.approx(bench.pressure_hpa, abs=1e-3)
    assert pressure.temperature == 2000


def set_mode(bench: VehicleBench, custom_mode: int) -> None:
    bench.send(
        mavlink.MAVLink_command_long_message(
            1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0,
            mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode, 0, 0, 0, 0, 0,
        )
    )  # fmt: skip
    bench.link(0.1)


def depth_target(bench: VehicleBench, alt_m: float, frame: int) -> None:
    bench.send(
        mavlink.MAVLink_set_position_target_global_int_message(
            0, 1, 1, frame, 0b110111111011, 0, 0, alt_m, 0, 0, 0, 0, 0, 0, 0, 0
        )
    )
    bench.link(0.1)


def test_depth_hold_is_ardusubs_alt_hold_and_takes_a_target_depth() -> None:
    bench = at_depth(0.2)
    ctrl = bench.controller
    assert ctrl.arm() == ""
    set_mode(bench, 2)  # MAVProxy's "mode alt_hold"
    assert ctrl.modes.id.name == "DEPTH_HOLD"
    assert bench.last("HEARTBEAT").custom_mode == 2
    assert bench.last("CURRENT_MODE").standard_mode == mavlink.MAV_STANDARD_MODE_ALTITUDE_HOLD
    depth_target(bench, -0.3, mavlink.MAV_FRAME_GLOBAL_INT)
    assert ctrl.depth.target_m == pytest.approx(0.3)
    assert any("holding depth 0.30 m" in t for t in bench.texts())
    depth_target(bench, -0.5, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)  # the floor
    assert ctrl.depth.target_m == pytest.approx(0.3)
    said = "".join(bench.texts())  # (long texts come in 50-character chunks)
    assert "depth target refused" in said and "FENCE_DPT_MAX" in said
