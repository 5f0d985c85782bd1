"""VehicleClient against the firmware's own protocol endpoint in memory, on a simulated clock:
missions with loss, refusals and a vanishing vehicle; commands; parameters; heartbeats."""

from __future__ import annotations

import math
from typing import Any

import pytest

from firmware_py.comms.geo import Home
from groundstation.client import (
    CommandError,
    LinkStats,
    MissionError,
    ParamError,
    VehicleClient,
    VehicleTimeout,
    decode_param,
    encode_param,
)
from groundstation.link import mavlink
from groundstation.mission import Waypoint, sine_mission
from tests.groundstation.fakes import EndpointVehicle, FakeClock, Packer

HOME = Home(47.397742, 8.545594, 488.0)  # the firmware's default home parameters
MISSION = sine_mission(1.0, 1.0, 0.0, HOME, radius_m=0.3)
OTHER = sine_mission(2.0, 1.0, 0.2, HOME, n_points=5)


def session(**link_kw: Any) -> tuple[EndpointVehicle, VehicleClient, FakeClock]:
    clock = FakeClock()
    link = EndpointVehicle(clock, **link_kw)
    client = VehicleClient(link, clock=clock)
    client.wait_heartbeat(5.0)
    return link, client, clock


def once(kind: str, **fields: int) -> Any:
    """A drop rule: the first message of ``kind`` whose fields match, only once."""
    done: list[bool] = []

    def drop(msg: Any) -> bool:
        if done or msg.get_type() != kind:
            return False
        if any(getattr(msg, k) != v for k, v in fields.items()):
            return False
        done.append(True)
        return True

    return drop


def stored(link: EndpointVehicle) -> list[tuple[int, int]]:
    return [(it.x, it.y) for it in link.endpoint.mission.items]


# -- heartbeat and the receive loop --------------------------------------------------------
def test_wait_heartbeat_learns_the_vehicle_and_ignores_other_ground_stations() -> None:
    clock = FakeClock()
    link = EndpointVehicle(clock, sysid=7)
    other_gcs = link.gcs.parse(
        link.gcs.pack(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3))
    )  # a GCS heartbeat (type 6, autopilot invalid) from 255/190
    link.inbox.append(other_gcs)
    client = VehicleClient(link, clock=clock)
    hb = client.wait_heartbeat(5.0)
    assert client.target_system == 7 and hb.get_srcSystem() == 7
    assert client.mode == "STANDBY" and client.armed is False


def test_wait_heartbeat_times_out_on_a_silent_link() -> None:
    clock = FakeClock()
    link = EndpointVehicle(clock)
    link.silent = True
    client = VehicleClient(link, clock=clock)
    with pytest.raises(VehicleTimeout, match="no heartbeat"):
        client.wait_heartbeat(2.5)
    assert clock.t == pytest.approx(2.5, abs=0.05)


def test_pump_sends_a_gcs_heartbeat_every_second() -> None:
    link, client, clock = session()
    before = len([m for m in link.up if m.get_type() == "HEARTBEAT"])
    client.pump(3.0)
    after = [m for m in link.up if m.get_type() == "HEARTBEAT"]
    assert len(after) - before in (3, 4)
    assert all(m.type == mavlink.MAV_TYPE_GCS for m in after)
    assert link.endpoint.gcs_heartbeat_age_s(clock.t) < 1.0


def test_statustext_chunks_are_joined() -> None:
    link, client, _ = session()
    text = "x" * 50 + "y" * 50 + "end"
    for seq, start in enumerate(range(0, len(text), 50)):
        chunk = text[start : start + 50].encode()
        link.inbox.append(
            link.gcs.parse(link.vehicle.pack(mavlink.MAVLink_statustext_message(4, chunk, 9, seq)))
        )
    client.pump(0.0)
    assert client.statustexts[-1].text == text


def test_link_stats_count_gaps_and_repeats() -> None:
    stats = LinkStats()
    for seq in (250, 251, 255, 0, 0, 3):
        stats.on_packet((1, 1), seq)
    assert (stats.received, stats.lost, stats.repeated) == (6, 3 + 2, 1)


# -- missions ------------------------------------------------------------------------------
def test_upload_then_download_round_trip() -> None:
    link, client, _ = session()
    seen: list[tuple[int, int]] = []
    client.upload_mission(MISSION, progress=lambda done, total: seen.append((done, total)))
    assert seen[0] == (0, 31) and seen[-1] == (31, 31)
    assert stored(link) == [(w.lat_e7, w.lon_e7) for w in MISSION]
    assert client.download_mission() == MISSION


def test_upload_survives_lost_requests_items_and_the_final_ack() -> None:
    drops = [
        once("MISSION_REQUEST_INT", seq=3),
        once("MISSION_ACK", type=mavlink.MAV_MISSION_ACCEPTED),
    ]
    up_drop = once("MISSION_ITEM_INT", seq=7)
    link, client, clock = session(drop_down=lambda m: any(d(m) for d in drops), drop_up=up_drop)
    t0 = clock.t
    client.upload_mission(MISSION)
    assert client.download_mission() == MISSION
    items = [m.seq for m in link.sent if m.get_type() == "MISSION_ITEM_INT"]
    assert items.count(7) == 2 and items.count(30) == 2  # resent on request / after silence
    assert clock.t - t0 < 3 * 1.5 + 1.0  # three timeouts at most


