"""Commands → COMMAND_ACK, against the real controller, through real pymavlink bytes."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.generator.mavcrc import x25crc

from firmware_py.comms.codec import (
    MAVLINK_MSG_ID_PROTOCOL_VERSION,
    MAVLink_protocol_version_message,
    mavlink,
)
from firmware_py.comms.commands import (
    CAPABILITIES,
    CommandHandler,
    heartbeat_message,
    mode_from_do_set_mode,
)
from firmware_py.comms.mission_server import MissionServer
from firmware_py.comms.streams import StreamRates
from firmware_py.controller import Controller
from firmware_py.guidance.path import WaypointPath
from firmware_py.messages import PositionFix, SensorFrame
from firmware_py.modes import ModeId
from firmware_py.tick_types import Severity
from tests.firmware.comms.wire import HOME, VEHICLE, Wire, command_long, count, paper_mission

C = mavlink
ARMED = C.MAV_MODE_FLAG_SAFETY_ARMED
CUSTOM = C.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


class Bench:
    def __init__(self) -> None:
        self.wire = Wire()
        self.out: list[Any] = []
        self.said: list[tuple[Severity, str]] = []
        self.controller = Controller()
        self.rates = StreamRates()
        self.current: list[int] = []
        send = self.send
        self.mission = MissionServer(
            send=send,
            home=lambda: HOME,
            on_mission=self.controller.set_mission,
            say=self.say,
            set_current=lambda wp: self.current.append(wp) or "",
        )
        self.handler = CommandHandler(
            self.controller,
            send=send,
            say=self.say,
            rates=self.rates,
            home=lambda: HOME,
            mission=self.mission,
            extra_message=lambda msg_id: (
                heartbeat_message(self.controller.modes.id, False) if msg_id == 0 else None
            ),
        )

    def send(self, msg: Any) -> None:
        self.out.append(self.wire.down(msg))

    def say(self, severity: Severity, text: str) -> None:
        self.said.append((severity, text))

    def command(self, command: int, *params: float, **kwargs: Any) -> list[Any]:
        self.out.clear()
        assert self.handler.handle(self.wire.up(command_long(command, *params, **kwargs)), 0.0)
        return list(self.out)

    def ack(self, command: int, *params: float) -> int:
        replies = self.command(command, *params)
        assert replies[0].get_type() == "COMMAND_ACK" and replies[0].command == command
        assert (replies[0].target_system, replies[0].target_component) == (255, 190)
        return int(replies[0].result)

    def navigate(self) -> None:
        fix = PositionFix(0, 1.0, 1.0)
        self.controller.tick(SensorFrame(0, 0.0, 0.0, fix))

    def load_mission(self) -> None:
        self.controller.set_mission(WaypointPath(np.array([[0.0, 0.0], [10.0, 0.0]])))


def test_arming_is_refused_without_a_position_and_accepted_with_one() -> None:
    bench = Bench()
    assert bench.ack(C.MAV_CMD_COMPONENT_ARM_DISARM, 1) == C.MAV_RESULT_FAILED
    assert not bench.controller.modes.armed
    # the controller queued the reason for the telemetry task's STATUSTEXT
    assert "no valid position" in bench.controller.statustext[-1][1]
    bench.navigate()
    assert bench.ack(C.MAV_CMD_COMPONENT_ARM_DISARM, 1) == C.MAV_RESULT_ACCEPTED
    assert bench.controller.modes.armed
    assert bench.ack(C.MAV_CMD_COMPONENT_ARM_DISARM, 0) == C.MAV_RESULT_ACCEPTED
    assert not bench.controller.modes.armed


def test_force_arming_does_not_bypass_the_checks() -> None:
    bench = Bench()
    assert bench.ack(C.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196) == C.MAV_RESULT_FAILED


@pytest.mark.parametrize("param1", [0.5, 2.0, math.nan, -1.0])
def test_arm_with_a_nonsense_param_is_denied(param1: float) -> None:
    bench = Bench()
    assert bench.ack(C.MAV_CMD_COMPONENT_ARM_DISARM, param1) == C.MAV_RESULT_DENIED
    assert "param1" in bench.said[-1][1]


def test_mission_start_needs_a_mission_and_arming() -> None:
    bench = Bench()
    bench.navigate()
    bench.controller.arm()
    assert bench.ack(C.MAV_CMD_MISSION_START) == C.MAV_RESULT_FAILED
    bench.load_mission()
    assert bench.ack(C.MAV_CMD_MISSION_START) == C.MAV_RESULT_ACCEPTED
    assert bench.controller.modes.id is ModeId.AUTO


@pytest.mark.parametrize(
    ("params", "mode", "who"),
    [
        ((CUSTOM | ARMED, 4, 4), ModeId.AUTO, "MAVSDK start_mission (PX4 auto/mission)"),
        ((CUSTOM | ARMED | C.MAV_MODE_FLAG_HIL_ENABLED, 4, 4), ModeId.AUTO, "MAVSDK, HITL"),
        ((CUSTOM | ARMED, 4, 3), ModeId.HOLD, "MAVSDK pause_mission (PX4 auto/loiter)"),
        ((CUSTOM, 3, 0), ModeId.AUTO, "MAVProxy `mode auto` (ArduSub AUTO)"),
        ((CUSTOM, 16, 0), ModeId.HOLD, "MAVProxy `mode poshold` (ArduSub POSHOLD)"),
    ],
)
def test_do_set_mode_understands_stock_ground_stations(
    params: tuple[float, float, float], mode: ModeId, who: str
) -> None:
    assert mode_from_do_set_mode(*params) is mode, who
    bench = Bench()
    bench.navigate()
    bench.load_mission()
    bench.controller.arm()
    assert bench.ack(C.MAV_CMD_DO_SET_MODE, *params) == C.MAV_RESULT_ACCEPTED, who
    assert bench.controller.modes.id is mode


@pytest.mark.parametrize(
    "params",
    [
        (0, 3, 0),  # no custom-mode flag
        (CUSTOM, 7, 0),  # no such mode
        (CUSTOM, 4, 5),  # PX4 auto/RTL
        (CUSTOM, 19, 0),  # ArduSub MANUAL: no such mode here
        (CUSTOM, 3, 1),  # a sub mode we do not have
        (CUSTOM, math.nan, 0),
        (math.inf, 3, 0),
        (CUSTOM, 2.5, 0),
    ],
)
def test_do_set_mode_denies_modes_this_vehicle_does_not_have(params: tuple[float, ...]) -> None:
    bench = Bench()
    assert bench.ack(C.MAV_CMD_DO_SET_MODE, *params) == C.MAV_RESULT_DENIED
    assert bench.controller.modes.id is ModeId.STANDBY
    assert bench.said[-1][0] == Severity.WARNING


def test_a_refused_transition_fails_with_the_controllers_reason() -> None:
    bench = Bench()
    assert bench.ack(C.MAV_CMD_DO_SET_MODE, CUSTOM, int(ModeId.AUTO)) == C.MAV_RESULT_FAILED
    assert "arm first" in bench.controller.statustext[-1][1]


def test_set_message_interval_edits_the_stream_table() -> None:
    bench = Bench()
    attitude = C.MAVLINK_MSG_ID_ATTITUDE
    assert bench.ack(C.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, 50_000) == C.MAV_RESULT_ACCEPTED
    assert bench.rates.interval_us(attitude) == 50_000
    assert bench.ack(C.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, -1) == C.MAV_RESULT_ACCEPTED
    assert bench.rates.interval_s(attitude) is None
    assert bench.ack(C.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, 0) == C.MAV_RESULT_ACCEPTED
    assert bench.rates.interval_us(attitude) == 100_000  # the default
    reply = bench.command(C.MAV_CMD_GET_MESSAGE_INTERVAL, attitude)
    assert [m.get_type() for m in reply] == ["COMMAND_ACK", "MESSAGE_INTERVAL"]
    assert (reply[1].message_id, reply[1].interval_us) == (attitude, 100_000)


@pytest.mark.parametrize(
    ("msg_id", "interval"),
    [
        (C.MAVLINK_MSG_ID_HEARTBEAT, -1),  # the GCS would lose the vehicle
        (C.MAVLINK_MSG_ID_RC_CHANNELS, 100_000),  # not a stream of ours
        (C.MAVLINK_MSG_ID_ATTITUDE, math.nan),
        (C.MAVLINK_MSG_ID_ATTITUDE, 10),  # 100 kHz
        (C.MAVLINK_MSG_ID_ATTITUDE, -5),
        (math.nan, 100_000),
    ],
)
def test_set_message_interval_denies_nonsense(msg_id: float, interval: float) -> None:
    bench = Bench()
    version = bench.rates.version
    assert bench.ack(C.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval) == C.MAV_RESULT_DENIED
    assert bench.rates.version == version


def test_autopilot_version_declares_what_we_implement() -> None:
    bench = Bench()
    for request in (
        (C.MAV_CMD_REQUEST_MESSAGE, C.MAVLINK_MSG_ID_AUTOPILOT_VERSION),
        (C.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1),
    ):
        ack, version = bench.command(*request)
        assert ack.result == C.MAV_RESULT_ACCEPTED
        assert version.get_type() == "AUTOPILOT_VERSION"
        assert version.capabilities == CAPABILITIES
    caps = version.capabilities
    assert caps & C.MAV_PROTOCOL_CAPABILITY_MISSION_INT  # MAVSDK refuses missions without it
    assert caps & C.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    assert not caps & C.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert caps & C.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE  # the pool, served read only
    assert caps & C.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY  # served empty
    assert not caps & C.MAV_PROTOCOL_CAPABILITY_FTP
    assert version.flight_sw_version >> 16 == 0x0001  # 0.1.x


def test_protocol_version_is_answered_as_mavlink_2() -> None:
    # QGroundControl asks for it at connect; without an answer it assumes MAVLink 1 and
    # never loads the fence (tests/firmware/comms/test_qgc_connect.py)
    bench = Bench()
    for request in (
        (C.MAV_CMD_REQUEST_MESSAGE, MAVLINK_MSG_ID_PROTOCOL_VERSION),
        (C.MAV_CMD_REQUEST_PROTOCOL_VERSION, 1),
    ):
        ack, reply = bench.command(*request)  # packed and parsed on the wire
        assert ack.result == C.MAV_RESULT_ACCEPTED
        assert reply.get_type() == "PROTOCOL_VERSION"
        assert (reply.version, reply.min_version, reply.max_version) == (200, 200, 200)
        assert list(reply.spec_version_hash) == [0] * 8
    assert bench.ack(C.MAV_CMD_REQUEST_PROTOCOL_VERSION, 0) == C.MAV_RESULT_DENIED


def test_protocol_versions_wire_format_is_the_definitions() -> None:
    # CRC_EXTRA as mavgen derives it from minimal.xml's definition (wire order: the uint16
    # fields, then the arrays with their lengths); checked on a message pymavlink ships
    def crc_extra(name: str, fields: list[tuple[str, str, int]]) -> int:
        crc = x25crc()
        crc.accumulate_str(name + " ")
        for ctype, field, length in fields:
            crc.accumulate_str(f"{ctype} {field} ")
            if length:
                crc.accumulate([length])
        return (crc.crc & 0xFF) ^ (crc.crc >> 8)

    current_mode = [("uint32_t", "custom_mode", 0), ("uint32_t", "intended_custom_mode", 0)]
    current_mode.append(("uint8_t", "standard_mode", 0))
    assert crc_extra("CURRENT_MODE", current_mode) == C.MAVLink_current_mode_message.crc_extra
    fields = [("uint16_t", n, 0) for n in ("version", "min_version", "max_version")]
    fields += [("uint8_t", n, 8) for n in ("spec_version_hash", "library_version_hash")]
    cls = MAVLink_protocol_version_message
    assert crc_extra("PROTOCOL_VERSION", fields) == cls.crc_extra == 217
    assert cls.unpacker.size == 22  # MAVLINK_MSG_ID_300_LEN
    assert C.mavlink_map[MAVLINK_MSG_ID_PROTOCOL_VERSION] is cls


def test_home_position_on_request_and_for_mavproxy() -> None:
    bench = Bench()
    for request in (
        (C.MAV_CMD_GET_HOME_POSITION,),
        (C.MAV_CMD_REQUEST_MESSAGE, C.MAVLINK_MSG_ID_HOME_POSITION),
    ):
        ack, home = bench.command(*request)
        assert ack.result == C.MAV_RESULT_ACCEPTED
        assert (home.latitude, home.longitude, home.altitude) == (473977420, 85455940, 488000)


def test_request_message_uses_the_telemetry_builders_and_denies_the_rest() -> None:
    bench = Bench()
    _, heartbeat = bench.command(C.MAV_CMD_REQUEST_MESSAGE, C.MAVLINK_MSG_ID_HEARTBEAT)
    assert heartbeat.get_type() == "HEARTBEAT"
    assert bench.ack(C.MAV_CMD_REQUEST_MESSAGE, C.MAVLINK_MSG_ID_VFR_HUD) == C.MAV_RESULT_DENIED
    assert bench.ack(C.MAV_CMD_REQUEST_MESSAGE, math.inf) == C.MAV_RESULT_DENIED


def test_set_mission_current_by_command() -> None:
    bench = Bench()
    assert bench.ack(C.MAV_CMD_DO_SET_MISSION_CURRENT, 1) == C.MAV_RESULT_DENIED  # no mission
    for msg in [count(4), *paper_mission(4)]:
        bench.mission.handle(bench.wire.up(msg), 0.0)
    ack, current = bench.command(C.MAV_CMD_DO_SET_MISSION_CURRENT, 2)
    assert ack.result == C.MAV_RESULT_ACCEPTED
    assert current.get_type() == "MISSION_CURRENT" and current.seq == 2
    assert bench.current == [2]
    assert bench.ack(C.MAV_CMD_DO_SET_MISSION_CURRENT, 4) == C.MAV_RESULT_DENIED


def test_unknown_commands_are_unsupported_and_wrong_targets_ignored() -> None:
    bench = Bench()
    assert bench.ack(C.MAV_CMD_NAV_TAKEOFF) == C.MAV_RESULT_UNSUPPORTED
    assert bench.ack(12345) == C.MAV_RESULT_UNSUPPORTED
    assert bench.command(C.MAV_CMD_COMPONENT_ARM_DISARM, 1, target=(7, 1)) == []
    assert bench.command(C.MAV_CMD_COMPONENT_ARM_DISARM, 1, target=(1, 100)) == []
    assert bench.handler.counters.ignored == 2


def test_command_int_is_handled_like_command_long() -> None:
    bench = Bench()
    bench.navigate()
    msg = mavlink.MAVLink_command_int_message(
        *VEHICLE, 0, C.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 1, 0, 0, 0, 0, 0, 0
    )
    bench.handler.handle(bench.wire.up(msg), 0.0)
    assert bench.out[0].result == C.MAV_RESULT_ACCEPTED and bench.controller.modes.armed


@pytest.mark.parametrize("mode", list(ModeId))
def test_heartbeat_is_a_generic_submarine_with_our_custom_mode(mode: ModeId) -> None:
    armed = mode is not ModeId.STANDBY
    msg = Wire().down(heartbeat_message(mode, armed))
    assert (msg.type, msg.autopilot) == (C.MAV_TYPE_SUBMARINE, C.MAV_AUTOPILOT_GENERIC)
    assert msg.custom_mode == int(mode)
    assert bool(msg.base_mode & ARMED) == armed and msg.base_mode & CUSTOM
    # what MAVProxy shows: pymavlink names a submarine's custom modes after ArduSub's
    assert (
        mavutil.mode_string_v10(msg)
        == {0: "STABILIZE", 2: "ALT_HOLD", 3: "AUTO", 9: "SURFACE", 16: "POSHOLD", 25: "Mode(25)"}[
            int(mode)
        ]
    )
