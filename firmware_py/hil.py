"""The firmware's half of the MAVLink HIL contract (docs/interface.md).

In: ``HIL_GPS`` (held until the next sensor frame; its speed and course over ground, when
given, become the fix's velocity) and ``HIL_SENSOR``, which becomes one ``SensorFrame``.
Out: ``SERVO_OUTPUT_RAW`` stamped with the ``time_usec`` of the frame it answers. The
compass heading is computed here from the magnetometer vector, ψ = atan2(−m_y, m_x): the
paper's robot swims level, so no tilt compensation is needed, and the plant's field has no
declination. A body that rolls and pitches (the 6-DOF plant) sets EKF_TILT = 1: the field is
levelled with the accelerometer's roll and pitch first (`tilt_compensated_heading`) and the
yaw rate the EKF fuses is the Euler rate ψ̇ of the 3-axis gyro (`euler_yaw_rate`). Roll
and pitch come from the accelerometer's gravity vector (``attitude_from_accel``) and the
external pressure sensor's reading from ``abs_pressure`` when its ``fields_updated`` bit is
set (NaN otherwise; the depth filter checks its range, firmware_py/depth/).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import common as mavlink  # MAVLink 2 whatever MAVLINK20 says

from firmware_py.comms.codec import discard_partial
from firmware_py.messages import PositionFix, SensorFrame, ServoFrame
from mavzenoh import hilwire

GPS_FIX_3D = 3
UINT16_UNKNOWN = 65535  # HIL_GPS's "unknown" for vel, cog, eph, epv
UINT32_WRAP = 1 << 32
ACCEL_BITS = 0b111  # HIL_SENSOR_UPDATED_XACC | YACC | ZACC
ABS_PRESSURE_BIT = 1 << 9  # HIL_SENSOR_UPDATED_ABS_PRESSURE
TEMPERATURE_BIT = 1 << 12  # HIL_SENSOR_UPDATED_TEMPERATURE
LatLonToNed = Callable[[int, int], tuple[float, float]]  # (lat, lon) degE7 → (x, y) [m]


def compass_heading(mag_x: float, mag_y: float) -> float:
    """Heading [rad] from a level body-frame magnetometer; NaN when the field is zero/NaN."""
    if not (math.isfinite(mag_x) and math.isfinite(mag_y)) or (mag_x == 0.0 and mag_y == 0.0):
        return math.nan
    return math.atan2(-mag_y, mag_x)


def tilt_compensated_heading(
    mag: tuple[float, float, float], roll_rad: float, pitch_rad: float
) -> float:
    """Heading [rad] of a rolled and pitched body from its magnetometer, the field levelled
    with the accelerometer's roll φ and pitch θ (zyx Euler angles): m_h = R_y(θ) R_x(φ) m_b,
    ψ = atan2(−m_hy, m_hx), i.e. m_hx = m_x cos θ + (m_y sin φ + m_z cos φ) sin θ,
    m_hy = m_y cos φ − m_z sin φ (Caruso, "Applications of magnetic sensors for low cost
    compass systems", Honeywell, IEEE PLANS 2000, eq. 2; ArduPilot's Compass::calculate_heading
    does the same with its DCM). φ = θ = 0: `compass_heading`'s number exactly."""
    mx, my, mz = mag
    if roll_rad == 0.0 and pitch_rad == 0.0:
        return compass_heading(mx, my)
    if not (math.isfinite(roll_rad) and math.isfinite(pitch_rad) and math.isfinite(mz)):
        return math.nan
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    ct, st = math.cos(pitch_rad), math.sin(pitch_rad)
    return compass_heading(mx * ct + (my * sr + mz * cr) * st, my * cr - mz * sr)


def euler_yaw_rate(gyro: tuple[float, float, float], roll_rad: float, pitch_rad: float) -> float:
    """ψ̇ [rad/s] from a 3-axis gyro's body rates (p, q, r) and the roll φ and pitch θ:
    ψ̇ = (q sin φ + r cos φ) / cos θ (Fossen 2021, eq. 2.29, the third row of T(Θ)): what
    the compass's heading changes by, which the body's r is not once it rolls in a turn.
    φ = θ = 0: r exactly."""
    _p, q, r = gyro  # p (roll rate) does not turn the heading
    if roll_rad == 0.0 and pitch_rad == 0.0:
        return r
    c_th = math.cos(pitch_rad)
    if not (math.isfinite(roll_rad) and math.isfinite(pitch_rad)) or c_th <= 0.0:
        return math.nan
    return (q * math.sin(roll_rad) + r * math.cos(roll_rad)) / c_th


def attitude_from_accel(ax: float, ay: float, az: float) -> tuple[float, float]:
    """Roll φ and pitch θ [rad] of a body at rest from its accelerometer's specific force
    f_b = [g sin θ, −g cos θ sin φ, −g cos θ cos φ]: φ = atan2(−f_y, −f_z),
    θ = atan2(f_x, √(f_y² + f_z²)); NaN, NaN when the vector is zero or not finite. A
    swimming body's own acceleration tilts this vector (a few degrees at this body's
    beat): a tilt filter fusing the gyros is the next step once the plant reports p, q."""
    if not (math.isfinite(ax) and math.isfinite(ay) and math.isfinite(az)):
        return math.nan, math.nan
    if ax == 0.0 and ay == 0.0 and az == 0.0:
        return math.nan, math.nan
    return math.atan2(-ay, -az), math.atan2(ax, math.hypot(ay, az))


