"""The struct codecs of the HIL messages make and read exactly pymavlink's bytes."""

from __future__ import annotations

import math
import struct
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from mavzenoh import hilwire

F32 = st.floats(width=32, allow_nan=False, allow_infinity=False)
U8 = st.integers(0, 255)
U16 = st.integers(0, 65535)
I16 = st.integers(-32768, 32767)
I32 = st.integers(-(2**31), 2**31 - 1)
U32 = st.integers(0, 2**32 - 1)
U64 = st.integers(0, 2**64 - 1)
IDS = st.tuples(U8, st.integers(1, 255), st.integers(0, 255))  # seq, sysid, compid


def pymavlink_bytes(msg: Any, seq: int, sysid: int, compid: int) -> bytes:
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    mav.seq = seq
    return bytes(msg.pack(mav))


def parsed_by_pymavlink(data: bytes) -> list[Any]:
    mav = mavlink.MAVLink(None)
    return list(mav.parse_buffer(data) or [])


def same_fields(fast: Any, slow: Any) -> None:
    for name in slow.ordered_fieldnames:
        want = getattr(slow, name)
        got = getattr(fast, name)
        if isinstance(want, float):
            assert got == want or (math.isnan(got) and math.isnan(want)), name
        else:
            assert got == want, name


@settings(max_examples=150, deadline=None)
@given(IDS, U64, st.lists(F32, min_size=13, max_size=13), U32, U8)
def test_hil_sensor(ids: tuple[int, int, int], t: int, floats: list[float], upd: int, i: int):
    msg = mavlink.MAVLink_hil_sensor_message(t, *floats, upd, i)
    wire = pymavlink_bytes(msg, *ids)
    assert hilwire.pack(hilwire.HIL_SENSOR, *ids, t, *floats, upd, i) == wire
    (fast,) = hilwire.parse(wire) or [None]
    (slow,) = parsed_by_pymavlink(wire)
    assert fast.get_type() == slow.get_type() == "HIL_SENSOR"
    same_fields(fast, slow)


@settings(max_examples=150, deadline=None)
@given(IDS, U64, U8, I32, I32, I32, U16, U16, U16, I16, I16, I16, U16, U8, U8, U16)
def test_hil_gps(ids: tuple[int, int, int], t: int, fix: int, lat: int, lon: int, alt: int,
                 eph: int, epv: int, vel: int, vn: int, ve: int, vd: int, cog: int, sats: int,
                 gps_id: int, yaw: int) -> None:  # fmt: skip
    msg = mavlink.MAVLink_hil_gps_message(
        t, fix, lat, lon, alt, eph, epv, vel, vn, ve, vd, cog, sats, gps_id, yaw
    )
    wire = pymavlink_bytes(msg, *ids)
    fast_wire = hilwire.pack(
        hilwire.HIL_GPS, *ids, t, lat, lon, alt, eph, epv, vel, vn, ve, vd, cog, fix, sats,
        gps_id, yaw,
    )  # fmt: skip
    assert fast_wire == wire
    (fast,) = hilwire.parse(wire) or [None]
    same_fields(fast, parsed_by_pymavlink(wire)[0])


@settings(max_examples=150, deadline=None)
@given(
    IDS,
    U64,
    st.lists(F32, min_size=7, max_size=7),
    I32,
    I32,
    I32,
    st.lists(I16, min_size=3, max_size=3),
    U16,
    U16,
    st.lists(I16, min_size=3, max_size=3),
)
def test_hil_state_quaternion(ids: tuple[int, int, int], t: int, f: list[float], lat: int,
                              lon: int, alt: int, v: list[int], ias: int, tas: int,
                              acc: list[int]) -> None:  # fmt: skip
    msg = mavlink.MAVLink_hil_state_quaternion_message(
        t, f[:4], f[4], f[5], f[6], lat, lon, alt, *v, ias, tas, *acc
    )
    wire = pymavlink_bytes(msg, *ids)
    fast_wire = hilwire.pack(
        hilwire.HIL_STATE_QUATERNION, *ids, t, *f, lat, lon, alt, *v, ias, tas, *acc
    )
    assert fast_wire == wire
    (fast,) = hilwire.parse(wire) or [None]
    slow = parsed_by_pymavlink(wire)[0]
    assert fast.attitude_quaternion == slow.attitude_quaternion
    assert (fast.lat, fast.lon, fast.zacc) == (slow.lat, slow.lon, slow.zacc)


@settings(max_examples=150, deadline=None)
@given(IDS, U32, st.lists(U16, min_size=16, max_size=16), U8)
def test_servo_output_raw(ids: tuple[int, int, int], t: int, pwm: list[int], port: int) -> None:
    msg = mavlink.MAVLink_servo_output_raw_message(t, port, *pwm)
    wire = pymavlink_bytes(msg, *ids)
    assert hilwire.pack(hilwire.SERVO_OUTPUT_RAW, *ids, t, *pwm[:8], port, *pwm[8:]) == wire
    (fast,) = hilwire.parse(wire) or [None]
    same_fields(fast, parsed_by_pymavlink(wire)[0])


