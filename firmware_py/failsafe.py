"""Failsafe configuration and the pool-fence check, as plain data and functions.

The controller owns the failsafe state and acts on it (``controller.py``); the vehicle
watches the sensor stream and the ground station on its wall clock (``app/vehicle.py``).
Nothing here reads a clock or does I/O.

The fence is the pool's walls as a box in the local NED frame. This body cannot brake: with
the gait stopped it glides on for metres (from 0.16 m/s it still covers 3 m in 28 s), so
the only way to stop short of a wall is to turn away from it in time. The check therefore
asks, for each edge the vehicle heads or moves toward, whether there is room to turn
parallel to it:

    θ   angle between the heading and the edge (0 parallel, 90° head-on); in AUTO the
        smaller of that and the commanded course's angle (guidance already turning away
        from an edge is leaving it by itself — the paper's path passes 0.2 m from a wall)
    d   distance of the position estimate to the edge, less the nose ahead of it
        (nose_m · sin θ) and the way covered in predict_s (speed · sin θ, or the velocity
        component toward the edge if larger)
    breach  ⇔  d < margin_m + turn_radius_m · (1 − cos θ)

The position estimate is the GPS antenna's, on the head (docs/interface.md), so the nose
is ``nose_m`` (VEH_ANT_NOSE) ahead of it; a turn of radius R from θ to parallel moves the
body R (1 − cos θ) further toward the edge. Edges the vehicle neither heads nor moves toward are
ignored, so that a vehicle stopped near a wall, or swimming away from it, is not held there.

What a breach does depends on where the mission goes. A mission laid out from the vehicle's
estimated pose can pass within 0.2 m of a side wall (a compass 2° off turns the paper's 10 m
path 0.35 m at its far end), and a body following it overshoots its crests by about a tenth
of a metre and its tail swings wider still: the breach is then the vehicle about to touch a
wall that the mission itself stays clear of. If the path ahead — to the end of the active
segment, and at least the look-ahead Δ on — lies inside the fence (``path_inside``; the
fence is convex, so a segment is inside when both its ends are), the fence *steers clear*
instead of stopping: guidance's course is replaced by one that leaves the edge at
ESCAPE_RAD or more (``clear_course``), the mission goes on (waypoints are still reached by
their along-track switching), and guidance has the course back once its own course has a
margin of room again. ArduPilot's avoidance for rovers and boats, which slides along a
fence rather than stop at it, is the model. A mission that leads out of the fence — a
waypoint beyond a wall, the vehicle driven at it — is stopped as before.

After a breach that stops the mission, HOLD circles at full yaw offset, turning away from
the edge: gliding would not stop it, circling keeps it where it is. Circling, the body is
bent to its tightest turn and its tail sweeps about half a body length beside the head, so
a circle begun near a wall touches it within a lap: HOLD first swims away from every edge
nearer than ``circle_clear_m`` (one body length, VEH_LENGTH), on a course 30° off parallel
so that the tail does not swing into the wall, and circles only once it is that far inside
(``circle_heading_error``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from firmware_py.body import BODY_LENGTH_M
from firmware_py.guidance.path import WaypointPath

MOVING_MPS = 0.01  # below this speed toward an edge the vehicle is not approaching it [m/s]
# HOLD leaves a wall this far off parallel to it: the tail, 0.64 m aft of the position
# estimate, lies L_aft · sin(angle) nearer the wall than the head; heading straight away
# (90°) would swing it 0.64 m toward the wall, 30° only 0.32 m (tests/integration/test_fence)
ESCAPE_RAD = math.radians(15.0)


class GcsAction(IntEnum):
    """FS_GCS_ACT: what losing the ground station does (ArduSub's FS_GCS_ENABLE is the
    model: warn only, hold position, surface/disarm)."""

    CONTINUE = 0  # STATUSTEXT only; the mission goes on (an AUV without a link is normal)
    HOLD = 1  # stop swimming, stay armed; the operator resumes once the GCS is back
    FAILSAFE = 2  # servos neutral until the operator recovers


@dataclass(frozen=True)
class FailsafeConfig:
    sensor_timeout_s: float = 2.0  # wall time without a sensor frame = stream lost
    sensor_resume: bool = False  # resume the interrupted mission when frames come back
    gcs_timeout_s: float = 5.0  # wall time without a GCS heartbeat (after the first)
    gcs_action: GcsAction = GcsAction.CONTINUE

    def __post_init__(self) -> None:
        if not (self.sensor_timeout_s > 0.0 and self.gcs_timeout_s > 0.0):
            raise ValueError("failsafe timeouts must be positive")


@dataclass(frozen=True)
class FenceConfig:
    enabled: bool = True
    x_min_m: float = 0.0  # south edge, north coordinate [m]
    x_max_m: float = 15.0  # north edge [m]
    y_min_m: float = 0.0  # west edge, east coordinate [m]
    y_max_m: float = 2.0  # east edge [m]
    margin_m: float = 0.05  # room kept beyond the turn [m]
    predict_s: float = 1.0  # look-ahead time at the estimated speed [s]
    turn_radius_m: float = 0.38  # radius the vehicle turns away on [m] (FENCE_TURN_R)
    nose_m: float = 0.12  # nose ahead of the position estimate [m] (VEH_ANT_NOSE)
    circle_clear_m: float = BODY_LENGTH_M  # HOLD circles this far inside each edge [m] (VEH_LENGTH)

    def __post_init__(self) -> None:
        if not self.enabled:
            return
        room_x = self.x_max_m - self.x_min_m - 2.0 * self.margin_m
        room_y = self.y_max_m - self.y_min_m - 2.0 * self.margin_m
        if not (room_x > 0.0 and room_y > 0.0):
            raise ValueError(
                "fence: the margins leave no room inside (need FENCE_X_MIN + 2·FENCE_MARGIN "
                "< FENCE_X_MAX and FENCE_Y_MIN + 2·FENCE_MARGIN < FENCE_Y_MAX)"
            )


def fence_centre(cfg: FenceConfig) -> tuple[float, float]:
    """The middle of the fence box, NED [m]."""
    return 0.5 * (cfg.x_min_m + cfg.x_max_m), 0.5 * (cfg.y_min_m + cfg.y_max_m)


class Edge(IntEnum):
    """A fence edge, by the NED angle of its outward normal."""

    NORTH = 0
    EAST = 90
    SOUTH = 180
    WEST = -90

    @property
    def normal_rad(self) -> float:
        return math.radians(self.value)


@dataclass(frozen=True)
class FenceRoom:
    edge: Edge  # the edge with the least room
    distance_m: float  # d of the module docstring: nose and look-ahead to the edge [m]
    room_m: float  # d − margin − turn: negative is a breach [m]

    def describe(self) -> str:
        return f"{self.edge.name.lower()} edge {max(self.distance_m, 0.0):.2f} m ahead"


def fence_room(
    x_m: float,
    y_m: float,
    psi_rad: float,
    vn_mps: float,
    ve_mps: float,
    cfg: FenceConfig,
    course_rad: float = math.nan,
) -> FenceRoom | None:
    """The edge with the least room to turn away from, and that room (see the module
    docstring); None when the vehicle heads and moves toward no edge.

    x_m, y_m : position estimate, NED [m]; psi_rad : heading [rad];
    vn_mps, ve_mps : velocity estimate, NED [m/s], NaN when the estimator has none;
    course_rad : the course guidance is turning to (AUTO), NaN otherwise. An edge the
        commanded course turns away from is one the vehicle is leaving by itself."""
    if not (cfg.enabled and math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(psi_rad)):
        return None
    if not (math.isfinite(vn_mps) and math.isfinite(ve_mps)):
        vn_mps = ve_mps = 0.0  # no velocity: the nose alone, heading as the direction
    speed = math.hypot(vn_mps, ve_mps)
    heading = (math.cos(psi_rad), math.sin(psi_rad))
    course = (math.cos(course_rad), math.sin(course_rad)) if math.isfinite(course_rad) else None
    # (edge, distance of the position inside it, outward normal as (north, east))
    edges = (
        (Edge.NORTH, cfg.x_max_m - x_m, (1.0, 0.0)),
        (Edge.SOUTH, x_m - cfg.x_min_m, (-1.0, 0.0)),
        (Edge.EAST, cfg.y_max_m - y_m, (0.0, 1.0)),
        (Edge.WEST, y_m - cfg.y_min_m, (0.0, -1.0)),
    )
    least: FenceRoom | None = None
    for edge, inside, (nn, ne) in edges:
        toward = heading[0] * nn + heading[1] * ne  # sin θ, θ from parallel to the edge
        if course is not None:
            toward = min(toward, course[0] * nn + course[1] * ne)
        moving = vn_mps * nn + ve_mps * ne
        if toward <= 0.0 and moving <= MOVING_MPS:
            continue
        sin_theta = min(max(toward, 0.0), 1.0)
        # the nose ahead, and how far the vehicle gets toward the edge in predict_s
        distance = inside - cfg.nose_m * sin_theta - cfg.predict_s * max(speed * sin_theta, moving)
        turn = cfg.turn_radius_m * (1.0 - math.sqrt(1.0 - sin_theta * sin_theta))
        room = distance - cfg.margin_m - turn
        if least is None or room < least.room_m:
            least = FenceRoom(edge, distance, room)
    return least


def fence_breach(
    x_m: float,
    y_m: float,
    psi_rad: float,
    vn_mps: float,
    ve_mps: float,
    cfg: FenceConfig,
    course_rad: float = math.nan,
) -> FenceRoom | None:
    """The edge the vehicle has no room left to turn away from; None while every edge has
    room (``fence_room`` for the arguments)."""
    least = fence_room(x_m, y_m, psi_rad, vn_mps, ve_mps, cfg, course_rad)
    return least if least is not None and least.room_m < 0.0 else None


def circle_heading_error(
    x_m: float, y_m: float, psi_rad: float, circling: float, cfg: FenceConfig
) -> float:
    """The heading error [rad] HOLD steers on after a breach: a right angle the ``circling``
    way (+1 starboard) once the position is ``circle_clear_m`` inside every edge. Nearer an
    edge it leaves it first, on a course ESCAPE_RAD off parallel to it, the way the turn
    goes: the direction away from the edges too near (their inward normals, each weighted
    by how much too near, so that a corner is left along its diagonal) turned back toward
    parallel by a right angle less ESCAPE_RAD. Limited to a right angle either way."""
    right_angle = circling * 0.5 * math.pi
    if not cfg.enabled:
        return right_angle
    away_n = away_e = 0.0
    for inside, (nn, ne) in (
        (cfg.x_max_m - x_m, (-1.0, 0.0)),
        (x_m - cfg.x_min_m, (1.0, 0.0)),
        (cfg.y_max_m - y_m, (0.0, -1.0)),
        (y_m - cfg.y_min_m, (0.0, 1.0)),
    ):
        too_near = cfg.circle_clear_m - inside
        if too_near > 0.0:
            away_n += too_near * nn
            away_e += too_near * ne
    if math.hypot(away_n, away_e) < 1e-9:
        return right_angle
    course = math.atan2(away_e, away_n) - circling * (0.5 * math.pi - ESCAPE_RAD)
    error = math.remainder(course - psi_rad, 2.0 * math.pi)
    return min(max(error, -0.5 * math.pi), 0.5 * math.pi)


def turn_away_sign(psi_rad: float, edge: Edge) -> float:
    """+1 to turn to starboard (ψ increasing), −1 to port: the way that takes the heading
    away from ``edge``'s normal soonest (either for a head-on approach)."""
    return 1.0 if math.remainder(psi_rad - edge.normal_rad, 2.0 * math.pi) >= 0.0 else -1.0


