"""The plant's half of the MAVLink HIL contract (docs/interface.md).

Out: ``HIL_SENSOR`` every control period (its ``time_usec`` is the simulation clock),
``HIL_GPS`` when a fix is due (with speed and course over ground when the receiver reports
them: ideal sensors), ``HIL_STATE_QUATERNION`` ground truth. In: the firmware's
``SERVO_OUTPUT_RAW`` (channels 1–16 in µs, ``time_usec`` naming the frame it answers), read
into one pulse per joint by the vehicle's channel map (the dolphin's J1–J9 on 1–9).

``HIL_SENSOR`` also carries the accelerometer (xacc…zacc, every frame: the firmware's roll and
pitch) and, when a reading is due, the external pressure sensor: ``abs_pressure`` [hPa],
``pressure_alt`` = −depth [m] (altitude from pressure: negative below the surface, as ArduSub
reports depth) and ``temperature`` [°C], with their ``fields_updated`` bits (9, 11, 12);
between readings the last values are repeated with those bits clear.

Positions cross the wire as WGS84 lat/lon (degE7, 1e-7° of latitude ≈ 1.1 cm) about a home
position, by the local tangent-plane projection with the WGS84 meridian and prime-vertical
radii at home (north = Δφ·(R_N + h0), east = Δλ·(R_E + h0)·cos φ0), the standard a GPS
simulator uses over a few metres. The firmware does its own conversion back by the same
standard; the plant never imports it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import common as mavlink  # MAVLink 2 whatever MAVLINK20 says

from mavzenoh import hilwire
from sitl_plant.sensors import SURFACE, DepthTruth, SensorSample
from sitl_plant.state import TruthState

WGS84_A_M = 6_378_137.0  # semi-major axis [m]
WGS84_E2 = (2.0 - 1.0 / 298.257223563) / 298.257223563  # first eccentricity squared [-]
DOLPHIN_CHANNELS = tuple(range(1, 10))  # J1..J9 on servo channels 1..9
UINT32_WRAP = 1 << 32  # SERVO_OUTPUT_RAW.time_usec is uint32: it wraps after 71.6 min

# HIL_SENSOR.fields_updated bits (MAVLink HIL_SENSOR_UPDATED_FLAGS): accel x/y/z (0–2),
# gyro x/y/z (3–5), mag x/y/z (6–8), abs_pressure (9), pressure_alt (11), temperature (12)
_FIELDS_IMU = 0b111111111
_FIELDS_PRESSURE = (1 << 9) | (1 << 11) | (1 << 12)
_GPS_FIX_3D = 3
_GPS_NO_FIX = 1
_UNKNOWN_U16 = 65535


@dataclass(frozen=True)
class Home:
    """Where the pool's NED origin lies on the Earth. Default: PX4 SITL's home (Zurich),
    which is also the firmware's default HOME_* parameters; any place works if both agree."""

    lat_deg: float = 47.397742
    lon_deg: float = 8.545594
    alt_m: float = 488.0


def ned_to_latlon_e7(x_m: float, y_m: float, home: Home) -> tuple[int, int]:
    phi = math.radians(home.lat_deg)
    k = 1.0 - WGS84_E2 * math.sin(phi) ** 2
    r_n = WGS84_A_M * (1.0 - WGS84_E2) / k**1.5  # meridian radius [m]
    r_e = WGS84_A_M / math.sqrt(k)  # prime-vertical radius [m]
    lat = home.lat_deg + math.degrees(x_m / (r_n + home.alt_m))
    lon = home.lon_deg + math.degrees(y_m / ((r_e + home.alt_m) * math.cos(phi)))
    return round(lat * 1e7), round(lon * 1e7)


def gps_velocity_fields(vn_mps: float, ve_mps: float) -> tuple[int, int, int, int]:
    """HIL_GPS's velocity fields (vel [cm/s], vn, ve [cm/s], cog [cdeg]) for a velocity over
    ground [m/s]; vel and cog UINT16_MAX ("unknown") and vn = ve = 0 when there is none.
    The firmware reads speed and course from vel and cog: the course to 0.01°, where the
    components' 1 cm/s would leave it up to 1.4° off at this body's 0.2 m/s."""
    if not (math.isfinite(vn_mps) and math.isfinite(ve_mps)):
        return _UNKNOWN_U16, 0, 0, _UNKNOWN_U16
    vel = min(round(math.hypot(vn_mps, ve_mps) * 100), _UNKNOWN_U16 - 1)
    cog = round(math.degrees(math.atan2(ve_mps, vn_mps)) * 100) % 36000
    return vel, round(vn_mps * 100), round(ve_mps * 100), cog