def test_an_all_zero_payload_keeps_one_byte_as_mavlink2_does() -> None:
    msg = mavlink.MAVLink_servo_output_raw_message(0, 0, *([0] * 16))
    wire = pymavlink_bytes(msg, 0, 1, 1)
    assert wire[1] == 1  # payload length
    assert hilwire.pack(hilwire.SERVO_OUTPUT_RAW, 0, 1, 1, *([0] * 18)) == wire
    assert hilwire.parse(wire) == [hilwire.ServoOutputRaw(*([0] * 18))]


def gps_and_sensor() -> bytes:
    gps = hilwire.pack(hilwire.HIL_GPS, 7, 1, 1, 10, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 3, 11, 0, 0)
    sensor = hilwire.pack(hilwire.HIL_SENSOR, 8, 1, 1, 20, *([0.5] * 13), 0b111111000, 0)
    return gps + sensor


def test_several_packets_in_one_payload_come_out_in_order() -> None:
    data = gps_and_sensor()
    fast = hilwire.parse(data)
    slow = parsed_by_pymavlink(data)
    assert fast is not None and [m.get_type() for m in fast] == ["HIL_GPS", "HIL_SENSOR"]
    assert [m.get_type() for m in slow] == ["HIL_GPS", "HIL_SENSOR"]
    assert fast[0].fix_type == 3 and fast[1].zgyro == 0.5


@pytest.mark.parametrize(
    "damage",
    [
        pytest.param(lambda d: d[:-1], id="truncated"),
        pytest.param(lambda d: d + b"\xfd", id="trailing byte"),
        pytest.param(lambda d: d[:-3] + bytes([d[-3] ^ 1]) + d[-2:], id="bad CRC"),
        pytest.param(lambda d: b"\xfe" + d[1:], id="MAVLink 1 magic"),
        pytest.param(lambda d: d[:2] + b"\x01" + d[3:], id="signed flag"),
        pytest.param(lambda d: b"", id="empty"),
    ],
)
def test_anything_but_clean_packets_is_left_to_pymavlink(damage: Any) -> None:
    data = damage(gps_and_sensor())
    assert hilwire.parse(data) is None or data == b""
    assert hilwire.parse(b"") == []


def test_other_messages_are_left_to_pymavlink() -> None:
    heartbeat = pymavlink_bytes(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), 0, 255, 190)
    assert hilwire.parse(heartbeat) is None
    assert hilwire.parse(gps_and_sensor() + heartbeat) is None


def test_the_field_lists_follow_the_dialect() -> None:
    for codec, cls in (
        (hilwire.HIL_SENSOR, mavlink.MAVLink_hil_sensor_message),
        (hilwire.HIL_GPS, mavlink.MAVLink_hil_gps_message),
        (hilwire.SERVO_OUTPUT_RAW, mavlink.MAVLink_servo_output_raw_message),
    ):
        assert list(codec.fields._fields) == list(cls.ordered_fieldnames)
        assert codec.body.format == cls.unpacker.format
    assert struct.calcsize(hilwire.HIL_STATE_QUATERNION.body.format) == 64


# -- the codecs of both sides still send what pymavlink would --------------------------------
def test_the_plant_encoder_sends_pymavlinks_bytes() -> None:
    from sitl_plant.hil import HilEncoder, Home
    from sitl_plant.sensors import GpsFix, SensorSample
    from sitl_plant.state import TruthState

    enc = HilEncoder(3, Home())
    ref = mavlink.MAVLink(None, srcSystem=3, srcComponent=1)
    sample = SensorSample(
        1_240_000, (0.0, 0.0, 0.0123), (0.29, -0.02, 0.361), GpsFix(1_200_000, 1.5, -0.7, True, 0.1)
    )
    sent = enc.sensors(sample)
    gps = ref.hil_gps_encode(1_200_000, 3, *_latlon(1.5, -0.7), 488000, 10, 65535, 65535,
                             0, 0, 0, 65535, 10)  # fmt: skip
    # the accelerometer every frame (bits 0–2, issue 25); no pressure reading: bits 9–12 clear
    sensor = ref.hil_sensor_encode(1_240_000, 0.0, 0.0, -9.80665, 0.0, 0.0, 0.0123, 0.29,
                                   -0.02, 0.361, 1013.25, 0.0, 0.0, 20.0, 0b111111111)  # fmt: skip
    want = bytes(gps.pack(ref))
    ref.seq += 1
    want += bytes(sensor.pack(ref))
    ref.seq += 1
    assert sent == want
    # a pressure reading: abs_pressure, pressure_alt = −depth and temperature, with their bits
    from sitl_plant.sensors import PressureReading

    reading = PressureReading(1042.6, 0.3, 20.0)
    sent = enc.sensors(SensorSample(1_260_000, (0.0, 0.0, 0.0), (0.29, -0.02, 0.361), None,
                                    (0.1, -0.2, -9.7), reading))  # fmt: skip
    sensor = ref.hil_sensor_encode(1_260_000, 0.1, -0.2, -9.7, 0.0, 0.0, 0.0, 0.29, -0.02,
                                   0.361, 1042.6, 0.0, -0.3, 20.0, 0b1101111111111)  # fmt: skip
    assert sent == bytes(sensor.pack(ref))
    ref.seq += 1
    truth = TruthState(1_240_000, 1.24, 1.5, -0.7, 0.3, 0.2, 0.01, -0.05, (0.0,) * 9, 0)
    quaternion = [math.cos(0.15), 0.0, 0.0, math.sin(0.15)]
    vn = 0.2 * math.cos(0.3) - 0.01 * math.sin(0.3)
    ve = 0.2 * math.sin(0.3) + 0.01 * math.cos(0.3)
    state = ref.hil_state_quaternion_encode(
        1_240_000, quaternion, 0.0, 0.0, -0.05, *_latlon(1.5, -0.7), 488000, round(vn * 100),
        round(ve * 100), 0, 0, round(math.hypot(0.2, 0.01) * 100), 0, 0, 1000,
    )  # fmt: skip
    assert enc.truth(truth) == bytes(state.pack(ref))