def inside_fence(x_m: float, y_m: float, cfg: FenceConfig) -> bool:
    """Is (x, y) NED [m] inside the fence box (its edges included)?"""
    return cfg.x_min_m <= x_m <= cfg.x_max_m and cfg.y_min_m <= y_m <= cfg.y_max_m


def path_inside(
    path: WaypointPath, segment: int, along_m: float, distance_m: float, cfg: FenceConfig
) -> bool:
    """Does the mission path ahead lie inside the fence: the active ``segment``'s end and
    every segment that begins within ``distance_m`` [m] of the point ``along_m`` [m] into
    it? (Whole segments: the box is convex, so a segment is inside when both ends are.)"""
    k = min(max(segment, 0), path.n_segments - 1)
    ahead = float(path.length_m[k]) - max(along_m, 0.0)  # from the point to segment k's end
    while True:
        end = path.points[k + 1]
        if not inside_fence(float(end[0]), float(end[1]), cfg):
            return False
        k += 1
        if k >= path.n_segments or ahead >= distance_m:
            return True
        ahead += float(path.length_m[k])


def clear_course(course_rad: float, edge: Edge) -> float:
    """The course [rad] to steer instead of ``course_rad`` while the fence keeps the vehicle
    off ``edge``: ``course_rad`` itself when it already leaves the edge at ESCAPE_RAD or
    more, else the course ESCAPE_RAD off parallel to the edge, away from it, on the side of
    the edge's normal that ``course_rad`` is on (the way the mission goes along the wall)."""
    off = math.remainder(course_rad - edge.normal_rad, 2.0 * math.pi)  # 0: straight at it
    leaving = 0.5 * math.pi + ESCAPE_RAD
    if abs(off) >= leaving:
        return course_rad
    side = 1.0 if off >= 0.0 else -1.0
    return math.remainder(edge.normal_rad + side * leaving, 2.0 * math.pi)
