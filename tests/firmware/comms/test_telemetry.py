"""Telemetry as stock ground stations read it (firmware_py/app/telemetry.py): what MAVSDK's
mission progress and MAVProxy's console make of MISSION_CURRENT and SYS_STATUS."""

from __future__ import annotations

from typing import Any

from firmware_py.app.telemetry import LoopFigures, Telemetry
from firmware_py.comms.codec import mavlink
from firmware_py.comms.gcs import GcsEndpoint
from firmware_py.comms.geo import global_to_ned
from firmware_py.controller import Controller
from firmware_py.messages import PositionFix, SensorFrame
from firmware_py.modes import ModeId
from firmware_py.tick_types import FailsafeKind
from tests.firmware.comms.wire import HOME, Wire, count, paper_mission


class Vehicle:
    """A controller on truth feedback (fixes are the position), its endpoint and telemetry."""

    def __init__(self) -> None:
        self.wire = Wire()
        self.ctrl = Controller()
        assert self.ctrl.params.set("EST_TYPE", 0).ok
        self.out: list[Any] = []
        self.endpoint = GcsEndpoint.create(self.ctrl, self.out.append, say=self.ctrl.say)
        self.telemetry = Telemetry(
            self.ctrl, self.endpoint, self.out.append, lambda: LoopFigures(0, 0.0, 0, 0, 0, True)
        )
        self.t_us = 0

    def at(self, north: float, east: float) -> None:
        self.t_us += 20_000
        self.ctrl.tick(SensorFrame(self.t_us, 0.0, 0.0, PositionFix(self.t_us, north, east)))

    def upload(self, items: list[Any]) -> None:
        self.endpoint.handle(self.wire.up(count(len(items))), 0.0)
        while self.out[-1].get_type() == "MISSION_REQUEST_INT":
            seq = self.out[-1].seq
            self.endpoint.handle(self.wire.up(items[seq]), 0.0)
        acks = [m for m in self.out if m.get_type() == "MISSION_ACK"]
        assert [a.type for a in acks] == [mavlink.MAV_MISSION_ACCEPTED]

    def stream(self, msg_id: int) -> Any:
        (msg,) = self.telemetry.message(msg_id, 0)
        return self.wire.down(msg)


def test_mission_current_stays_on_the_last_item_after_the_mission() -> None:
    v = Vehicle()
    items = paper_mission(5)
    v.upload(items)
    v.at(1.0, 1.0)
    assert v.ctrl.arm() == "" and v.ctrl.start_mission() == ""
    current = v.stream(mavlink.MAVLINK_MSG_ID_MISSION_CURRENT)
    assert (current.seq, current.total) == (0, 5)
    last = global_to_ned(HOME, items[-1].x / 1e7, items[-1].y / 1e7)
    for _ in range(3):
        v.at(*last)  # at the last waypoint: every segment's end is passed
    assert v.ctrl.guidance_state.finished and v.ctrl.modes.id is ModeId.HOLD
    # MAVSDK: progress = MISSION_CURRENT.seq unless it is the last reached seq; 0 would send
    # a finished mission back to "item 0 of 5", and MAVProxy would print "waypoint 0"
    current = v.stream(mavlink.MAVLINK_MSG_ID_MISSION_CURRENT)
    assert (current.seq, current.total) == (4, 5)
    assert current.mission_state == mavlink.MISSION_STATE_COMPLETE
    assert current.mission_mode == 0  # HOLD is not the mission mode
    # a restart goes back to the first item
    assert v.ctrl.start_mission() == ""
    assert v.stream(mavlink.MAVLINK_MSG_ID_MISSION_CURRENT).seq == 0