def _latlon(x: float, y: float) -> tuple[int, int]:
    from sitl_plant.hil import Home, ned_to_latlon_e7

    return ned_to_latlon_e7(x, y, Home())


def test_the_firmware_servo_encoder_sends_pymavlinks_bytes_and_the_plant_reads_them() -> None:
    from firmware_py.hil import ServoEncoder
    from firmware_py.messages import ServoFrame
    from sitl_plant.hil import ServoDecoder

    enc = ServoEncoder(1)
    ref = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    pwm = (1500, 1600, 1400, 1234, 1800, 1200, 1000, 2000, 1555)
    for t in (20_000, (1 << 32) + 40_000):
        wire = enc.encode(ServoFrame(t, pwm))
        msg = ref.servo_output_raw_encode(t % (1 << 32), 0, *pwm[:8], pwm[8])
        assert wire == bytes(msg.pack(ref))
        ref.seq += 1
        (answer,) = ServoDecoder().decode(wire)
        assert answer.time_usec == t % (1 << 32) and list(answer.pwm_us) == list(pwm)


def test_the_plants_servo_decoder_drops_a_packet_cut_short_with_its_payload() -> None:
    # Issue 14 item 5: pymavlink kept the bytes of a packet cut short and glued the next
    # payload to them, so one truncated answer swallowed the valid one after it (the
    # firmware's decoder already dropped them).
    from sitl_plant.hil import ServoDecoder

    tx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    answer = bytes(tx.servo_output_raw_encode(20_000, 0, *[1500] * 8, 1500).pack(tx))
    decoder = ServoDecoder()
    assert decoder.decode(answer[:-5]) == []
    (decoded,) = decoder.decode(answer)
    assert decoded.time_usec == 20_000 and decoder.bad_packets == 1
    other = mavlink.MAVLink(None, srcSystem=2, srcComponent=1)
    foreign = bytes(other.servo_output_raw_encode(40_000, 0, *[1500] * 8, 1500).pack(other))
    assert ServoDecoder(sysid=1).decode(foreign) == []


def test_the_ideal_receivers_velocity_crosses_as_speed_and_course() -> None:
    from firmware_py.hil import HilDecoder
    from sitl_plant.hil import HilEncoder, Home, gps_velocity_fields
    from sitl_plant.sensors import GpsFix, SensorSample

    enc = HilEncoder(1, Home())
    dec = HilDecoder(lambda lat, lon: (0.0, 0.0), sysid=1)
    for vn, ve in ((0.13, -0.04), (-0.2, 0.0), (0.0, 0.25), (0.0, 0.0)):
        fix = GpsFix(20_000, 1.0, 1.0, True, 0.0, vn, ve)
        payload = enc.sensors(SensorSample(20_000, (0.0, 0.0, 0.0), (0.3, 0.0, 0.36), fix))
        (frame,) = dec.decode(payload)
        assert frame.fix is not None
        speed = math.hypot(vn, ve)
        # speed to 1 cm/s, course to 0.01°: within 0.5 cm/s and 0.005° of speed of the truth
        got = frame.fix.vn_mps, frame.fix.ve_mps
        assert math.hypot(got[0] - vn, got[1] - ve) <= 0.005 + speed * math.radians(0.005)
        vel, vn_cm, ve_cm, cog = gps_velocity_fields(vn, ve)
        assert vel == round(speed * 100) and (vn_cm, ve_cm) == (round(vn * 100), round(ve * 100))
        assert 0 <= cog < 36000
    # a receiver without velocity: vel and cog "unknown" (as before), NaN in the firmware
    assert gps_velocity_fields(math.nan, math.nan) == (65535, 0, 0, 65535)
    payload = enc.sensors(
        SensorSample(40_000, (0.0, 0.0, 0.0), (0.3, 0.0, 0.36), GpsFix(40_000, 1.0, 1.0, True, 0.1))
    )
    (frame,) = dec.decode(payload)
    assert frame.fix is not None and math.isnan(frame.fix.vn_mps) and math.isnan(frame.fix.ve_mps)
