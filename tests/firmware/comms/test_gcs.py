"""The endpoint as the firmware process uses it: whole stock-GCS sessions, heartbeats, and a
property-based fuzz of every message type it handles."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from firmware_py.comms.codec import mavlink
from firmware_py.comms.gcs import GcsEndpoint
from firmware_py.comms.param_server import ParamServer
from firmware_py.config import controller_config, new_param_store
from firmware_py.controller import Controller
from firmware_py.messages import PositionFix, SensorFrame
from firmware_py.modes import ModeId
from tests.firmware.comms.wire import (
    VEHICLE,
    Wire,
    clear_all,
    command_long,
    count,
    gcs_heartbeat,
    item_int,
    paper_mission,
    same_items,
    stored,
)

C = mavlink


class Session:
    """A firmware-side endpoint for a real controller, and a GCS talking to it over bytes."""

    def __init__(self, state_dir: Path | None = None) -> None:
        self.wire = Wire()
        self.out: list[Any] = []
        self.controller = Controller()
        self.controller.tick(SensorFrame(0, 0.0, 0.0, PositionFix(0, 1.0, 1.0)))  # nav valid
        self.endpoint = GcsEndpoint.create(self.controller, self.send, state_dir=state_dir)
        self.now = 0.0

    def send(self, msg: Any) -> None:
        self.out.append(self.wire.down(msg))

    def gcs(self, msg: Any) -> list[Any]:
        self.out.clear()
        self.endpoint.handle(self.wire.up(msg), self.now)
        self.endpoint.poll(self.now)
        return list(self.out)

    def tick(self, seconds: float) -> list[Any]:
        self.out.clear()
        self.now += seconds
        self.endpoint.poll(self.now)
        return list(self.out)


def test_a_mavsdk_style_session_uploads_arms_and_starts() -> None:
    s = Session()
    # MAVSDK on connect: AUTOPILOT_VERSION (it needs the mission-int bit)
    _, version = s.gcs(command_long(C.MAV_CMD_REQUEST_MESSAGE, 148))
    assert version.capabilities & C.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    # mission_raw.upload_mission: MISSION_COUNT, then items on MISSION_REQUEST_INT
    mission = paper_mission(12)
    (req,) = s.gcs(count(12))
    while req.get_type() == "MISSION_REQUEST_INT":
        replies = s.gcs(mission[req.seq])
        req = replies[0]
    assert req.get_type() == "MISSION_ACK" and req.type == C.MAV_MISSION_ACCEPTED
    assert s.controller.mission is not None and s.controller.mission.n_waypoints == 12
    # action.arm, then mission_raw.start_mission = DO_SET_MODE PX4 auto/mission
    assert s.gcs(command_long(400, 1))[0].result == C.MAV_RESULT_ACCEPTED
    flags = C.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | C.MAV_MODE_FLAG_SAFETY_ARMED
    assert s.gcs(command_long(C.MAV_CMD_DO_SET_MODE, flags, 4, 4))[0].result == 0
    assert s.controller.modes.id is ModeId.AUTO


def test_a_mavproxy_style_session_loads_a_wpl_file_arms_and_sets_auto() -> None:
    s = Session()
    s.gcs(gcs_heartbeat())
    # param fetch, then `param set WP_RADIUS 0.3` (a REAL32 PARAM_SET)
    values = s.gcs(mavlink.MAVLink_param_request_list_message(*VEHICLE))
    while s.endpoint.params.streaming:
        values += s.tick(0.02)
    assert len(values) == len(s.controller.params)
    (value,) = s.gcs(mavlink.MAVLink_param_set_message(*VEHICLE, b"WP_RADIUS", 0.3, 9))
    assert value.param_value == 0.30000001192092896
    # `wp load`: MISSION_CLEAR_ALL, MISSION_COUNT, MISSION_ITEM_INT on either request kind
    # (MAVProxy 1.8.75 serves both), with item 0 the home line of the QGC WPL file and
    # frame 3 (relative alt) × 1e7
    mission = paper_mission(6)
    wpl = [item_int(0, mission[0].x, mission[0].y, frame=C.MAV_FRAME_GLOBAL)] + [
        item_int(i + 1, m.x, m.y, frame=C.MAV_FRAME_GLOBAL_RELATIVE_ALT, current=0)
        for i, m in enumerate(mission)
    ]
    assert s.gcs(clear_all())[0].type == C.MAV_MISSION_ACCEPTED
    replies = s.gcs(count(len(wpl)))
    while replies[0].get_type() == "MISSION_REQUEST_INT":
        replies = s.gcs(wpl[replies[0].seq])
    assert replies[0].type == C.MAV_MISSION_ACCEPTED
    # home item 0 and waypoint 1 coincide: one path waypoint
    assert s.controller.mission is not None and s.controller.mission.n_waypoints == 6
    # `arm throttle`, `mode auto` (ArduSub's number 3 for a submarine)
    assert s.gcs(command_long(400, 1))[0].result == C.MAV_RESULT_ACCEPTED
    assert s.gcs(command_long(C.MAV_CMD_DO_SET_MODE, 1, 3))[0].result == C.MAV_RESULT_ACCEPTED
    assert s.controller.modes.id is ModeId.AUTO
    # MAVProxy asks for HOME_POSITION every 2 s until it has one
    _, home = s.gcs(command_long(C.MAV_CMD_GET_HOME_POSITION))
    assert home.get_type() == "HOME_POSITION"


def test_statustext_goes_out_on_the_link_by_default() -> None:
    s = Session()
    replies = s.gcs(count(5000))
    kinds = [r.get_type() for r in replies]
    assert kinds == ["MISSION_ACK", "STATUSTEXT"]
    assert replies[1].severity == C.MAV_SEVERITY_WARNING and "5000 items" in replies[1].text


def test_long_statustext_is_sent_in_chunks() -> None:
    s = Session()
    long_name = "X" * 16
    replies = s.gcs(mavlink.MAVLink_param_set_message(*VEHICLE, long_name.encode(), 1.0, 9))
    text = "".join(r.text for r in replies)
    assert long_name in text
    assert all(r.get_type() == "STATUSTEXT" for r in replies)


def test_gcs_heartbeats_are_tracked_for_the_gcs_lost_failsafe() -> None:
    s = Session()
    assert s.endpoint.gcs_heartbeat_age_s(0.0) == math.inf
    s.now = 3.0
    s.gcs(gcs_heartbeat())
    assert s.endpoint.gcs_last_heartbeat_s == 3.0
    assert s.endpoint.gcs_heartbeat_age_s(4.5) == 1.5
    # another vehicle's heartbeat is not a ground station
    s.now = 9.0
    s.gcs(mavlink.MAVLink_heartbeat_message(C.MAV_TYPE_SUBMARINE, 0, 0, 0, 0, 3))
    assert s.endpoint.gcs_last_heartbeat_s == 3.0


def test_our_own_messages_echoed_back_are_ignored() -> None:
    s = Session()
    echo = Wire(gcs=VEHICLE)
    s.endpoint.handle(echo.up(command_long(400, 1)), 0.0)
    assert s.out == [] and s.endpoint.counters.own_echo == 1


def test_state_is_saved_and_restored_across_a_restart(tmp_path: Path) -> None:
    s = Session(tmp_path)
    s.gcs(mavlink.MAVLink_param_set_message(*VEHICLE, b"HOME_LAT_FRAC", 0.4, 9))
    mission = paper_mission(5)
    (req,) = s.gcs(count(5))
    while req.get_type() == "MISSION_REQUEST_INT":
        req = s.gcs(mission[req.seq])[0]
    restarted = Session(tmp_path)
    assert restarted.endpoint.load_state() == []
    assert restarted.controller.params["HOME_LAT_FRAC"] == 0.4000000059604645
    assert same_items(restarted.endpoint.mission.items, stored(mission))
    assert restarted.controller.mission is not None


def test_damaged_state_files_are_reported_not_fatal(tmp_path: Path) -> None:
    (tmp_path / "params.json").write_bytes(b"{")
    (tmp_path / "mission.json").write_bytes(b"[")
    warnings = Session(tmp_path).endpoint.load_state()
    assert len(warnings) == 2 and "defaults kept" in warnings[0]


# -- fuzz ----------------------------------------------------------------------------------
NAMES = [name.encode() for name in new_param_store()] + [b"", b"NOPE", b"\xff\xfe" * 8]
COMMANDS = [300, 400, 176, 224, 410, 510, 511, 512, 520, 22, 0, 65535]
INT_RANGES = {
    "uint8_t": (0, 2**8 - 1),
    "int8_t": (-(2**7), 2**7 - 1),
    "uint16_t": (0, 2**16 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "uint32_t": (0, 2**32 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "uint64_t": (0, 2**64 - 1),
}
FUZZED = [
    mavlink.MAVLink_mission_count_message,
    mavlink.MAVLink_mission_item_int_message,
    mavlink.MAVLink_mission_item_message,
    mavlink.MAVLink_mission_request_list_message,
    mavlink.MAVLink_mission_request_int_message,
    mavlink.MAVLink_mission_request_message,
    mavlink.MAVLink_mission_clear_all_message,
    mavlink.MAVLink_mission_set_current_message,
    mavlink.MAVLink_mission_ack_message,
    mavlink.MAVLink_mission_write_partial_list_message,
    mavlink.MAVLink_param_request_list_message,
    mavlink.MAVLink_param_request_read_message,
    mavlink.MAVLink_param_set_message,
    mavlink.MAVLink_command_long_message,
    mavlink.MAVLink_command_int_message,
    mavlink.MAVLink_heartbeat_message,
]
ODD_FLOATS = st.one_of(
    st.floats(width=32),
    st.sampled_from([0.0, 1.0, 3.0, 4.0, -1.0, math.nan, math.inf, -math.inf, 1e38]),
)


def field_strategy(name: str, ftype: str, length: int) -> st.SearchStrategy[Any]:
    if name == "target_system":
        return st.sampled_from([0, 1, 1, 1, 2, 255])
    if name == "target_component":
        return st.sampled_from([0, 1, 1, 5])
    if name == "param_id":
        return st.one_of(st.sampled_from(NAMES), st.binary(max_size=16))
    if name == "command":
        return st.one_of(st.sampled_from(COMMANDS), st.integers(0, 65535))
    if name in ("seq", "count", "mission_type", "frame", "current", "param_type", "type"):
        low, high = INT_RANGES[ftype]
        return st.one_of(st.integers(0, 6), st.integers(low, high))
    if name in ("x", "y") and ftype == "int32_t":
        return st.one_of(st.integers(473977000, 473978000), st.integers(-(2**31), 2**31 - 1))
    if ftype == "char":
        return st.binary(max_size=length)
    base = ODD_FLOATS if ftype in ("float", "double") else st.integers(*INT_RANGES[ftype])
    return st.lists(base, min_size=length, max_size=length) if length else base


def message_strategy(cls: Any) -> st.SearchStrategy[Any]:
    fields = {}
    for name, ftype in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        length = cls.array_lengths[cls.ordered_fieldnames.index(name)]
        fields[name] = field_strategy(name, ftype, length)
    return st.builds(cls, **fields)


ANY_MESSAGE = st.one_of([message_strategy(cls) for cls in FUZZED])


@settings(max_examples=150, deadline=None, derandomize=True)
@given(st.lists(st.tuples(ANY_MESSAGE, st.floats(0.0, 2.0)), min_size=1, max_size=25))
def test_no_well_formed_message_makes_the_endpoint_fail(messages: list[Any]) -> None:
    wire = Wire()
    sent: list[Any] = []
    controller = Controller()
    endpoint = GcsEndpoint.create(controller, lambda m: sent.append(m.pack(wire.vehicle_tx)))
    now = 0.0
    for msg, dt in messages:
        now += dt
        endpoint.handle(wire.up(msg), now)
        endpoint.poll(now)
    for _ in range(20):  # long enough for any transfer to finish or time out (_INT, legacy)
        now += 1.5
        endpoint.poll(now)
    assert endpoint.errors == 0, endpoint.last_error
    # whatever the vehicle holds is a valid mission and coherent parameters
    if endpoint.mission.plan is not None:
        assert endpoint.mission.plan.path.n_waypoints >= 2
    controller_config(controller.params.values())  # raises if the parameters are incoherent
    assert not endpoint.mission.receiving  # every transfer ended one way or the other


def test_param_server_alone_ignores_other_messages() -> None:
    server = ParamServer(new_param_store(), send=lambda m: None, say=lambda s, t: None)
    assert not server.handle(Wire().up(gcs_heartbeat()), 0.0)


MUTATIONS = {
    "x": st.sampled_from([2**31 - 1, -(2**31), 0, 900_000_001]),
    "y": st.sampled_from([2**31 - 1, -(2**31), 1_800_000_001]),
    "z": ODD_FLOATS,
    "param2": ODD_FLOATS,
    "seq": st.integers(0, 65535),
    "frame": st.integers(0, 255),
    "command": st.sampled_from([16, 16, 22, 178, 0, 65535]),
    "current": st.integers(0, 255),
    "mission_type": st.integers(0, 255),
    "target_system": st.sampled_from([0, 2, 255]),
}


@st.composite
def mutated_upload(draw: st.DrawFn) -> list[Any]:
    """A real upload's messages, some fields mutated, some packets dropped, duplicated or
    swapped, with random other messages in between."""
    items = paper_mission(draw(st.integers(2, 8)))
    messages: list[Any] = [count(len(items))]
    for item in items:
        if draw(st.booleans()) and draw(st.booleans()):
            field = draw(st.sampled_from(sorted(MUTATIONS)))
            setattr(item, field, draw(MUTATIONS[field]))
        messages.append(item)
    operations = draw(st.lists(st.tuples(st.integers(0, 3), st.integers(0, 99)), max_size=6))
    for op, where in operations:
        i = where % len(messages)
        if op == 0:
            del messages[i]
        elif op == 1:
            messages.insert(i, messages[i])
        elif op == 2 and i + 1 < len(messages):
            messages[i], messages[i + 1] = messages[i + 1], messages[i]
        else:
            messages.insert(i, draw(ANY_MESSAGE))
        if not messages:
            messages = [count(0)]
    return messages


@settings(max_examples=150, deadline=None, derandomize=True)
@given(mutated_upload())
def test_mutated_uploads_end_with_the_old_mission_or_a_valid_new_one(messages: list[Any]) -> None:
    wire = Wire()
    replies: list[Any] = []
    controller = Controller()
    endpoint = GcsEndpoint.create(controller, lambda m: replies.append(wire.down(m)))
    old = paper_mission(3, radius=0.7)
    for msg in [count(3), *old]:
        endpoint.handle(wire.up(msg), 0.0)
    assert same_items(endpoint.mission.items, stored(old))
    applied: list[Any] = []
    endpoint.mission._on_mission = applied.append
    replies.clear()
    now = 0.0
    for msg in messages:
        now += 0.1
        endpoint.handle(wire.up(msg), now)
        endpoint.poll(now)
    for _ in range(20):  # past every _INT retry and every legacy one
        now += 1.5
        endpoint.poll(now)
    assert endpoint.errors == 0, endpoint.last_error
    assert not endpoint.mission.receiving
    accepted = [r for r in replies if r.get_type() == "MISSION_ACK" and r.type == 0]
    if not applied:
        assert same_items(endpoint.mission.items, stored(old))
    else:
        assert len(applied) <= len(accepted)  # nothing changes without an ACCEPTED
        plan = endpoint.mission.plan
        assert plan is None or plan.path is applied[-1]


def test_a_flood_of_ground_stations_cannot_grow_the_endpoints_memory() -> None:
    s = Session()
    for sysid in range(100, 250):
        wire = Wire(gcs=(sysid, 190))
        s.endpoint.handle(wire.up(gcs_heartbeat()), float(sysid))
        s.endpoint.handle(wire.up(count(3)), float(sysid))
    assert len(s.endpoint.gcs_last_seen_s) <= 32
    assert s.endpoint.gcs_last_heartbeat_s == 249.0


def unknown_packet(msgid: int, sysid: int = 255) -> bytes:
    """A MAVLink 2 frame with a message id no dialect knows: pymavlink cannot check its CRC
    (it has no CRC_EXTRA for it) and hands it on as UNKNOWN_<msgid>."""
    payload = bytes(4)
    header = bytes((0xFD, len(payload), 0, 0, 0, sysid, 190)) + msgid.to_bytes(3, "little")
    return header + payload + b"\0\0"


def test_unknown_message_ids_cannot_grow_the_per_type_counters() -> None:
    # Issue 14 item 3: one key per UNKNOWN_<msgid>, before any CRC or signature check: up to
    # 2^24 keys from one unauthenticated port.
    from tests.firmware.vehicle_bench import VehicleBench

    bench = VehicleBench()
    for msgid in range(20_000, 24_000):
        bench.vehicle.on_gcs_datagram(unknown_packet(msgid), 1.0)
    counters = bench.vehicle.endpoint.counters
    assert counters.received == 4000 and counters.unhandled == 4000
    assert len(counters.by_type) <= 64
    assert counters.by_type["UNKNOWN"] == 4000
