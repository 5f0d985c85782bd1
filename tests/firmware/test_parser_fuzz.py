"""Property-based fuzzing of the firmware's parser-facing code (issue 7, bad input): the HIL
decoder (the Zenoh sensor key) and the ground-station datagram path
(``Vehicle.on_gcs_datagram`` → ``GcsEndpoint.handle``), with random bytes, mutated valid
packets and valid packets carrying absurd values. Nothing may raise, nothing may change the
mission or the parameters unless a whole valid packet asked for it, and the next good
packet must be understood."""

from __future__ import annotations

import math
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from firmware_py.comms.codec import mavlink
from firmware_py.hil import HilDecoder
from tests.firmware.comms.wire import VEHICLE, paper_mission
from tests.firmware.vehicle_bench import VehicleBench

FUZZ = settings(max_examples=200, deadline=None, derandomize=True)


def decoder() -> HilDecoder:
    return HilDecoder(lambda lat, lon: (lat * 1e-7 * 111_000.0, lon * 1e-7 * 75_000.0))


GOOD = VehicleBench().payload(1_000_000, 5.0, 1.0, 0.3)  # HIL_GPS + HIL_SENSOR at t = 1 s


def assert_understands_a_good_payload(dec: HilDecoder) -> None:
    (frame,) = dec.decode(GOOD)
    assert frame.time_usec == 1_000_000 and frame.fix is not None
    assert math.isclose(frame.heading_rad, 0.3, abs_tol=1e-6)


@st.composite
def mutated(draw: st.DrawFn, data: bytes) -> bytes:
    """``data`` with bytes flipped, replaced, inserted or deleted, cut short or repeated."""
    out = bytearray(data)
    for _ in range(draw(st.integers(1, 6))):
        op = draw(st.sampled_from(["flip", "set", "insert", "delete", "truncate", "repeat"]))
        i = draw(st.integers(0, max(len(out) - 1, 0)))
        if op == "flip" and out:
            out[i] ^= 1 << draw(st.integers(0, 7))
        elif op == "set" and out:
            out[i] = draw(st.sampled_from([0x00, 0xFD, 0xFE, 0xFF, 0x55]))
        elif op == "insert":
            out[i:i] = draw(st.binary(min_size=1, max_size=8))
        elif op == "delete" and out:
            del out[i : i + draw(st.integers(1, 8))]
        elif op == "truncate":
            del out[i:]
        else:
            out += out[i:]
    return bytes(out)


# -- the sensor key (Zenoh) --------------------------------------------------------------------
@FUZZ
@given(st.lists(st.one_of(st.binary(max_size=400), mutated(GOOD)), min_size=1, max_size=8))
def test_hil_decoder_survives_any_payload_and_reads_the_next_good_one(
    payloads: list[bytes],
) -> None:
    dec = decoder()
    for payload in payloads:
        for frame in dec.decode(payload):
            assert isinstance(frame.time_usec, int)
    assert_understands_a_good_payload(dec)


ODD = st.one_of(
    st.floats(width=32),
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, 3.4e38, -3.4e38]),
)


@FUZZ
@given(
    time_usec=st.one_of(st.integers(0, 2**64 - 1), st.integers(0, 10**8)),
    gyro=ODD,
    mag=st.tuples(ODD, ODD),
    lat=st.integers(-(2**31), 2**31 - 1),
    lon=st.integers(-(2**31), 2**31 - 1),
    fix_type=st.integers(0, 255),
    realtime=st.booleans(),
)
def test_valid_frames_with_absurd_values_never_upset_the_vehicle(
    time_usec: int,
    gyro: float,
    mag: tuple[float, float],
    lat: int,
    lon: int,
    fix_type: int,
    realtime: bool,
) -> None:
    bench = VehicleBench(EST_TYPE=1)
    bench.frames(0.5)
    vehicle, tx = bench.vehicle, bench.plant_tx
    odd = bytes(
        tx.hil_gps_encode(time_usec, fix_type, lat, lon, 0, 0, 0, 0, 0, 0, 0, 0, 0).pack(tx)
    ) + bytes(
        tx.hil_sensor_encode(time_usec, 0, 0, 0, 0, 0, gyro, mag[0], mag[1], 0, 0, 0, 0, 0, 0).pack(
            tx
        )
    )
    for _ in range(3):
        if realtime:
            vehicle.on_sensor_payload_realtime(odd)
            vehicle.tick_realtime(bench.t_us)
            bench.t_us += 20_000
        else:
            vehicle.on_sensor_payload(odd)
    bench.frames(0.2)  # and the stream goes on
    cfg = bench.controller.config.servo
    for us, channel in zip(bench.last_pwm(), cfg.channels, strict=True):
        assert channel.min_us <= us <= channel.max_us
    assert vehicle.endpoint.errors == 0


