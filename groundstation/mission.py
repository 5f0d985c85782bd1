"""Mission items, the paper's sinusoidal mission (eq. 16) and QGC WPL 110 files.

A ``Waypoint`` is one MAVLink mission item in the encoding of MISSION_ITEM_INT: in the global
frames ``lat_e7``/``lon_e7`` are degrees × 1e7; in local frames they are the raw x/y fields
(metres × 1e4), as the MAVLink spec defines MISSION_ITEM_INT. Float fields travel as float32,
so two items are equal when they are equal as float32 (NaN equal to NaN): an upload followed
by a download compares equal.

QGC WPL 110 (the text format of QGroundControl, MAVProxy and Mission Planner): a first line
``QGC WPL 110``, then one tab-separated line per item::

    seq  current  frame  command  p1  p2  p3  p4  x/lat  y/lon  z/alt  autocontinue

with latitude and longitude in degrees (7 decimals keep the × 1e7 value exactly) and local
x/y in metres.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from firmware_py.comms.geo import E7, Home, e7_to_ned, ned_to_e7
from firmware_py.guidance.path import (
    DEFAULT_POINTS,
    PAPER_AMPLITUDE_M,
    PAPER_LENGTH_M,
    PAPER_PERIODS,
    sine_path,
)

FloatArray = npt.NDArray[np.float64]

FRAME_GLOBAL = 0
FRAME_LOCAL_NED = 1
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_LOCAL_ENU = 4
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_GLOBAL_TERRAIN_ALT = 10
FRAME_GLOBAL_TERRAIN_ALT_INT = 11
GLOBAL_FRAMES = frozenset(
    {
        FRAME_GLOBAL,
        FRAME_GLOBAL_RELATIVE_ALT,
        FRAME_GLOBAL_INT,
        FRAME_GLOBAL_RELATIVE_ALT_INT,
        FRAME_GLOBAL_TERRAIN_ALT,
        FRAME_GLOBAL_TERRAIN_ALT_INT,
    }
)
LOCAL_SCALE = 1e4  # MISSION_ITEM_INT carries local x, y in metres × 1e4
CMD_NAV_WAYPOINT = 16
WPL_HEADER = "QGC WPL 110"
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


def _f32(value: float) -> float:
    """``value`` as the float32 it becomes on the wire (NaN stays NaN)."""
    try:
        return float(struct.unpack("<f", struct.pack("<f", value))[0])
    except OverflowError:
        return math.copysign(math.inf, value)


def _key(value: float) -> float | None:
    v = _f32(value)
    return None if math.isnan(v) else v


def xy_scale(frame: int) -> float:
    """Divisor from MISSION_ITEM_INT x/y to the file's unit: 1e7 (deg), 1e4 (m) or 1."""
    if frame in GLOBAL_FRAMES:
        return E7
    if frame == FRAME_MISSION:
        return 1.0
    return LOCAL_SCALE


@dataclass(frozen=True, eq=False)
class Waypoint:
    """One mission item (MISSION_ITEM_INT encoding; a NAV_WAYPOINT unless told otherwise)."""

    lat_e7: int  # latitude [deg × 1e7] (global frames) or x [m × 1e4] (local frames)
    lon_e7: int  # longitude [deg × 1e7] or y [m × 1e4]
    alt_m: float = 0.0  # z: altitude [m] in the item's frame
    radius_m: float = 0.0  # param2: acceptance radius [m]; 0 = the vehicle's default
    hold_s: float = 0.0  # param1: hold time [s]
    pass_radius_m: float = 0.0  # param3
    yaw_deg: float = math.nan  # param4: yaw [deg], NaN = vehicle's choice
    frame: int = FRAME_GLOBAL_RELATIVE_ALT_INT  # MAV_FRAME
    command: int = CMD_NAV_WAYPOINT  # MAV_CMD
    autocontinue: int = 1

    def __post_init__(self) -> None:
        for name in ("lat_e7", "lon_e7"):
            value = getattr(self, name)
            if not (isinstance(value, int) and INT32_MIN <= value <= INT32_MAX):
                raise ValueError(f"{name} = {value!r} is not an int32")

    @property
    def is_global(self) -> bool:
        return self.frame in GLOBAL_FRAMES

    @property
    def lat_deg(self) -> float:
        return self.lat_e7 / E7

    @property
    def lon_deg(self) -> float:
        return self.lon_e7 / E7

    def key(self) -> tuple[object, ...]:
        """What equality compares: the item as it is on the wire (float32, NaN = NaN)."""
        return (
            self.lat_e7,
            self.lon_e7,
            _key(self.alt_m),
            _key(self.radius_m),
            _key(self.hold_s),
            _key(self.pass_radius_m),
            _key(self.yaw_deg),
            self.frame,
            self.command,
            self.autocontinue,
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Waypoint):
            return NotImplemented
        return self.key() == other.key()

    def __hash__(self) -> int:
        return hash(self.key())


def waypoints_from_ned(
    home: Home, points_ned: Iterable[Sequence[float]], radius_m: float = 0.0, alt_m: float = 0.0
) -> list[Waypoint]:
    """Global NAV_WAYPOINTs (frame GLOBAL_RELATIVE_ALT_INT) at NED points about ``home``."""
    items = []
    for point in points_ned:
        lat_e7, lon_e7 = ned_to_e7(home, float(point[0]), float(point[1]))
        items.append(Waypoint(lat_e7, lon_e7, alt_m=alt_m, radius_m=radius_m))
    return items


