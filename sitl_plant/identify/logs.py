"""Flight logs as identification reads them: the pulses the vehicle sent its servos and where
it was, on the vehicle's own clock.

Two forms (docs/identification.md has an example of each):

* a ``.tlog`` (what ``dolphin-gcs record``, MAVProxy or QGroundControl write): pulses from
  SERVO_OUTPUT_RAW (``time_usec``, servoN_raw on each joint's channel), the position from
  GLOBAL_POSITION_INT (or the raw GPS_RAW_INT, or LOCAL_POSITION_NED), the heading from
  ATTITUDE (or GLOBAL_POSITION_INT's hdg, VFR_HUD's heading). Times are the vehicle's
  (``time_boot_ms``, ``time_usec``), not the log's wall-clock stamps: a simulator in lockstep
  runs faster or slower than the wall clock;
* a CSV with a header (motion capture's form): ``time_s``, ``x_m``, ``y_m`` (north, east of
  any origin) and ``heading_deg`` (or ``heading_rad``), and one ``ch<N>_us`` column per servo
  channel; a row may carry a pose, pulses or both (empty cells: not measured).

What a log gets wrong is handled and counted, never fatal (`LogCounts`): packets lost (gaps in
the MAVLink sequence numbers), records repeated or out of order, gaps in a stream, and the
vehicle's clock jumping (a reboot, a wrap). A log without pulses or without positions is
refused (`LogError`), saying which and what it did contain.
"""

from __future__ import annotations

import csv
import math
import os
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import vehicles

EARTH_RADIUS_M = 6378137.0  # WGS84 equatorial radius [m]; hil.py's flat-earth conversion
WGS84_E2 = 6.69437999014e-3  # WGS84 first eccentricity squared
CLOCK_JUMP_S = 5.0  # a stream's clock moving back, or forward by more than this, is a jump
UINT32_US_WRAP = 1 << 32  # SERVO_OUTPUT_RAW.time_usec is uint32: wraps every 71.6 min


class LogError(ValueError):
    """A log identification cannot use, and why."""


@dataclass
class LogCounts:
    """What was wrong with the log, counted."""

    records: int = 0  # messages read
    bad_records: int = 0  # unreadable records (skipped)
    dropped_packets: int = 0  # packets lost, from gaps in the MAVLink sequence
    duplicates: int = 0  # a stream's sample at a time it already had (dropped)
    out_of_order: int = 0  # samples older than the one before (sorted in)
    clock_jumps: int = 0  # the vehicle's clock jumped (the log is split there)
    pulse_gaps: int = 0  # gaps in the pulses > 2.5 × their usual interval
    pose_gaps: int = 0  # gaps in the positions > 2.5 × their usual interval
    other_systems: int = 0  # messages of other vehicles (ignored)

    def describe(self) -> str:
        items = [f"{k.replace('_', ' ')} {v}" for k, v in vars(self).items() if v]
        return ", ".join(items) or "nothing"


@dataclass(frozen=True)
class FlightLog:
    """A log on the vehicle's clock [s], one epoch per clock (``epoch``: the samples between
    two clock jumps; no segment crosses one)."""

    source: str
    pulse_t_s: np.ndarray  # (M,) times of the pulses [s]
    pulses_us: np.ndarray  # (M, n_joints) pulse of each joint (vehicle order) [µs]
    pulse_epoch: np.ndarray  # (M,) int
    pose_t_s: np.ndarray  # (N,) times of the positions [s]
    x_m: np.ndarray  # (N,) north of the antenna [m]
    y_m: np.ndarray  # (N,) east [m]
    pose_epoch: np.ndarray  # (N,)
    heading_t_s: np.ndarray  # (K,) times of the headings [s]
    psi_rad: np.ndarray  # (K,) heading [rad]
    heading_epoch: np.ndarray  # (K,)
    # measured rates, where the log has them (an EKF's velocity, a gyro's yaw rate): the
    # segments' starts use them instead of differentiating positions and headings
    rate_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (R,) [s]
    r_radps: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (R,) yaw rate
    velocity_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (V,) [s]
    vn_mps: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (V,) north
    ve_mps: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (V,) east
    counts: LogCounts = field(default_factory=LogCounts)
    sysid: int | None = None
    position_source: str = ""  # which message the positions came from
    heading_source: str = ""

    @property
    def duration_s(self) -> float:
        if self.pose_t_s.size == 0:
            return 0.0
        return float(self.pose_t_s[-1] - self.pose_t_s[0])

    @property
    def pulse_rate_hz(self) -> float:
        d = np.diff(self.pulse_t_s)
        d = d[d > 0]
        return float(1.0 / np.median(d)) if d.size else 0.0