# -- the ground-station datagram path (UDP) ----------------------------------------------------
def gcs_bench() -> tuple[VehicleBench, dict[str, float | int], tuple[Any, ...]]:
    """A vehicle that holds a 6-item mission, and its state to compare against."""
    bench = VehicleBench()
    bench.frames(0.2)
    endpoint = bench.vehicle.endpoint
    mission = paper_mission(6)
    for msg in [mavlink.MAVLink_mission_count_message(*VEHICLE, 6, 0), *mission]:
        bench.vehicle.on_gcs_datagram(bytes(msg.pack(bench.gcs_tx)), 0.0)
    assert endpoint.mission.plan is not None
    return bench, bench.controller.params.values(), endpoint.mission.items


def assert_answers_a_good_request(bench: VehicleBench) -> None:
    bench.gcs_out.clear()
    request = mavlink.MAVLink_param_request_read_message(*VEHICLE, b"LOS_DELTA_L", -1)
    bench.vehicle.on_gcs_datagram(bytes(request.pack(bench.gcs_tx)), 1.0)
    replies = [m for d in bench.gcs_out for m in bench.gcs_rx.parse_buffer(d) or []]
    assert [m.get_type() for m in replies] == ["PARAM_VALUE"]


STATE_CHANGING = [
    mavlink.MAVLink_param_set_message(*VEHICLE, b"LOS_DELTA_L", 2.5, 9),
    mavlink.MAVLink_param_set_message(*VEHICLE, b"FS_GCS_ACT", 2.0, 9),
    mavlink.MAVLink_mission_count_message(*VEHICLE, 3, 0),
    mavlink.MAVLink_mission_clear_all_message(*VEHICLE, 0),
    mavlink.MAVLink_command_long_message(*VEHICLE, 400, 0, 1, 0, 0, 0, 0, 0, 0),
    mavlink.MAVLink_command_long_message(*VEHICLE, 300, 0, 0, 0, 0, 0, 0, 0, 0),
]


@st.composite
def corrupted(draw: st.DrawFn) -> bytes:
    """A state-changing packet with one burst of 1–2 adjacent bytes changed: the X.25 CRC
    (CRC-16) detects every burst of up to 16 bits, so none may pass as a valid packet."""
    msg = draw(st.sampled_from(STATE_CHANGING))
    data = bytearray(msg.pack(mavlink.MAVLink(None, srcSystem=255, srcComponent=190)))
    i = draw(st.integers(0, len(data) - 1))
    width = draw(st.integers(1, min(2, len(data) - i)))
    new = draw(st.binary(min_size=width, max_size=width).filter(lambda b: b != data[i : i + width]))
    data[i : i + width] = new
    return bytes(data)


@FUZZ
@given(st.lists(st.one_of(st.binary(max_size=300), corrupted()), min_size=1, max_size=10))
def test_gcs_datagrams_of_garbage_change_nothing_and_the_next_request_is_answered(
    datagrams: list[bytes],
) -> None:
    bench, params, items = gcs_bench()
    for data in datagrams:
        bench.vehicle.on_gcs_datagram(data, 0.5)
    endpoint = bench.vehicle.endpoint
    assert endpoint.errors == 0, endpoint.last_error
    assert bench.controller.params.values() == params
    assert endpoint.mission.items == items
    assert not bench.controller.modes.armed
    assert bench.vehicle.gcs_bad_packets > 0 or all(not d for d in datagrams)
    assert_answers_a_good_request(bench)


def test_a_truncated_datagram_does_not_swallow_the_next_one() -> None:
    # pymavlink keeps an unfinished packet's bytes for the next call: per datagram, they go
    bench, _, _ = gcs_bench()
    whole = bytes(STATE_CHANGING[0].pack(bench.gcs_tx))
    bench.vehicle.on_gcs_datagram(whole[:9], 0.5)
    assert_answers_a_good_request(bench)
    dec = decoder()
    assert dec.decode(GOOD[:20]) == []
    assert_understands_a_good_payload(dec)
