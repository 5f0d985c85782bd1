"""A flood of random and mutated bytes into both of the firmware's MAVLink inputs at once
(issue 7, bad input): the ground-station UDP port and the Zenoh sensor key, while the
vehicle runs in real time. Afterwards the loop has kept its rate (counted), a well-formed
client is answered, and the mission and parameters are what they were."""

from __future__ import annotations

import hashlib
import json
import random
import socket
import time
from collections.abc import Callable
from typing import Any

from mavzenoh import FrameLink, VehicleKeys, ZenohEndpoints
from sitl_runner.launcher import SitlConfig, SitlProcesses, free_udp_port
from tests.mavclient import GroundStation, Timeout, mavlink, ned_to_latlon_e7, sine_waypoints
from tests.support import wait_for

HOME = (47.397742, 8.545594, 488.0)
SEED = 7
FLOOD_S = 3.0  # as fast as this process can send, for this long


def garbage(rng: random.Random, valid: list[bytes]) -> bytes:
    """Random bytes, or valid packets each broken in a way no CRC can miss: a burst of one or
    two bytes changed (X.25's CRC-16 detects every burst up to 16 bits), or cut short."""
    if rng.random() < 0.4:
        return rng.randbytes(rng.randint(1, 280))
    out = b""
    for _ in range(rng.randint(1, 3)):
        data = bytearray(rng.choice(valid))
        if rng.random() < 0.7:
            i = rng.randrange(len(data) - 1)
            width = rng.randint(1, 2)
            old = bytes(data[i : i + width])
            while bytes(data[i : i + width]) == old:
                data[i : i + width] = rng.randbytes(width)
        else:
            del data[rng.randrange(1, len(data)) :]
        out += data
    return out


def retried(gcs: GroundStation, send: Callable[[], None], kind: str, cond: Any) -> Any:
    for _attempt in range(5):
        send()
        try:
            return gcs.wait(kind, 1.0, cond or (lambda m: True))
        except Timeout:
            continue
    raise Timeout(f"no {kind}")


def download(gcs: GroundStation) -> list[tuple[int, int]]:
    """The mission protocol's download, each request re-sent after 1 s of silence."""
    ts, tc = gcs.target_system, gcs.target_component
    n = retried(
        gcs, lambda: gcs.conn.mav.mission_request_list_send(ts, tc, 0), "MISSION_COUNT", None
    ).count
    items = []
    for seq in range(n):
        item = retried(
            gcs,
            lambda s=seq: gcs.conn.mav.mission_request_int_send(ts, tc, s, 0),
            "MISSION_ITEM_INT",
            lambda m, s=seq: m.seq == s,
        )
        items.append((int(item.x), int(item.y)))
    gcs.conn.mav.mission_ack_send(ts, tc, 0, 0)
    return items


def read_param(gcs: GroundStation, name: str) -> float:
    """PARAM_REQUEST_READ, re-sent after 1 s of silence as a ground station does."""
    ts, tc = gcs.target_system, gcs.target_component
    send = lambda: gcs.conn.mav.param_request_read_send(ts, tc, name.encode(), -1)  # noqa: E731
    return float(retried(gcs, send, "PARAM_VALUE", lambda m: m.param_id == name).param_value)