def test_a_repeated_upload_ack_arriving_during_a_download_is_not_taken_for_a_refusal() -> None:
    # a lossy link duplicates packets: the upload's ACCEPTED comes again just after the
    # download's MISSION_REQUEST_LIST (seen through a real lossy UDP relay)
    link, client, _ = session()
    client.upload_mission(OTHER)
    link.inbox.append(link.gcs.parse(link.vehicle.pack(
        mavlink.MAVLink_mission_ack_message(255, 190, mavlink.MAV_MISSION_ACCEPTED, 0)
    )))  # fmt: skip
    assert client.download_mission() == OTHER


def test_refused_item_raises_with_the_vehicles_reason_and_keeps_the_old_mission() -> None:
    _link, client, _ = session()
    client.upload_mission(OTHER)
    bad = list(MISSION)
    bad[5] = Waypoint(910_000_000, MISSION[5].lon_e7)  # latitude 91°
    with pytest.raises(MissionError) as err:
        client.upload_mission(bad)
    assert err.value.result_name == "MAV_MISSION_INVALID_PARAM5_X"
    assert "item 5" in err.value.reason and "INVALID_PARAM5_X" in str(err.value)
    assert client.download_mission() == OTHER


def test_too_many_items_is_no_space() -> None:
    _link, client, _ = session()
    client.upload_mission(OTHER)
    with pytest.raises(MissionError) as err:
        client.upload_mission([MISSION[0]] * 1001)
    assert err.value.result_name == "MAV_MISSION_NO_SPACE"
    assert client.download_mission() == OTHER


def test_items_lost_until_the_vehicle_cancels() -> None:
    link, client, _ = session()
    client.upload_mission(OTHER)
    old = stored(link)
    link.drop_up = lambda m: m.get_type() == "MISSION_ITEM_INT" and m.seq >= 4
    with pytest.raises(MissionError) as err:
        client.upload_mission(MISSION)  # items 0…3 arrive, item 4 never does
    assert err.value.result_name == "MAV_MISSION_OPERATION_CANCELLED"
    assert "timed out" in err.value.reason
    assert stored(link) == old


def test_vanishing_vehicle_times_out_cancels_and_the_old_mission_stays() -> None:
    link, client, clock = session()
    client.upload_mission(OTHER)
    old = stored(link)

    def vanish(msg: Any) -> bool:
        if msg.get_type() == "MISSION_ITEM_INT" and msg.seq == 10:
            link.silent = True
        return False

    link.drop_up = vanish
    t0 = clock.t
    with pytest.raises(VehicleTimeout, match="previous mission"):
        client.upload_mission(MISSION, timeout_s=1.5, retries=5)
    assert clock.t - t0 == pytest.approx(0.2 + 6 * 1.5, abs=0.5)
    assert stored(link) == old
    assert link.endpoint.mission.receiving  # the vehicle saw nothing more; its timeout cleans up


def test_clear_and_empty_upload() -> None:
    link, client, _ = session()
    client.upload_mission(OTHER)
    client.clear_mission()
    assert client.download_mission() == []
    client.upload_mission(OTHER)
    client.upload_mission([])  # count 0 clears too
    assert stored(link) == []


# -- commands ------------------------------------------------------------------------------
def test_arm_mode_and_refusals_with_reasons() -> None:
    _link, client, _ = session()
    with pytest.raises(CommandError) as err:
        client.set_mode("AUTO")  # disarmed: the mode machine refuses
    assert err.value.result_name == "MAV_RESULT_FAILED" and err.value.reason
    client.arm()
    client.pump(1.1)
    assert client.armed is True and client.mode == "HOLD"
    with pytest.raises(ValueError, match="unknown mode"):
        client.set_mode("WARP")
    client.disarm()


def test_lost_ack_is_retried_with_a_new_confirmation() -> None:
    link, client, _ = session(drop_down=once("COMMAND_ACK"))
    client.arm()
    confirmations = [
        m.confirmation
        for m in link.up
        if m.get_type() == "COMMAND_LONG" and m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM
    ]
    assert confirmations == [0, 1]


def test_home_position() -> None:
    _link, client, _ = session()
    home = client.home_position()
    assert home.lat_deg == pytest.approx(HOME.lat_deg, abs=1e-7)
    assert home.alt_m == pytest.approx(488.0)


# -- parameters ----------------------------------------------------------------------------
def test_param_get_decodes_ints_bytewise_as_declared() -> None:
    _link, client, _ = session()
    assert client.param_bytewise() is True  # AUTOPILOT_VERSION says PARAM_ENCODE_BYTEWISE
    loop = client.param_get("SCHED_LOOP_HZ")
    assert loop.value == 50 and isinstance(loop.value, int) and loop.is_int
    assert client.param_get("LOS_DELTA_L").value == pytest.approx(1.75)