class HilEncoder:
    """Builds the plant's outgoing packets with its own MAVLink instance (its system id and
    packet sequence); the bytes are pymavlink's, packed by ``mavzenoh.hilwire``."""

    def __init__(self, sysid: int, home: Home | None = None) -> None:
        # The plant speaks for the vehicle it simulates (its system id), as HIL hardware does.
        self.mav: Any = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=1)
        self.home = home if home is not None else Home()
        # the pressure sensor's last reading (abs_pressure, pressure_alt, temperature),
        # repeated between readings with its bits clear; before the first: the atmosphere
        self._pressure: tuple[float, float, float] = (1013.25, 0.0, 20.0)

    def _pack(self, codec: Any, *values: Any) -> bytes:
        """Wire bytes, advancing the sequence number as MAVLink.send does (pack alone
        does not, and a receiver could not count lost packets)."""
        mav = self.mav
        data = hilwire.pack(codec, mav.seq, mav.srcSystem, mav.srcComponent, *values)
        mav.seq = (mav.seq + 1) % 256
        return data

    def sensors(self, sample: SensorSample) -> bytes:
        """HIL_GPS (when a fix is due) followed by HIL_SENSOR, as one payload."""
        out = b""
        if sample.gps is not None:
            fix = sample.gps
            if fix.valid:
                lat, lon = ned_to_latlon_e7(fix.x_m, fix.y_m, self.home)
                eph = min(round(fix.eph_m * 100), _UNKNOWN_U16 - 1)
                fix_type = _GPS_FIX_3D
            else:
                lat = lon = 0
                eph = _UNKNOWN_U16
                fix_type = _GPS_NO_FIX
            vel, vn, ve, cog = gps_velocity_fields(fix.vn_mps, fix.ve_mps)
            # wire order: time, lat, lon, alt, eph, epv, vel, vn, ve, vd, cog, fix, sats, id, yaw
            out += self._pack(
                hilwire.HIL_GPS, fix.time_usec, lat, lon, round(self.home.alt_m * 1000),
                eph, _UNKNOWN_U16, vel, vn, ve, 0, cog, fix_type, 10, 0, 0,
            )  # fmt: skip
        ax, ay, az = sample.accel_mps2
        gx, gy, gz = sample.gyro_radps
        mx, my, mz = sample.mag_gauss
        fields = _FIELDS_IMU
        if (reading := sample.pressure) is not None:
            fields |= _FIELDS_PRESSURE
            alt = -reading.depth_m + 0.0  # (+ 0.0: at the surface 0.0, never −0.0)
            self._pressure = (reading.abs_pressure_hpa, alt, reading.temperature_c)
        p_abs, p_alt, temperature = self._pressure
        return out + self._pack(
            hilwire.HIL_SENSOR, sample.time_usec, ax, ay, az, gx, gy, gz, mx, my, mz,
            p_abs, 0.0, p_alt, temperature, fields, 0,
        )  # fmt: skip

    def truth(self, truth: TruthState, depth: DepthTruth = SURFACE) -> bytes:
        """HIL_STATE_QUATERNION of the ground truth; roll, pitch, depth (alt = home − depth)
        and vertical speed from ``depth`` (default: at the surface, level, as the planar
        models are: yaw only)."""
        quaternion = attitude_quaternion(depth.roll_rad, depth.pitch_rad, truth.psi_rad)
        lat, lon = ned_to_latlon_e7(truth.x_m, truth.y_m, self.home)
        c, s = math.cos(truth.psi_rad), math.sin(truth.psi_rad)
        vn = truth.u_mps * c - truth.v_mps * s
        ve = truth.u_mps * s + truth.v_mps * c
        alt_mm = round((self.home.alt_m - depth.depth_m) * 1000)
        return self._pack(
            hilwire.HIL_STATE_QUATERNION, truth.time_usec, *quaternion, 0.0, 0.0,
            truth.r_radps, lat, lon, alt_mm, round(vn * 100),
            round(ve * 100), round(depth.w_mps * 100), 0,
            round(math.hypot(truth.u_mps, truth.v_mps) * 100), 0, 0, 1000,
        )  # fmt: skip