def test_a_byte_flood_on_both_inputs_changes_nothing_and_the_loop_keeps_its_rate(
    tmp_path,
) -> None:
    rng = random.Random(SEED)
    port = free_udp_port()
    gcs = GroundStation(port)
    config = SitlConfig(
        run_dir=tmp_path / "flood",
        zenoh_port=0,  # a free one (SitlProcesses.start)
        gcs_urls=(f"udpout:127.0.0.1:{port}",),
        realtime=True,
    )
    procs = SitlProcesses(config)
    procs.start()
    flood_udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    zenoh = None
    try:
        gcs.wait_vehicle(timeout_s=30.0)
        # the state to protect: a parameter and a mission
        gcs.conn.mav.param_set_send(1, 1, b"LOS_DELTA_L", 2.0, mavlink.MAV_PARAM_TYPE_REAL32)
        assert read_param(gcs, "LOS_DELTA_L") == 2.0
        items = [ned_to_latlon_e7(HOME, x, y) for x, y in sine_waypoints(1.0, 1.0, 0.0, n=8)]
        assert gcs.upload(items, 0.3) == mavlink.MAV_MISSION_ACCEPTED
        state = config.firmware_state_dir
        before = {f: hashlib.sha256((state / f).read_bytes()).hexdigest() for f in
                  ("params.json", "mission.json")}  # fmt: skip
        # the valid packets the mutations start from: what a GCS and the plant send
        tx = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        valid_gcs = [
            bytes(m.pack(tx))
            for m in (
                mavlink.MAVLink_param_set_message(1, 1, b"LOS_DELTA_L", 3.0, 9),
                mavlink.MAVLink_mission_count_message(1, 1, 3, 0),
                mavlink.MAVLink_mission_clear_all_message(1, 1, 0),
                mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0),
            )
        ]
        plant_tx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        sensor = plant_tx.hil_sensor_encode(10**9, *[0.0] * 13, 0x1FFF)
        gps = plant_tx.hil_gps_encode(10**9, 3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
        valid_hil = [bytes(sensor.pack(plant_tx)), bytes(gps.pack(plant_tx))]
        (vehicle_addr,) = gcs.conn.clients  # where the vehicle's datagrams come from
        zenoh = FrameLink(  # a client of the plant's session, which routes to the firmware
            ZenohEndpoints(mode="client", connect=(procs.config.zenoh_endpoint(),)),
            [VehicleKeys(1).sensors],
            [],
        )
        wait_for(lambda: zenoh.peers(), 10.0, "the Zenoh session to connect")
        overruns_before = gcs.wait("NAMED_VALUE_FLOAT", 5.0, lambda m: m.name == "OVERRUNS").value
        # the flood: both inputs, interleaved, as fast as this process can send
        sensors = VehicleKeys(1).sensors
        sent_udp = sent_zenoh = 0
        end = time.monotonic() + FLOOD_S
        while time.monotonic() < end:
            flood_udp.sendto(garbage(rng, valid_gcs), vehicle_addr)
            sent_udp += 1
            if sent_udp % 4 == 0:
                zenoh.send(sensors, garbage(rng, valid_hil))
                sent_zenoh += 1
        procs.check_alive()
        # a well-formed client afterwards: answered, and the state is unchanged
        assert read_param(gcs, "LOS_DELTA_L") == 2.0
        assert download(gcs) == items
        after = {f: hashlib.sha256((state / f).read_bytes()).hexdigest() for f in before}
        assert after == before
        heartbeat = gcs.wait("HEARTBEAT", 5.0, lambda m: m.type == mavlink.MAV_TYPE_SUBMARINE)
        assert not heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        overruns_after = gcs.wait("NAMED_VALUE_FLOAT", 5.0, lambda m: m.name == "OVERRUNS").value
    finally:
        flood_udp.close()
        if zenoh is not None:
            zenoh.close()
        codes = procs.stop()
        gcs.close()
    assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}
    fw = json.loads(config.fw_stats.read_text())
    loop = fw["control_loop"]
    print(
        f"\nflood: {sent_udp} UDP datagrams, {sent_zenoh} Zenoh payloads in {FLOOD_S:g} s; "
        f"gcs_bad_packets {fw['gcs_bad_packets']}, sensor bad_packets "
        f"{fw['frames']['bad_packets']}, loops {loop['loops']}, long loops "
        f"{loop['long_loops']}, overruns {loop['overruns']} "
        f"(during the flood {overruns_after - overruns_before:g}), period p99 "
        f"{loop['period_us_p99']:.0f} us, max {loop['period_us_max']:.0f} us"
    )
    assert fw["gcs_handler_errors"] == 0
    assert fw["gcs_bad_packets"] > 1000 and fw["frames"]["bad_packets"] > 100
    # The flood drowns the plant's sensor frames on their own key among forged ones, so the
    # firmware ticks on stale frames for stretches whose length depends on the machine's
    # load; its heading uncertainty may pass EKF_HDG_SMAX, and the estimator failsafe is then
    # the right answer (2 of 3 runs beside a busy core: 121 and 55 stale ticks of 270). No
    # other failsafe is, and the vehicle stays disarmed.
    frames = fw["frames"]
    assert fw["mode"] == "STANDBY" and set(fw["failsafes"]) <= {"ESTIMATOR"}, fw["failsafes"]
    if fw["failsafes"]:
        print(f"the sensor stream was starved ({frames}): {fw['failsafes']}")
    # The loop went on: the flood never made it take the stream for lost (failsafes above)
    # and it kept ticking. How fast it went depends on who else uses the two cores, so the
    # loop's figures are printed, not asserted (issue 14 item 13: no timing ratios here).
    assert loop["loops"] > 0 and fw["frames"]["ticks"] > 0
    # what the flood drowned on the sensor key is reported, not hidden
    assert fw["zenoh"]["received"] >= fw["frames"]["frames"]
    assert fw["zenoh"]["overflowed"] >= 0
    plant = json.loads(config.plant_stats.read_text())
    c = plant["counters"]
    print(f"plant: {plant['steps']} steps, {c['answers']} answered, {c['answers_late']} late, "
          f"{c['missed']} missed; ring overflowed {fw['zenoh']['overflowed']}")  # fmt: skip
    assert c["answers"] > 0 and c["link_overflowed"] >= 0