def read_log(path: Path | str, vehicle: vehicles.Vehicle, sysid: int | None = None) -> FlightLog:
    """Read a ``.tlog`` or ``.csv`` (by its suffix); raises `LogError`."""
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such log")
    if not os.access(path, os.R_OK) or path.is_dir():
        raise LogError(f"{path}: cannot be read")
    if path.suffix.lower() == ".csv":
        return read_csv(path, vehicle)
    return read_tlog(path, vehicle, sysid)


# -- streams: samples with their clock's problems handled --------------------------------


@dataclass
class _Stream:
    """One stream's samples (time [s], values), in arrival order."""

    t: list[float] = field(default_factory=list)
    values: list[tuple[float, ...]] = field(default_factory=list)

    def add(self, t_s: float, values: tuple[float, ...]) -> None:
        self.t.append(t_s)
        self.values.append(values)


def _clean(
    stream: _Stream, counts: LogCounts, width: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """(t, values, epoch, clock jumps): clock jumps split epochs; duplicates dropped; the
    few samples out of order sorted into their epoch. The jumps are returned, not counted:
    each stream sees the vehicle's clock jump (the log's count is theirs, not their sum)."""
    if not stream.t:
        return np.zeros(0), np.zeros((0, width)), np.zeros(0, dtype=int), 0
    t = np.asarray(stream.t, dtype=float)
    vals = np.asarray(stream.values, dtype=float).reshape(len(stream.t), width)
    epoch = np.zeros(t.size, dtype=int)
    e, last = 0, t[0]
    for i in range(1, t.size):
        step = t[i] - last
        if step < -CLOCK_JUMP_S or step > 10 * CLOCK_JUMP_S:
            e += 1
            last = t[i]
        elif step < 0:
            counts.out_of_order += 1
        else:
            last = t[i]
        epoch[i] = e
    order = np.lexsort((t, epoch))
    t, vals, epoch = t[order], vals[order], epoch[order]
    keep = np.ones(t.size, dtype=bool)
    keep[1:] = ~((np.diff(t) == 0) & (np.diff(epoch) == 0))
    counts.duplicates += int(np.sum(~keep))
    return t[keep], vals[keep], epoch[keep], e


def _gaps(t: np.ndarray, epoch: np.ndarray) -> int:
    if t.size < 3:
        return 0
    d = np.diff(t)[np.diff(epoch) == 0]
    if d.size == 0:
        return 0
    return int(np.sum(d > 2.5 * np.median(d)))


def _assemble(
    source: str,
    pulses: _Stream,
    poses: _Stream,
    headings: _Stream,
    counts: LogCounts,
    n_joints: int,
    rates: _Stream | None = None,
    velocities: _Stream | None = None,
    **meta: Any,
) -> FlightLog:
    found = (
        f"{counts.records} records: {len(pulses.t)} pulse samples, {len(poses.t)} positions, "
        f"{len(headings.t)} headings"
    )
    if not pulses.t:
        raise LogError(f"{source}: no servo pulses in the log ({found}); {meta.pop('hint_pulses')}")
    if not poses.t:
        raise LogError(f"{source}: no positions in the log ({found}); {meta.pop('hint_poses')}")
    meta.pop("hint_pulses", None)
    meta.pop("hint_poses", None)
    pt, pv, pe, pj = _clean(pulses, counts, n_joints)
    xt, xv, xe, xj = _clean(poses, counts, 2)
    ht, hv, he, hj = _clean(headings, counts, 1)
    counts.clock_jumps = max(pj, xj, hj)
    counts.pulse_gaps, counts.pose_gaps = _gaps(pt, pe), _gaps(xt, xe)
    rt, rv, _, _ = _clean(rates or _Stream(), LogCounts(), 1)
    vt, vv, _, _ = _clean(velocities or _Stream(), LogCounts(), 2)
    return FlightLog(
        source=source,
        pulse_t_s=pt,
        pulses_us=pv,
        pulse_epoch=pe,
        pose_t_s=xt,
        x_m=xv[:, 0],
        y_m=xv[:, 1],
        pose_epoch=xe,
        heading_t_s=ht,
        psi_rad=hv[:, 0],
        heading_epoch=he,
        rate_t_s=rt,
        r_radps=rv[:, 0],
        velocity_t_s=vt,
        vn_mps=vv[:, 0],
        ve_mps=vv[:, 1],
        counts=counts,
        **meta,
    )


# -- .tlog --------------------------------------------------------------------------------


def latlon_to_ned(lat_deg: float, lon_deg: float, home: tuple[float, float]) -> tuple[float, float]:
    """North, east [m] of (lat, lon) from home: the flat-earth (local tangent plane) inverse
    of the plant's `hil.ned_to_latlon_e7`, exact to < 1 mm over a pool."""
    phi = math.radians(home[0])
    s = math.sin(phi)
    r_n = EARTH_RADIUS_M * (1 - WGS84_E2) / (1 - WGS84_E2 * s * s) ** 1.5
    r_e = EARTH_RADIUS_M / math.sqrt(1 - WGS84_E2 * s * s)
    north = math.radians(lat_deg - home[0]) * r_n
    east = math.radians(lon_deg - home[1]) * r_e * math.cos(phi)
    return north, east


def _pulses_of(msg: Any, channels: tuple[int, ...]) -> tuple[float, ...]:
    return tuple(float(getattr(msg, f"servo{c}_raw", 0) or 0) for c in channels)


def read_tlog(path: Path, vehicle: vehicles.Vehicle, sysid: int | None = None) -> FlightLog:
    """Read a ``.tlog`` of ``vehicle`` (the one vehicle in it, or ``sysid``)."""
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavutil

    counts = LogCounts()
    try:
        conn: Any = mavutil.mavlink_connection(str(path), dialect="common", robust_parsing=True)
    except OSError as exc:
        raise LogError(f"{path}: cannot be read: {exc.strerror or exc}") from exc
    messages: list[Any] = []
    try:
        while True:
            try:
                msg = conn.recv_match()
            except Exception:  # pymavlink raises on some corrupt records
                counts.bad_records += 1
                continue
            if msg is None:
                break
            if msg.get_type() == "BAD_DATA":
                counts.bad_records += 1
                continue
            messages.append(msg)
    finally:
        conn.close()
    if not messages:
        raise LogError(f"{path}: not a MAVLink log (no message could be read)")
    vehicles_in = Counter(
        m.get_srcSystem()
        for m in messages
        if m.get_type() == "HEARTBEAT" and m.type != mavlink_gcs_type()
    )
    if sysid is None:
        if len(vehicles_in) > 1:
            raise LogError(
                f"{path}: the log holds several vehicles (system ids "
                f"{', '.join(map(str, sorted(vehicles_in)))}): choose one with --sysid"
            )
        sysid = next(iter(vehicles_in), None)
    elif sysid not in vehicles_in:
        have = ", ".join(map(str, sorted(vehicles_in))) or "none"
        raise LogError(
            f"{path}: a log of another vehicle: no vehicle with system id {sysid} in it "
            f"(the log's: {have})"
        )
    _check_same_vehicle(path, messages, sysid, vehicle)
    channels = vehicle.channels
    pulses, poses, headings, fallback_heading = _Stream(), _Stream(), _Stream(), _Stream()
    raw_gps, local, rates, velocities = _Stream(), _Stream(), _Stream(), _Stream()
    home: tuple[float, float] | None = None
    last_seq: int | None = None
    now_s = 0.0  # the vehicle's clock at the latest timed message (VFR_HUD has none)
    for msg in messages:
        if sysid is not None and msg.get_srcSystem() != sysid:
            counts.other_systems += 1
            continue
        counts.records += 1
        if msg.get_srcComponent() == 1:
            seq = msg.get_seq()
            if last_seq is not None:
                counts.dropped_packets += (seq - last_seq - 1) % 256
            last_seq = seq
        kind = msg.get_type()
        if hasattr(msg, "time_boot_ms"):
            now_s = msg.time_boot_ms * 1e-3
        if kind == "SERVO_OUTPUT_RAW":
            pulses.add(msg.time_usec * 1e-6, _pulses_of(msg, channels))
        elif kind == "HOME_POSITION":
            home = (msg.latitude * 1e-7, msg.longitude * 1e-7)
        elif kind == "GLOBAL_POSITION_INT":
            if msg.lat == 0 and msg.lon == 0:
                continue
            poses.add(msg.time_boot_ms * 1e-3, (msg.lat * 1e-7, msg.lon * 1e-7))
            velocities.add(msg.time_boot_ms * 1e-3, (msg.vx * 0.01, msg.vy * 0.01))
            if msg.hdg != 65535:
                fallback_heading.add(msg.time_boot_ms * 1e-3, (math.radians(msg.hdg / 100),))
        elif kind == "GPS_RAW_INT" and msg.fix_type >= 2:
            raw_gps.add(msg.time_usec * 1e-6, (msg.lat * 1e-7, msg.lon * 1e-7))
        elif kind == "LOCAL_POSITION_NED":
            local.add(msg.time_boot_ms * 1e-3, (msg.x, msg.y))
        elif kind == "ATTITUDE":
            headings.add(msg.time_boot_ms * 1e-3, (float(msg.yaw),))
            rates.add(msg.time_boot_ms * 1e-3, (float(msg.yawspeed),))
        elif kind == "VFR_HUD" and not headings.t:
            fallback_heading.add(now_s, (math.radians(msg.heading),))
    position_source = "GLOBAL_POSITION_INT"
    if not poses.t and raw_gps.t:
        poses, position_source = raw_gps, "GPS_RAW_INT"
    if poses.t and position_source in ("GLOBAL_POSITION_INT", "GPS_RAW_INT"):
        origin = home if home is not None else (poses.values[0][0], poses.values[0][1])
        poses.values = [latlon_to_ned(lat, lon, origin) for lat, lon in poses.values]
    elif local.t:
        poses, position_source = local, "LOCAL_POSITION_NED"
    if position_source != "GLOBAL_POSITION_INT":
        velocities = _Stream()  # the raw GPS's positions: no velocity of the same point
    heading_source = "ATTITUDE"
    if not headings.t:
        headings, heading_source = fallback_heading, "GLOBAL_POSITION_INT.hdg"
    _unwrap_servo_clock(pulses)
    return _assemble(
        str(path),
        pulses,
        poses,
        headings,
        counts,
        vehicle.n_joints,
        rates,
        velocities,
        sysid=sysid,
        position_source=position_source,
        heading_source=heading_source,
        hint_pulses="record SERVO_OUTPUT_RAW (dolphin-gcs record streams it)",
        hint_poses="record GLOBAL_POSITION_INT, GPS_RAW_INT or LOCAL_POSITION_NED",
    )


def mavlink_gcs_type() -> int:
    """MAV_TYPE_GCS: heartbeats a ground station sends are not a vehicle's."""
    from pymavlink.dialects.v20 import common

    return int(common.MAV_TYPE_GCS)


def _unwrap_servo_clock(pulses: _Stream) -> None:
    """SERVO_OUTPUT_RAW's uint32 µs wraps every 71.6 min: carry it on (not a clock jump)."""
    wrap_s = UINT32_US_WRAP * 1e-6
    offset, last = 0.0, None
    for i, t in enumerate(pulses.t):
        if last is not None and t + offset < last - 0.5 * wrap_s:
            offset += wrap_s
        pulses.t[i] = t + offset
        last = pulses.t[i]


def _check_same_vehicle(
    path: Path, messages: Iterable[Any], sysid: int | None, vehicle: vehicles.Vehicle
) -> None:
    """A vehicle that reports its length (VEH_LENGTH, as dolphin-fw does) must be the file's."""
    for msg in messages:
        if (
            msg.get_type() == "PARAM_VALUE"
            and (sysid is None or msg.get_srcSystem() == sysid)
            and str(msg.param_id).rstrip("\x00") == "VEH_LENGTH"
        ):
            length = float(msg.param_value)
            if abs(length - vehicle.length_m) > 0.005 * vehicle.length_m:
                raise LogError(
                    f"{path}: a log of another vehicle: it reports VEH_LENGTH {length:g} m, "
                    f"the vehicle file {vehicle.key!r} is {vehicle.length_m:g} m long"
                )
            return


# -- .csv ---------------------------------------------------------------------------------


def read_csv(path: Path, vehicle: vehicles.Vehicle) -> FlightLog:
    """Read a CSV log by its column names (docs/identification.md)."""
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    except (OSError, UnicodeDecodeError) as exc:
        raise LogError(f"{path}: cannot be read: {exc}") from exc
    if not rows:
        raise LogError(f"{path}: an empty CSV (a header and rows are needed)")
    columns = set(rows[0])
    if "time_s" not in columns:
        raise LogError(f"{path}: no time_s column (columns: {', '.join(sorted(columns))})")
    wanted = [f"ch{c}_us" for c in vehicle.channels]
    heading_col = "heading_deg" if "heading_deg" in columns else "heading_rad"
    counts = LogCounts()
    pulses, poses, headings, rates, velocities = (
        _Stream(),
        _Stream(),
        _Stream(),
        _Stream(),
        _Stream(),
    )
    has_pulses = all(c in columns for c in wanted)
    for row in rows:
        counts.records += 1
        try:
            t = float(row["time_s"])
        except (TypeError, ValueError):
            counts.bad_records += 1
            continue
        try:
            if has_pulses and all(row.get(c) not in ("", None) for c in wanted):
                pulses.add(t, tuple(float(row[c]) for c in wanted))
            if row.get("x_m") not in ("", None) and row.get("y_m") not in ("", None):
                poses.add(t, (float(row["x_m"]), float(row["y_m"])))
            if row.get(heading_col) not in ("", None):
                h = float(row[heading_col])
                headings.add(t, (math.radians(h) if heading_col == "heading_deg" else h,))
            if row.get("yaw_rate_deg_s") not in ("", None):
                rates.add(t, (math.radians(float(row["yaw_rate_deg_s"])),))
            if row.get("vn_mps") not in ("", None) and row.get("ve_mps") not in ("", None):
                velocities.add(t, (float(row["vn_mps"]), float(row["ve_mps"])))
        except ValueError:
            counts.bad_records += 1
    missing = [c for c in wanted if c not in columns]
    return _assemble(
        str(path),
        pulses,
        poses,
        headings,
        counts,
        vehicle.n_joints,
        rates,
        velocities,
        position_source="CSV x_m, y_m",
        heading_source=f"CSV {heading_col}",
        hint_pulses=(
            f"columns {', '.join(missing)} missing (one ch<N>_us per servo channel of "
            f"{vehicle.key!r}: {', '.join(wanted)})"
            if missing
            else "every row's pulse cells are empty"
        ),
        hint_poses="columns x_m and y_m (metres north and east) are needed",
    )