def attitude_quaternion(
    roll_rad: float, pitch_rad: float, yaw_rad: float
) -> tuple[float, float, float, float]:
    """(w, x, y, z) of the ZYX Euler angles (yaw, then pitch, then roll); level: exactly
    the yaw-only quaternion (cos ψ/2, 0, 0, sin ψ/2)."""
    half = 0.5 * yaw_rad
    if roll_rad == 0.0 and pitch_rad == 0.0:
        return math.cos(half), 0.0, 0.0, math.sin(half)
    cy, sy = math.cos(half), math.sin(half)
    cp, sp = math.cos(0.5 * pitch_rad), math.sin(0.5 * pitch_rad)
    cr, sr = math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


@dataclass(frozen=True)
class ServoAnswer:
    time_usec: int  # SERVO_OUTPUT_RAW.time_usec: the (uint32) time of the frame it answers
    pwm_us: np.ndarray  # (n,) one pulse per joint [µs], float64 for the servo model


class ServoDecoder:
    """Parses the firmware's payloads; anything that is not SERVO_OUTPUT_RAW is counted."""

    def __init__(
        self, sysid: int | None = None, channels: tuple[int, ...] = DOLPHIN_CHANNELS
    ) -> None:
        self.channels = channels  # the servo channel of each joint, in joint order
        self._fields = tuple(f"servo{n}_raw" for n in channels)
        self.mav: Any = mavlink.MAVLink(None)
        self.mav.robust_parsing = True
        self.sysid = sysid  # only answers of this system (None: any)
        self.bad_packets = 0
        self.other_messages = 0
        self.other_system = 0

    def decode(self, payload: bytes) -> list[ServoAnswer]:
        """The answers in one payload. A packet never spans two payloads: what is left of
        one cut short is dropped with its payload, so it cannot swallow the next one."""
        answers = []
        # clean packets by struct; anything else by pymavlink
        fast: list[Any] | None = hilwire.parse(payload, self.sysid)
        messages = fast
        if messages is None:
            try:
                messages = self.mav.parse_buffer(payload) or []
            except mavlink.MAVError:
                messages = [None]
            if len(self.mav.buf) - self.mav.buf_index:
                self.mav.buf, self.mav.buf_index = bytearray(), 0
                self.mav.expected_length = mavlink.HEADER_LEN_V1 + 2
                self.bad_packets += 1
        for msg in messages:
            if msg is None:
                self.bad_packets += 1
            elif (
                fast is None
                and self.sysid is not None
                and msg.get_type() != "BAD_DATA"
                and (msg.get_srcSystem() != self.sysid)
            ):
                self.other_system += 1
            elif msg.get_type() == "BAD_DATA":
                self.bad_packets += 1
            elif msg.get_type() == "SERVO_OUTPUT_RAW":
                pwm = np.array([getattr(msg, f) for f in self._fields], dtype=np.float64)
                answers.append(ServoAnswer(int(msg.time_usec), pwm))
            else:
                self.other_messages += 1
        return answers


def answered_time_usec(answer_usec: int, newest_frame_usec: int) -> int:
    """The full simulation time [µs] of the frame an answer stamped ``answer_usec`` (uint32)
    names, given the newest frame sent: the nearest time with those low 32 bits, so that
    comparisons hold across the wrap every 71.6 min. After ``newest_frame_usec`` means the
    answer names a frame not sent yet."""
    age = (newest_frame_usec - answer_usec) % UINT32_WRAP
    if age >= UINT32_WRAP // 2:
        return newest_frame_usec + UINT32_WRAP - age
    return newest_frame_usec - age


def answers_frame(answer_usec: int, frame_usec: int) -> bool:
    """Does an answer stamped ``answer_usec`` (uint32) answer the frame at ``frame_usec``?"""
    return answer_usec == frame_usec % UINT32_WRAP
