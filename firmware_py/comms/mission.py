"""Mission items as the vehicle keeps them, their validation, and the path guidance follows.

An accepted mission is kept exactly as it was uploaded (``MissionItem``s in the encoding of
MISSION_ITEM_INT, so a download returns what was sent) together with what guidance needs (a
``WaypointPath`` in local NED) and the map from path waypoints back to mission ``seq``s (for
MISSION_CURRENT and MISSION_ITEM_REACHED).

What is accepted (docs/mavlink.md, "Missions"):

* only ``MAV_CMD_NAV_WAYPOINT``; any other command is refused with MAV_MISSION_UNSUPPORTED
  (the vehicle would not execute it, and a mission that silently skips commands is a wrong
  mission). Item 0 is an ordinary waypoint, as the MAVLink spec, PX4 and MAVSDK have it; an
  ArduPilot-style home item 0 (QGC WPL files loaded by MAVProxy) becomes the path's first
  waypoint, which is where the vehicle starts anyway.
* frames GLOBAL_INT (5), GLOBAL_RELATIVE_ALT_INT (6), the legacy GLOBAL (0) and
  GLOBAL_RELATIVE_ALT (3) — with degrees × 1e7 in MISSION_ITEM_INT (MAVProxy sends these) or
  degrees in the float MISSION_ITEM — and LOCAL_NED (1: metres × 1e4 in MISSION_ITEM_INT, metres
  in MISSION_ITEM, about home).
* depth as ArduSub takes it: a negative altitude in GLOBAL_RELATIVE_ALT(_INT) is a depth
  below the surface (the relative frames' zero is home's altitude, the water's surface);
  zero or positive is the surface. A depth the depth fence refuses (below FENCE_DPT_MAX —
  the pool's floor — or between the surface and FENCE_DPT_MIN) refuses the mission with
  MAV_MISSION_INVALID_PARAM7 and the reason. The other frames' altitude is not a depth and
  only checked: the absolute frames' AMSL altitude, which tools fill with 0 or their own
  home, would mean hundreds of metres.
* param2 is the acceptance radius [m] (NaN or 0: the WP_RADIUS default); params 1, 3, 4 are
  not used.
* consecutive waypoints closer than ``WaypointPath.MIN_SEGMENT_M`` are merged (a home item 0
  equal to waypoint 1 is common); at least two distinct waypoints must remain.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from firmware_py.comms.codec import MavMessage, mavlink
from firmware_py.comms.geo import E7, MAX_RANGE_M, Home, from_e7, global_to_ned
from firmware_py.depth import DepthFence
from firmware_py.guidance.path import WaypointPath
from firmware_py.persist import write_atomic

FRAME_GLOBAL = mavlink.MAV_FRAME_GLOBAL  # 0
FRAME_LOCAL_NED = mavlink.MAV_FRAME_LOCAL_NED  # 1
FRAME_GLOBAL_RELATIVE_ALT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT  # 3
FRAME_GLOBAL_INT = mavlink.MAV_FRAME_GLOBAL_INT  # 5
FRAME_GLOBAL_RELATIVE_ALT_INT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT  # 6
GLOBAL_FRAMES = frozenset(
    {FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT}
)
LOCAL_FRAMES = frozenset({FRAME_LOCAL_NED})
LOCAL_SCALE = 1e4  # MISSION_ITEM_INT carries local x, y in metres × 1e4
INT32_MAX = 2**31 - 1
CMD_NAV_WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT

FILE_FORMAT = "robodolphin-mission"
FILE_VERSION = 1


@dataclass(frozen=True)
class MissionItem:
    """One mission item in MISSION_ITEM_INT encoding (what the vehicle stores and returns)."""

    seq: int
    frame: int  # MAV_FRAME, as received
    command: int  # MAV_CMD
    current: int
    autocontinue: int
    param1: float  # hold time [s] (not used)
    param2: float  # acceptance radius [m]; NaN or 0 = WP_RADIUS
    param3: float  # pass radius (not used)
    param4: float  # yaw (not used)
    x: int  # latitude [deg × 1e7] (global frames) or north [m × 1e4] (local)
    y: int  # longitude [deg × 1e7] or east [m × 1e4]
    z: float  # altitude [m] (not controlled)

    def to_message(
        self,
        target_system: int,
        target_component: int,
        mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION,
    ) -> MavMessage:
        return mavlink.MAVLink_mission_item_int_message(
            target_system,
            target_component,
            self.seq,
            self.frame,
            self.command,
            self.current,
            self.autocontinue,
            self.param1,
            self.param2,
            self.param3,
            self.param4,
            self.x,
            self.y,
            self.z,
            mission_type,
        )


@dataclass(frozen=True)
class ItemError:
    """Why an item or mission is refused: a MAV_MISSION_RESULT and a sentence for the user."""

    result: int  # MAV_MISSION_RESULT
    reason: str


def item_from_message(msg: MavMessage) -> MissionItem | ItemError:
    """A MISSION_ITEM_INT as is, or a float MISSION_ITEM converted to the _INT encoding."""
    frame = int(msg.frame)
    if msg.get_type() == "MISSION_ITEM_INT":
        x, y = int(msg.x), int(msg.y)
    else:
        scale = LOCAL_SCALE if frame in LOCAL_FRAMES else E7
        limit_x, limit_y = (MAX_RANGE_M, MAX_RANGE_M) if scale == LOCAL_SCALE else (90.0, 180.0)
        fx, fy = float(msg.x), float(msg.y)
        if not (math.isfinite(fx) and abs(fx) <= limit_x):
            return ItemError(mavlink.MAV_MISSION_INVALID_PARAM5_X, f"item {msg.seq}: x = {fx}")
        if not (math.isfinite(fy) and abs(fy) <= limit_y):
            return ItemError(mavlink.MAV_MISSION_INVALID_PARAM6_Y, f"item {msg.seq}: y = {fy}")
        x, y = round(fx * scale), round(fy * scale)
    return MissionItem(
        seq=int(msg.seq),
        frame=frame,
        command=int(msg.command),
        current=int(msg.current),
        autocontinue=int(msg.autocontinue),
        param1=float(msg.param1),
        param2=float(msg.param2),
        param3=float(msg.param3),
        param4=float(msg.param4),
        x=x,
        y=y,
        z=float(msg.z),
    )


def check_item(item: MissionItem) -> ItemError | None:
    """The checks that need no home position (done as each item arrives)."""
    seq = item.seq
    if item.command != CMD_NAV_WAYPOINT:
        return ItemError(
            mavlink.MAV_MISSION_UNSUPPORTED,
            f"item {seq}: command {_cmd_name(item.command)} not supported (waypoints only)",
        )
    if item.frame not in GLOBAL_FRAMES | LOCAL_FRAMES:
        return ItemError(
            mavlink.MAV_MISSION_UNSUPPORTED_FRAME, f"item {seq}: frame {item.frame} not supported"
        )
    radius = item.param2
    if not (math.isnan(radius) or (math.isfinite(radius) and radius >= 0.0)):
        return ItemError(
            mavlink.MAV_MISSION_INVALID_PARAM2,
            f"item {seq}: acceptance radius {radius} must be ≥ 0 (or NaN for the default)",
        )
    if math.isinf(item.z):
        return ItemError(mavlink.MAV_MISSION_INVALID_PARAM7, f"item {seq}: altitude {item.z}")
    if item.frame in GLOBAL_FRAMES:
        if not abs(item.x) <= 90 * E7:  # INT32_MAX ("use current position") lands here too
            return ItemError(
                mavlink.MAV_MISSION_INVALID_PARAM5_X,
                f"item {seq}: latitude {item.x / E7:g} deg outside -90..90",
            )
        if not abs(item.y) <= 180 * E7:
            return ItemError(
                mavlink.MAV_MISSION_INVALID_PARAM6_Y,
                f"item {seq}: longitude {item.y / E7:g} deg outside -180..180",
            )
    return None


def item_ned(item: MissionItem, home: Home) -> tuple[float, float] | ItemError:
    """The item's (north, east) [m] about home, or why it is out of reach."""
    if item.frame in LOCAL_FRAMES:
        north, east = item.x / LOCAL_SCALE, item.y / LOCAL_SCALE
    else:
        north, east = global_to_ned(home, from_e7(item.x), from_e7(item.y))
    if not abs(north) <= MAX_RANGE_M:
        return ItemError(
            mavlink.MAV_MISSION_INVALID_PARAM5_X,
            f"item {item.seq}: {north:.0f} m north of home (limit {MAX_RANGE_M:.0f} m)",
        )
    if not abs(east) <= MAX_RANGE_M:
        return ItemError(
            mavlink.MAV_MISSION_INVALID_PARAM6_Y,
            f"item {item.seq}: {east:.0f} m east of home (limit {MAX_RANGE_M:.0f} m)",
        )
    return north, east


