"""MAVLink 2 signing on the ground-station link (issue 7, "only the right ground station"):
with a key, unsigned, wrongly signed and replayed messages change nothing and are counted,
signed ones work, telemetry goes on (signed)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from firmware_py.app.vehicle import VehicleOptions
from firmware_py.comms.codec import mavlink
from firmware_py.comms.signing import SigningParser, load_key, timestamp_from_unix
from tests.firmware.comms.wire import VEHICLE, paper_mission
from tests.firmware.vehicle_bench import VehicleBench

KEY = bytes(range(32))
OTHER_KEY = bytes(range(1, 33))
UNIX_T0 = 1_750_000_000.0  # the bench's wall clock at start [s since 1970]
T0 = timestamp_from_unix(UNIX_T0)  # the vehicle's signing clock at start


def signer(key: bytes = KEY, timestamp: int = T0 + 1, ids: tuple[int, int] = (255, 190)) -> Any:
    mav = mavlink.MAVLink(None, srcSystem=ids[0], srcComponent=ids[1])
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = True
    mav.signing.timestamp = timestamp
    return mav


def signed_vehicle() -> VehicleBench:
    bench = VehicleBench(VehicleOptions(signing_key=KEY, signing_timestamp=T0), unix_s0=UNIX_T0)
    bench.frames(0.2)
    return bench


def param_set(value: float) -> Any:
    return mavlink.MAVLink_param_set_message(*VEHICLE, b"LOS_DELTA_L", value, 9)


def deliver(bench: VehicleBench, msg: Any, tx: Any | None) -> bytes:
    """``msg`` packed by ``tx`` (None: unsigned) into the vehicle; returns the bytes."""
    data = bytes(msg.pack(tx if tx is not None else mavlink.MAVLink(None, 255, 190)))
    bench.vehicle.on_gcs_datagram(data, bench.wall_s)
    return data


def test_unsigned_and_wrongly_signed_messages_change_nothing_and_are_counted() -> None:
    bench = signed_vehicle()
    ctrl = bench.controller
    attempts = [
        param_set(2.5),
        mavlink.MAVLink_command_long_message(*VEHICLE, 400, 0, 1, 0, 0, 0, 0, 0, 0),  # arm
        mavlink.MAVLink_command_long_message(*VEHICLE, 176, 0, 1, 3, 0, 0, 0, 0, 0),  # mode
        mavlink.MAVLink_mission_count_message(*VEHICLE, 3, 0),
        mavlink.MAVLink_mission_clear_all_message(*VEHICLE, 0),
        mavlink.MAVLink_param_request_list_message(*VEHICLE),
    ]
    for tx in (None, signer(OTHER_KEY)):
        for msg in attempts:
            deliver(bench, msg, tx)
    assert bench.vehicle.gcs_signature_rejected == 2 * len(attempts)
    assert ctrl.params["LOS_DELTA_L"] == 1.75 and not ctrl.modes.armed
    assert bench.vehicle.endpoint.counters.received == 0  # nothing reached a handler
    bench.link(1.0)
    assert "signing: 1 unsigned/bad msgs refused" in bench.texts()
    assert bench.vehicle.stats()["gcs_signature_rejected"] == 12


def test_telemetry_goes_on_and_is_signed() -> None:
    bench = signed_vehicle()
    deliver(bench, param_set(2.5), None)
    bench.raw.clear()
    bench.link(1.0)
    checker = SigningParser(None, 255, 190)
    checker.signing.secret_key = KEY
    checker.robust_parsing = True
    messages = [m for d in bench.raw for m in checker.parse_buffer(d) or []]
    kinds = {m.get_type() for m in messages}
    assert "HEARTBEAT" in kinds and "BAD_DATA" not in kinds  # every packet signed with KEY


def test_signed_messages_are_obeyed() -> None:
    bench = signed_vehicle()
    gcs = signer()
    deliver(bench, param_set(2.5), gcs)
    assert bench.controller.params["LOS_DELTA_L"] == 2.5
    for msg in [mavlink.MAVLink_mission_count_message(*VEHICLE, 4, 0), *paper_mission(4)]:
        deliver(bench, msg, gcs)
    assert bench.vehicle.endpoint.mission.plan is not None
    assert bench.vehicle.gcs_signature_rejected == 0


def test_a_replayed_signed_message_is_refused() -> None:
    bench = signed_vehicle()
    gcs = signer()
    captured = deliver(bench, param_set(2.5), gcs)  # what an eavesdropper records
    deliver(bench, param_set(3.0), gcs)
    bench.vehicle.on_gcs_datagram(captured, bench.wall_s)  # played back
    assert bench.controller.params["LOS_DELTA_L"] == 3.0
    assert bench.vehicle.gcs_signature_rejected == 1


def test_a_stream_starting_in_the_past_is_refused() -> None:
    # a message signed two minutes before the vehicle's clock, from a stream it has not
    # seen (e.g. recorded before the vehicle restarted): refused
    bench = signed_vehicle()
    deliver(bench, param_set(2.5), signer(timestamp=T0 - 120 * 100_000))
    assert bench.controller.params["LOS_DELTA_L"] == 1.75
    assert bench.vehicle.gcs_signature_rejected == 1


def test_a_forged_packet_from_the_future_does_not_lock_out_the_real_ground_station() -> None:
    # pymavlink's own check stores a stream's timestamp before checking the signature: one
    # forged packet claiming the far future would make every real packet a "replay"
    bench = signed_vehicle()
    forged = signer(OTHER_KEY, timestamp=2**47)
    deliver(bench, param_set(9.0), forged)
    deliver(bench, param_set(2.5), signer())
    assert bench.controller.params["LOS_DELTA_L"] == 2.5
    stock = mavlink.MAVLink(None, 1, 1)
    stock.signing.secret_key, stock.signing.timestamp = KEY, T0
    stock.robust_parsing = True
    stock.parse_buffer(bytes(param_set(9.0).pack(signer(OTHER_KEY, timestamp=2**47))))
    (real,) = stock.parse_buffer(bytes(param_set(2.5).pack(signer())))
    assert real.get_type() == "BAD_DATA"  # what the fix avoids


def test_signed_peers_cannot_grow_the_stream_table() -> None:
    bench = signed_vehicle()
    for sysid in range(1, 200):
        deliver(bench, param_set(2.0), signer(ids=(sysid, 190)))
    assert len(bench.vehicle._gcs_parser.signing.stream_timestamps) <= 32


def test_key_files_hold_exactly_32_bytes(tmp_path: Path) -> None:
    good, bad = tmp_path / "key", tmp_path / "short"
    good.write_bytes(KEY)
    bad.write_bytes(b"secret\n")
    assert load_key(good) == KEY
    with pytest.raises(ValueError, match="exactly 32 bytes"):
        load_key(bad)


def test_a_ground_station_connecting_minutes_after_boot_accepts_the_telemetry() -> None:
    # Issue 14 item 1: the outgoing timestamp used to start at boot and grow one unit per
    # packet, so after a minute it lay further behind the wall clock than a stock
    # (pymavlink) ground station accepts for a new stream: every packet was refused.
    bench = signed_vehicle()
    bench.link(120.0)
    bench.raw.clear()
    gcs = mavlink.MAVLink(None, 255, 190)  # MAVProxy's / dolphin-gcs's check, unchanged
    gcs.signing.secret_key = KEY
    gcs.signing.timestamp = timestamp_from_unix(UNIX_T0 + bench.wall_s)  # its own clock
    gcs.robust_parsing = True
    bench.link(1.0)
    messages = [m for d in bench.raw for m in gcs.parse_buffer(d) or []]
    assert messages and all(m.get_type() != "BAD_DATA" for m in messages)
    # and it can command the vehicle, signing on its own clock
    tx = signer(timestamp=timestamp_from_unix(UNIX_T0 + bench.wall_s))
    deliver(bench, param_set(2.5), tx)
    assert bench.controller.params["LOS_DELTA_L"] == 2.5


def test_one_signing_clock_never_behind_what_the_vehicle_has_seen_or_the_wall() -> None:
    bench = signed_vehicle()
    future = T0 + 30 * 100_000  # a ground station whose clock runs 30 s ahead
    deliver(bench, param_set(2.5), signer(timestamp=future))
    bench.raw.clear()
    bench.link(0.1)
    stamps = []
    for data in bench.raw:
        stamps.append(int.from_bytes(data[-12:-6], "little"))
    assert stamps and min(stamps) >= future  # never before a timestamp accepted
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