def sine_mission(
    x0_m: float,
    y0_m: float,
    heading_rad: float,
    home: Home,
    amplitude_m: float = PAPER_AMPLITUDE_M,
    periods: float = PAPER_PERIODS,
    length_m: float = PAPER_LENGTH_M,
    n_points: int = DEFAULT_POINTS,
    radius_m: float = 0.0,
) -> list[Waypoint]:
    """The eq. (16) path (``firmware_py.guidance.path.sine_path``) from (x0, y0) [m, NED
    about ``home``] along ``heading_rad``, as mission items; ``radius_m`` is each item's
    acceptance radius (0 = vehicle default)."""
    points = sine_path(amplitude_m, periods, length_m, n_points, x0_m, y0_m, heading_rad)
    return waypoints_from_ned(home, points, radius_m=radius_m)


def mission_xy(items: Sequence[Waypoint], home: Home) -> FloatArray:
    """(n, 2) NED (north, east) [m] about ``home`` of the items that have a position
    (global and local-NED frames; others are skipped)."""
    rows: list[tuple[float, float]] = []
    for item in items:
        if item.is_global:
            rows.append(e7_to_ned(home, item.lat_e7, item.lon_e7))
        elif item.frame == FRAME_LOCAL_NED:
            rows.append((item.lat_e7 / LOCAL_SCALE, item.lon_e7 / LOCAL_SCALE))
    return np.array(rows, dtype=np.float64).reshape(-1, 2)


# -- QGC WPL 110 ---------------------------------------------------------------------------
class WplError(ValueError):
    """A file that is not a readable QGC WPL 110 mission (the message names the line)."""


def _fmt(value: float) -> str:
    """Shortest decimal that gives the same float32 back (0.3, not 0.300000012)."""
    if math.isnan(value):
        return "nan"
    target = _f32(value)
    for digits in range(6, 10):
        text = f"{target:.{digits}g}"
        if _f32(float(text)) == target:
            return text
    return repr(target)


def _fmt_xy(raw: int, frame: int) -> str:
    scale = xy_scale(frame)
    if scale == E7:
        return f"{raw / E7:.7f}"
    if scale == LOCAL_SCALE:
        return f"{raw / LOCAL_SCALE:.4f}"
    return str(raw)


def write_wpl(path: Path | str, items: Sequence[Waypoint]) -> None:
    """Write ``items`` as QGC WPL 110 (item 0 marked current, as GCSs do)."""
    lines = [WPL_HEADER]
    for seq, item in enumerate(items):
        fields = [
            str(seq),
            "1" if seq == 0 else "0",
            str(item.frame),
            str(item.command),
            _fmt(item.hold_s),
            _fmt(item.radius_m),
            _fmt(item.pass_radius_m),
            _fmt(item.yaw_deg),
            _fmt_xy(item.lat_e7, item.frame),
            _fmt_xy(item.lon_e7, item.frame),
            _fmt(item.alt_m),
            str(item.autocontinue),
        ]
        lines.append("\t".join(fields))
    Path(path).write_text("\n".join(lines) + "\n", encoding="ascii")


def read_wpl(path: Path | str) -> list[Waypoint]:
    """Read a QGC WPL 110 file. Items keep the file's order; ``seq`` values must count from 0
    (the MAVLink mission protocol numbers items consecutively). Raises ``WplError``."""
    text = Path(path).read_text(encoding="utf-8", errors="replace")
    lines = [line.strip() for line in text.splitlines()]
    if not lines or not lines[0].startswith("QGC WPL"):
        raise WplError(f"{path}: not a QGC WPL file (first line must be '{WPL_HEADER}')")
    if lines[0].split()[-1] != "110":
        raise WplError(f"{path}: unsupported version {lines[0]!r} (expected '{WPL_HEADER}')")
    items: list[Waypoint] = []
    for number, line in enumerate(lines[1:], start=2):
        if not line or line.startswith("#"):
            continue
        fields = line.split("\t") if "\t" in line else line.split()
        if len(fields) != 12:
            raise WplError(f"{path}:{number}: expected 12 fields, found {len(fields)}")
        try:
            seq, frame, command, autocontinue = (int(fields[i]) for i in (0, 2, 3, 11))
            p1, p2, p3, p4, x, y, z = (float(fields[i]) for i in range(4, 11))
        except ValueError as exc:
            raise WplError(f"{path}:{number}: {exc}") from None
        if seq != len(items):
            raise WplError(f"{path}:{number}: seq {seq}, expected {len(items)}")
        scale = xy_scale(frame)
        if not (math.isfinite(x) and math.isfinite(y)):
            raise WplError(f"{path}:{number}: x/y must be finite")
        try:
            items.append(
                Waypoint(
                    lat_e7=round(x * scale),
                    lon_e7=round(y * scale),
                    alt_m=z,
                    radius_m=p2,
                    hold_s=p1,
                    pass_radius_m=p3,
                    yaw_deg=p4,
                    frame=frame,
                    command=command,
                    autocontinue=autocontinue,
                )
            )
        except ValueError as exc:
            raise WplError(f"{path}:{number}: {exc}") from None
    return items