@dataclass(frozen=True)
class MissionPlan:
    """An accepted mission: the items as uploaded and the path guidance follows."""

    items: tuple[MissionItem, ...]
    path: WaypointPath
    waypoint_seq: tuple[int, ...]  # mission seq of each path waypoint (the last of a merge)

    @property
    def count(self) -> int:
        return len(self.items)

    def seq_of_waypoint(self, waypoint: int) -> int:
        """Mission seq of path waypoint ``waypoint`` (clamped to the path)."""
        return self.waypoint_seq[min(max(waypoint, 0), len(self.waypoint_seq) - 1)]

    def waypoint_of_seq(self, seq: int) -> int | None:
        """Path waypoint that mission item ``seq`` belongs to, None when out of range."""
        if not 0 <= seq < self.count:
            return None
        return next(i for i, s in enumerate(self.waypoint_seq) if s >= seq)


RELATIVE_ALT_FRAMES = frozenset({FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT})


def item_depth(item: MissionItem, fence: DepthFence | None) -> float | ItemError:
    """The item's depth [m] (+ down, 0 = surface; module docstring), or why it is refused."""
    if item.frame not in RELATIVE_ALT_FRAMES or not item.z < 0.0:
        return 0.0
    depth = -item.z
    if fence is not None and (reason := fence.refusal(depth)):
        return ItemError(mavlink.MAV_MISSION_INVALID_PARAM7, f"item {item.seq}: {reason}")
    return depth


