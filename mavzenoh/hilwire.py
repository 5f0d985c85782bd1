"""The fixed-size messages of the plant ↔ firmware contract, packed and parsed with ``struct``.

HIL_SENSOR, HIL_GPS, HIL_STATE_QUATERNION and SERVO_OUTPUT_RAW cross between the two
processes at the control rate. pymavlink builds a message object, a header object and a
bytearray for each one it packs, and parses byte by byte through a state machine; for these
four messages that is most of what the codecs cost (about 10–25 µs a message here). This
module does the same MAVLink 2 framing directly — header, payload with its trailing zero
bytes cut, CRC-16/MCRF4XX with the message's CRC extra — from the message definitions of
pymavlink's own ``common`` dialect (wire order, struct format, CRC extra), so the bytes are
pymavlink's, byte for byte (tests/mavzenoh/test_hilwire.py checks every message against
pymavlink, both ways).

Only the plain case is handled: unsigned MAVLink 2 packets of these four messages. ``parse``
returns None for anything else — another message, a signed packet, a bad CRC, a truncated or
garbled payload — and the caller then gives the payload to pymavlink's parser as before, so
the counting of bad and foreign packets is unchanged.
"""

from __future__ import annotations

import struct
from typing import Any, NamedTuple

from pymavlink.dialects.v20 import common as mavlink
from pymavlink.generator.mavcrc import x25crc

MAGIC_V2 = 0xFD
HEADER_LEN = 10  # magic, len, incompat, compat, seq, sysid, compid, msgid (3)
CRC_LEN = 2
_HEADER = struct.Struct("<BBBBBBBHB")  # as pymavlink's MAVLink_header.pack (v2)
_CRC = struct.Struct("<H")


class HilSensor(NamedTuple):
    """HIL_SENSOR in wire order, with pymavlink's field names."""

    time_usec: int
    xacc: float
    yacc: float
    zacc: float
    xgyro: float
    ygyro: float
    zgyro: float
    xmag: float
    ymag: float
    zmag: float
    abs_pressure: float
    diff_pressure: float
    pressure_alt: float
    temperature: float
    fields_updated: int
    id: int

    def get_type(self) -> str:
        return "HIL_SENSOR"


class HilGps(NamedTuple):
    """HIL_GPS in wire order, with pymavlink's field names."""

    time_usec: int
    lat: int
    lon: int
    alt: int
    eph: int
    epv: int
    vel: int
    vn: int
    ve: int
    vd: int
    cog: int
    fix_type: int
    satellites_visible: int
    id: int
    yaw: int

    def get_type(self) -> str:
        return "HIL_GPS"


class HilStateQuaternion(NamedTuple):
    """HIL_STATE_QUATERNION in wire order (the quaternion as four fields q0..q3)."""

    time_usec: int
    q0: float
    q1: float
    q2: float
    q3: float
    rollspeed: float
    pitchspeed: float
    yawspeed: float
    lat: int
    lon: int
    alt: int
    vx: int
    vy: int
    vz: int
    ind_airspeed: int
    true_airspeed: int
    xacc: int
    yacc: int
    zacc: int

    def get_type(self) -> str:
        return "HIL_STATE_QUATERNION"

    @property
    def attitude_quaternion(self) -> list[float]:
        return [self.q0, self.q1, self.q2, self.q3]


class ServoOutputRaw(NamedTuple):
    """SERVO_OUTPUT_RAW in wire order, with pymavlink's field names."""

    time_usec: int
    servo1_raw: int
    servo2_raw: int
    servo3_raw: int
    servo4_raw: int
    servo5_raw: int
    servo6_raw: int
    servo7_raw: int
    servo8_raw: int
    port: int
    servo9_raw: int
    servo10_raw: int
    servo11_raw: int
    servo12_raw: int
    servo13_raw: int
    servo14_raw: int
    servo15_raw: int
    servo16_raw: int

    def get_type(self) -> str:
        return "SERVO_OUTPUT_RAW"


class _Codec(NamedTuple):
    msgid: int
    crc_extra: int
    body: struct.Struct  # the payload in wire order
    fields: type[Any]  # the NamedTuple it parses into


def _codec(cls: Any, fields: type[Any]) -> _Codec:
    body = struct.Struct(cls.unpacker.format)
    if len(fields._fields) != len(body.unpack(bytes(body.size))):
        raise AssertionError(f"{cls.msgname}: the field list does not match the dialect")
    return _Codec(int(cls.id), int(cls.crc_extra), body, fields)


HIL_SENSOR = _codec(mavlink.MAVLink_hil_sensor_message, HilSensor)
HIL_GPS = _codec(mavlink.MAVLink_hil_gps_message, HilGps)
HIL_STATE_QUATERNION = _codec(mavlink.MAVLink_hil_state_quaternion_message, HilStateQuaternion)
SERVO_OUTPUT_RAW = _codec(mavlink.MAVLink_servo_output_raw_message, ServoOutputRaw)
_BY_ID = {c.msgid: c for c in (HIL_SENSOR, HIL_GPS, HIL_STATE_QUATERNION, SERVO_OUTPUT_RAW)}


def crc16(data: bytes) -> int:
    """CRC-16/MCRF4XX, as MAVLink computes it (pymavlink's own implementation)."""
    return int(x25crc(data).crc)


def pack(codec: _Codec, seq: int, sysid: int, compid: int, *values: Any) -> bytes:
    """One unsigned MAVLink 2 packet of ``codec``'s message; ``values`` in wire order (the
    order of its NamedTuple)."""
    payload = codec.body.pack(*values).rstrip(b"\x00") or b"\x00"  # MAVLink 2 truncation
    header = _HEADER.pack(
        MAGIC_V2, len(payload), 0, 0, seq, sysid, compid, codec.msgid & 0xFFFF, codec.msgid >> 16
    )
    crc = crc16(header[1:] + payload + bytes((codec.crc_extra,)))
    return header + payload + _CRC.pack(crc)


def parse(data: bytes, sysid: int | None = None) -> list[Any] | None:
    """Every packet of ``data`` as its NamedTuple, if ``data`` is nothing but whole,
    unsigned MAVLink 2 packets of the four messages with good CRCs (and, with ``sysid``,
    all from that system); otherwise None (the caller's pymavlink path sorts it out)."""
    out: list[Any] = []
    n = len(data)
    i = 0
    while i < n:
        if data[i] != MAGIC_V2 or n - i < HEADER_LEN + CRC_LEN:
            return None
        mlen = data[i + 1]
        end = i + HEADER_LEN + mlen
        if data[i + 2] != 0 or end + CRC_LEN > n:  # incompat flags: signed (or unknown)
            return None
        if sysid is not None and data[i + 5] != sysid:
            return None
        codec = _BY_ID.get(data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16)
        if codec is None or mlen > codec.body.size:
            return None
        crc = crc16(data[i + 1 : end] + bytes((codec.crc_extra,)))
        if crc != data[end] | data[end + 1] << 8:
            return None
        payload = data[i + HEADER_LEN : end]
        if mlen < codec.body.size:
            payload += bytes(codec.body.size - mlen)  # the zeros MAVLink 2 cut off
        out.append(codec.fields._make(codec.body.unpack(payload)))
        i = end + CRC_LEN
    return out