def test_param_set_accepted_and_refused() -> None:
    link, client, _ = session()
    assert client.param_set("HOME_LAT_DEG", -35).value == -35  # a NaN pattern bytewise
    assert link.controller.params["HOME_LAT_DEG"] == -35
    assert client.param_set("LOS_DELTA_L", 2.0).value == 2.0
    with pytest.raises(ParamError) as err:
        client.param_set("LOS_DELTA_L", 100.0)
    assert err.value.kept == 2.0 and "outside" in str(err.value)
    with pytest.raises(ParamError, match="integer"):
        client.param_set("WP_SWITCH", 0.5)


def test_unknown_param_is_an_error_not_a_timeout() -> None:
    link, client, _ = session()
    with pytest.raises(ParamError, match="unknown parameter 'NOPE'"):
        client.param_get("NOPE")
    link.silent = True
    link.inbox.clear()
    with pytest.raises(VehicleTimeout):
        client.param_get("LOS_DELTA_L")


def test_param_list_fills_lost_values_by_index() -> None:
    dropped: list[int] = []

    def drop(msg: Any) -> bool:
        if (
            msg.get_type() == "PARAM_VALUE"
            and msg.param_index % 7 == 3
            and not dropped.count(msg.param_index)
        ):
            dropped.append(msg.param_index)
            return True
        return False

    link, client, _ = session(drop_down=drop)
    values = client.param_list()
    assert [v.index for v in values] == list(range(len(link.controller.params)))
    assert dropped and values[3].name == link.controller.params.name_at(3)


@pytest.mark.parametrize("value", [0, 1, 47, -35, 2400, -(2**21), 2**23])
def test_bytewise_and_c_cast_int_encoding(value: int) -> None:
    int32 = mavlink.MAV_PARAM_TYPE_INT32
    assert decode_param(encode_param(value, int32, True), int32, True) == value
    assert decode_param(encode_param(value, int32, False), int32, False) == value
    assert encode_param(value, int32, False) == float(value)


def test_float_params_are_plain() -> None:
    real = mavlink.MAV_PARAM_TYPE_REAL32
    assert decode_param(1.75, real, True) == 1.75
    assert math.isnan(decode_param(math.nan, real, True))
    assert decode_param(encode_param(255, mavlink.MAV_PARAM_TYPE_UINT8, True), 1, True) == 255


# -- the pose a mission is generated from --------------------------------------------------
class ScriptedVehicle:
    """A transport whose vehicle sends scripted messages at given client-clock times."""

    def __init__(self, clock: FakeClock, script: list[tuple[float, Any]]) -> None:
        self.clock = clock
        self.packer = Packer(1, 1)
        self.rx = Packer(255, 190)
        self.script = [(t, self.rx.parse(self.packer.pack(m))) for t, m in script]

    def send(self, msg: Any) -> None:
        pass

    def recv(self, timeout_s: float) -> Any:
        end = self.clock.t + max(0.0, timeout_s)
        if self.script and self.script[0][0] <= end:
            t, msg = self.script.pop(0)
            self.clock.t = max(self.clock.t, t)
            return msg
        self.clock.t = end
        return None


def _pose_after(order: list[tuple[float, str]]) -> tuple[float, float, float]:
    psi = -0.014216535724699497  # the estimate's heading [rad]; hdg holds it in 0.01°
    hdg = round(math.degrees(psi) * 100) % 36000
    lat, lon = 473977840, 85456060
    heartbeat = mavlink.MAVLink_heartbeat_message(12, 0, 0, 0, 3, 3)
    made = {
        "ATTITUDE": mavlink.MAVLink_attitude_message(0, 0.0, 0.0, psi, 0.0, 0.0, 0.0),
        "GLOBAL_POSITION_INT": mavlink.MAVLink_global_position_int_message(
            0, lat, lon, 488000, 0, 0, 0, 0, hdg
        ),
    }
    clock = FakeClock()
    link = ScriptedVehicle(clock, [(0.0, heartbeat)] + [(t, made[k]) for t, k in order])
    client = VehicleClient(link, clock=clock)
    client.wait_heartbeat(5.0)
    client.pump(0.1)  # e.g. while reading the home position
    return client.wait_pose(HOME, timeout_s=5.0)


def test_wait_pose_gives_the_same_heading_whichever_telemetry_message_comes_first() -> None:
    # Issue 14 item 11: the mission is generated from this pose; taking the heading from
    # whichever of ATTITUDE (float yaw) and GLOBAL_POSITION_INT (hdg in 0.01°) arrived first
    # made the uploaded mission — and so the run — depend on the link's timing.
    attitude_first = _pose_after([(0.01, "ATTITUDE"), (0.02, "GLOBAL_POSITION_INT")])
    position_first = _pose_after([(0.01, "GLOBAL_POSITION_INT"), (0.3, "ATTITUDE")])
    assert attitude_first == position_first
    assert attitude_first[2] == pytest.approx(-0.014216535724699497)