def build_plan(
    items: tuple[MissionItem, ...], home: Home, depth_fence: DepthFence | None = None
) -> MissionPlan | ItemError:
    """Validate a complete mission and derive its path; nothing is kept on failure. With
    ``depth_fence`` its depths are checked against it."""
    points: list[tuple[float, float]] = []
    depths: list[float] = []
    acceptance: list[float] = []
    waypoint_seq: list[int] = []
    for expected, item in enumerate(items):
        if item.seq != expected:
            return ItemError(mavlink.MAV_MISSION_INVALID_SEQUENCE, f"item {item.seq} out of order")
        if error := check_item(item):
            return error
        ned = item_ned(item, home)
        if isinstance(ned, ItemError):
            return ned
        depth = item_depth(item, depth_fence)
        if isinstance(depth, ItemError):
            return depth
        radius = item.param2 if item.param2 > 0.0 else math.nan
        if points and math.dist(points[-1], ned) < WaypointPath.MIN_SEGMENT_M:
            waypoint_seq[-1] = item.seq  # the same place twice: one waypoint
            acceptance[-1] = radius
            depths[-1] = depth
            continue
        points.append(ned)
        depths.append(depth)
        acceptance.append(radius)
        waypoint_seq.append(item.seq)
    if len(points) < 2:
        return ItemError(
            mavlink.MAV_MISSION_INVALID,
            f"a mission needs at least two distinct waypoints, got {len(points)}",
        )
    path = WaypointPath(np.array(points), np.array(acceptance), np.array(depths))
    return MissionPlan(items, path, tuple(waypoint_seq))


# -- persistence ---------------------------------------------------------------------------
class MissionFileError(Exception):
    """A mission file could not be read; nothing was changed."""


def _nan_to_none(value: float) -> float | None:
    return None if math.isnan(value) else value


def mission_to_json(items: tuple[MissionItem, ...]) -> bytes:
    rows = []
    for item in items:
        row: dict[str, Any] = asdict(item)
        for key in ("param1", "param2", "param3", "param4", "z"):
            row[key] = _nan_to_none(row[key])
        rows.append(row)
    body = {"format": FILE_FORMAT, "version": FILE_VERSION, "items": rows}
    return (json.dumps(body, indent=1, allow_nan=False) + "\n").encode()


def mission_from_json(data: bytes) -> tuple[MissionItem, ...]:
    """Items saved by ``mission_to_json``; raises MissionFileError on anything else."""
    try:
        body = json.loads(data)
        if not (
            isinstance(body, dict)
            and body.get("format") == FILE_FORMAT
            and isinstance(body.get("items"), list)
        ):
            raise MissionFileError("not a robodolphin mission file")
        items = tuple(_item_from_row(row) for row in body["items"])
    except MissionFileError:
        raise
    except (ValueError, TypeError, KeyError) as exc:  # JSONDecodeError is a ValueError
        raise MissionFileError(f"damaged mission file: {exc}") from exc
    return items


def _item_from_row(row: dict[str, Any]) -> MissionItem:
    def whole(key: str) -> int:
        value = row[key]
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"{key}: {value!r} is not an integer")
        return value

    def real(key: str) -> float:
        value = row[key]
        return math.nan if value is None else float(value)

    return MissionItem(
        seq=whole("seq"),
        frame=whole("frame"),
        command=whole("command"),
        current=whole("current"),
        autocontinue=whole("autocontinue"),
        param1=real("param1"),
        param2=real("param2"),
        param3=real("param3"),
        param4=real("param4"),
        x=whole("x"),
        y=whole("y"),
        z=real("z"),
    )


def save_mission(path: Path, items: tuple[MissionItem, ...]) -> None:
    """Replace the mission file atomically (persist.write_atomic)."""
    write_atomic(path, mission_to_json(items))


def load_mission(path: Path) -> tuple[MissionItem, ...]:
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise MissionFileError(f"cannot read {path}: {exc}") from exc
    return mission_from_json(data)


def _cmd_name(command: int) -> str:
    entry = mavlink.enums["MAV_CMD"].get(command)
    name = entry.name.removeprefix("MAV_CMD_") if entry is not None else "unknown"
    return f"{command} ({name})"