def gps_velocity(vel_cmps: int, cog_cdeg: int) -> tuple[float, float]:
    """North and east velocity [m/s] from HIL_GPS's speed (vel, cm/s) and course over ground
    (cog, cdeg, clockwise from north); NaN, NaN when either is UINT16_MAX ("unknown"), as a
    receiver without a velocity solution sends. Speed and course rather than vn, ve: the
    course is given to 0.01°, the components only to 1 cm/s."""
    if vel_cmps == UINT16_UNKNOWN or cog_cdeg == UINT16_UNKNOWN:
        return math.nan, math.nan
    speed, course = vel_cmps * 0.01, math.radians(cog_cdeg * 0.01)
    return speed * math.cos(course), speed * math.sin(course)


class HilDecoder:
    """Turns the plant's payloads into sensor frames; counts what it cannot use."""

    def __init__(
        self, to_ned: LatLonToNed, sysid: int | None = None, tilt_compensated: bool = False
    ) -> None:
        self._to_ned = to_ned
        # EKF_TILT = 1: heading and yaw rate of a tilting body (the accelerometer's roll and
        # pitch, the 3-axis gyro); 0: the level compass and gyro z (the paper's surface swimmer)
        self.tilt_compensated = tilt_compensated
        self._sysid = sysid  # only frames of this system (the plant speaks as the vehicle)
        self._mav: Any = mavlink.MAVLink(None)
        self._mav.robust_parsing = True
        self._pending_fix: PositionFix | None = None
        self.bad_packets = 0
        self.other_messages = 0
        self.gps_no_fix = 0
        self.other_system = 0  # packets from another system id: ignored

    def decode(self, payload: bytes) -> list[SensorFrame]:
        frames: list[SensorFrame] = []
        # clean packets by struct (mavzenoh.hilwire, pymavlink's bytes); the rest by pymavlink
        fast = hilwire.parse(payload, self._sysid) if not self._mav.buf_len() else None
        try:
            messages = fast if fast is not None else self._mav.parse_buffer(payload) or []
        except mavlink.MAVError:
            self.bad_packets += 1
            messages = []
        if discard_partial(self._mav):  # a packet never spans two payloads
            self.bad_packets += 1
        for msg in messages:
            kind = msg.get_type()
            foreign = fast is None and kind != "BAD_DATA" and self._sysid is not None
            if foreign and msg.get_srcSystem() != self._sysid:
                self.other_system += 1
                continue
            if kind == "HIL_GPS":
                self._on_gps(msg)
            elif kind == "HIL_SENSOR":
                fields = int(msg.fields_updated)
                roll = pitch = math.nan
                if fields & ACCEL_BITS == ACCEL_BITS:
                    roll, pitch = attitude_from_accel(
                        float(msg.xacc), float(msg.yacc), float(msg.zacc)
                    )
                pressure = float(msg.abs_pressure) if fields & ABS_PRESSURE_BIT else math.nan
                temp = float(msg.temperature) if fields & TEMPERATURE_BIT else math.nan
                mag = (float(msg.xmag), float(msg.ymag), float(msg.zmag))
                gyro_z, heading = float(msg.zgyro), compass_heading(mag[0], mag[1])
                if self.tilt_compensated:
                    gyro = (float(msg.xgyro), float(msg.ygyro), gyro_z)
                    gyro_z = euler_yaw_rate(gyro, roll, pitch)
                    heading = tilt_compensated_heading(mag, roll, pitch)
                frames.append(
                    SensorFrame(
                        time_usec=int(msg.time_usec),
                        gyro_z_radps=gyro_z,
                        heading_rad=heading,
                        fix=self._pending_fix,
                        pressure_hpa=pressure,
                        pressure_temp_c=temp,
                        roll_rad=roll,
                        pitch_rad=pitch,
                    )
                )
                self._pending_fix = None
            elif kind == "BAD_DATA":
                self.bad_packets += 1
            else:
                self.other_messages += 1
        return frames

    def _on_gps(self, msg: Any) -> None:
        if int(msg.fix_type) < GPS_FIX_3D:
            self.gps_no_fix += 1
            self._pending_fix = None
            return
        x_m, y_m = self._to_ned(int(msg.lat), int(msg.lon))
        vn_mps, ve_mps = gps_velocity(int(msg.vel), int(msg.cog))
        self._pending_fix = PositionFix(int(msg.time_usec), x_m, y_m, vn_mps, ve_mps)


def channel_pulses(pwm_us: tuple[int, ...], channels: tuple[int, ...]) -> list[int]:
    """The 16 channels of SERVO_OUTPUT_RAW (0 where no joint listens) from one pulse per
    joint and each joint's channel."""
    out = [0] * 16
    for pulse, channel in zip(pwm_us, channels, strict=True):
        out[channel - 1] = pulse
    return out


DOLPHIN_CHANNELS = tuple(range(1, 10))  # J1..J9 on channels 1..9


class ServoEncoder:
    def __init__(
        self, sysid: int, compid: int = 1, channels: tuple[int, ...] = DOLPHIN_CHANNELS
    ) -> None:
        self._mav: Any = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.channels = channels  # each joint's servo channel (firmware_py/frame.py)

    def encode(self, frame: ServoFrame) -> bytes:
        """SERVO_OUTPUT_RAW with each joint's pulse on its channel (9–16 are MAVLink 2
        extension fields). Its time_usec is uint32: the frame time modulo 2³² µs (71.6 min)."""
        pwm = channel_pulses(frame.pwm_us, self.channels)
        mav = self._mav  # wire order: time, servo1–8, port, servo9–16
        data = hilwire.pack(
            hilwire.SERVO_OUTPUT_RAW, mav.seq, mav.srcSystem, mav.srcComponent,
            frame.time_usec % UINT32_WRAP, *pwm[:8], 0, *pwm[8:],
        )  # fmt: skip
        mav.seq = (mav.seq + 1) % 256  # as MAVLink.send does
        return data