def test_sys_status_reports_the_pool_fence_healthy_until_it_is_breached() -> None:
    # MAVProxy's fence module says "fence breach" when this health bit is clear
    v = Vehicle()
    fence = mavlink.MAV_SYS_STATUS_GEOFENCE
    status = v.stream(mavlink.MAVLINK_MSG_ID_SYS_STATUS)
    assert status.onboard_control_sensors_health & fence
    assert status.onboard_control_sensors_present & status.onboard_control_sensors_enabled & fence
    v.ctrl.raise_failsafe("fence: north edge 0.10 m ahead", FailsafeKind.FENCE, hold=True)
    assert not v.stream(mavlink.MAVLINK_MSG_ID_SYS_STATUS).onboard_control_sensors_health & fence
    assert v.ctrl.params.set("FENCE_ENABLE", 0).ok
    v.ctrl.clear_failsafe()
    status = v.stream(mavlink.MAVLINK_MSG_ID_SYS_STATUS)
    assert status.onboard_control_sensors_health & fence  # absent, and healthy
    assert not status.onboard_control_sensors_present & fence


def test_estimator_status_reports_the_ekfs_health() -> None:
    # Given the EKF as estimator, fed a consistent stream at rest
    ctrl = Controller()
    assert ctrl.params.set("EST_TYPE", 1).ok
    out: list[Any] = []
    endpoint = GcsEndpoint.create(ctrl, out.append, say=ctrl.say)
    telemetry = Telemetry(ctrl, endpoint, out.append, lambda: LoopFigures(0, 0.0, 0, 0, 0, True))
    (before,) = telemetry.message(mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS, 0)
    assert before.flags == 0  # nothing is good before the first fix
    for k in range(1, 101):
        fix = PositionFix(k * 20_000, 2.0, 1.0) if k % 10 == 0 else None
        ctrl.tick(SensorFrame(k * 20_000, 0.0, 0.3, fix))
    (msg,) = telemetry.message(mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS, 2000)
    msg = Wire().down(msg)
    # then it says position and attitude are good, with the gate's ratios and a sigma
    assert msg.flags & mavlink.ESTIMATOR_POS_HORIZ_ABS and msg.flags & mavlink.ESTIMATOR_ATTITUDE
    assert not msg.flags & mavlink.ESTIMATOR_GPS_GLITCH
    assert 0.0 <= msg.pos_horiz_ratio < 1.0 and 0.0 < msg.pos_horiz_accuracy < 0.2
    names = {
        Wire().down(m).name
        for m in telemetry.message(mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT, 2000)
    }
    assert {"EKF_GREJ", "EKF_HREJ", "EKF_DR_S"} <= names


def test_current_mode_is_sent_on_every_mode_change_and_names_the_intended_mode() -> None:
    v = Vehicle()
    v.upload(paper_mission(5))
    v.at(1.0, 1.0)
    v.out.clear()
    v.telemetry.events()
    first = [v.wire.down(m) for m in v.out if m.get_type() == "CURRENT_MODE"]
    assert [(m.custom_mode, m.standard_mode) for m in first] == [(0, 0)]  # STANDBY, custom
    v.out.clear()
    v.telemetry.events()
    assert not [m for m in v.out if m.get_type() == "CURRENT_MODE"]  # no change, no event
    auto = mavlink.MAVLink_command_long_message(
        1, 1, mavlink.MAV_CMD_DO_SET_STANDARD_MODE, 0, mavlink.MAV_STANDARD_MODE_MISSION,
        0, 0, 0, 0, 0, 0,
    )  # fmt: skip
    assert v.ctrl.arm() == ""
    v.endpoint.handle(v.wire.up(auto), 0.0)
    v.out.clear()
    v.telemetry.events()
    (now,) = [v.wire.down(m) for m in v.out if m.get_type() == "CURRENT_MODE"]
    assert (now.custom_mode, now.standard_mode, now.intended_custom_mode) == (
        3,
        mavlink.MAV_STANDARD_MODE_MISSION,
        3,
    )
    v.ctrl.raise_failsafe("test", FailsafeKind.SENSOR)  # the vehicle leaves AUTO by itself
    v.out.clear()
    v.telemetry.events()
    (fs,) = [v.wire.down(m) for m in v.out if m.get_type() == "CURRENT_MODE"]
    assert (fs.custom_mode, fs.intended_custom_mode) == (9, 3)  # FAILSAFE; AUTO was asked
