"""Waypoint paths: the paper's sinusoidal generator (eq. 16) and the path type guidance uses.

``sine_path`` and the paper's path constants are the one definition of eq. 16: the ground
station generates its missions with them (``groundstation.mission.sine_mission``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

# the paper's path (Sect. "Sinusoidal Path Generation Equations")
PAPER_AMPLITUDE_M = 0.5  # A [m]
PAPER_PERIODS = 3  # N [-]
PAPER_LENGTH_M = 10.0  # L [m]
DEFAULT_POINTS = 31  # the paper gives no n; 31 puts ten waypoints in each period
PAPER_BODY_LENGTH_M = 0.758  # the robot the paper drew its path for (Table I)


def paper_path_for(body_length_m: float) -> tuple[float, float]:
    """The paper's path for a body of this length: its amplitude and length [m] in the
    paper's body lengths (A = 0.66 L, 13.2 L long, N = 3 periods), so that every vehicle
    meets the same bends in its own lengths, as the look-ahead is given in them; the paper's
    own 0.5 m and 10 m for its 0.758 m dolphin."""
    if abs(body_length_m - PAPER_BODY_LENGTH_M) <= 1e-6:  # (VEH_LENGTH crosses as float32)
        return PAPER_AMPLITUDE_M, PAPER_LENGTH_M
    scale = body_length_m / PAPER_BODY_LENGTH_M
    return PAPER_AMPLITUDE_M * scale, PAPER_LENGTH_M * scale


def sine_path(
    amplitude_m: float,
    periods: float,
    length_m: float,
    n_points: int,
    x0_m: float = 0.0,
    y0_m: float = 0.0,
    heading_rad: float = 0.0,
) -> FloatArray:
    """Sinusoidal waypoint path of the paper, eq. (16), with its lost index restored.

    Waypoint i (i = 0 … n−1) lies at along-path distance s_i = i·L/(n−1) and
    cross-path offset A·sin(2πN·s_i/L), rotated by the base heading θ and moved to the origin::

        x_i = s_i cos θ − A sin(2πN s_i/L) sin θ + x0
        y_i = s_i sin θ + A sin(2πN s_i/L) cos θ + y0

    Parameters
    ----------
    amplitude_m : A, cross-path amplitude [m]; the paper uses 0.5 m.
    periods : N, number of sine periods over the path [-]; the paper uses 3.
    length_m : L, along-path length [m], > 0; the paper uses 10 m.
    n_points : n, number of waypoints, ≥ 2 (the paper gives no value).
    x0_m, y0_m : origin, NED [m]; usually the vehicle's position when the path is made.
    heading_rad : θ, base heading [rad], from north, clockwise positive.

    Returns
    -------
    Array of shape (n_points, 2): NED (x, y) of each waypoint [m]; row 0 is the origin.
    """
    if n_points < 2:
        raise ValueError(f"n_points must be at least 2, got {n_points}")
    values = (amplitude_m, periods, length_m, x0_m, y0_m, heading_rad)
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"sine_path arguments must be finite, got {values}")
    if length_m <= 0.0:
        raise ValueError(f"length_m must be positive, got {length_m}")
    s = np.arange(n_points, dtype=np.float64) * (length_m / (n_points - 1))
    across = amplitude_m * np.sin(2.0 * math.pi * periods * s / length_m)
    cos_t, sin_t = math.cos(heading_rad), math.sin(heading_rad)
    points = np.empty((n_points, 2), dtype=np.float64)
    points[:, 0] = s * cos_t - across * sin_t + x0_m
    points[:, 1] = s * sin_t + across * cos_t + y0_m
    return points


@dataclass(frozen=True)
class WaypointPath:
    """An ordered polyline of NED waypoints that guidance follows.

    ``points`` has shape (n, 2) [m], n ≥ 2, no two consecutive points closer than
    ``MIN_SEGMENT_M``. ``acceptance_m`` optionally gives each waypoint its own switching
    radius [m] (a mission item's param2); NaN or ≤ 0 means "use the guidance default".
    The arrays are copied and made read-only, so a path cannot change under guidance.
    """

    points: FloatArray
    acceptance_m: FloatArray = field(default_factory=lambda: np.empty(0))
    # each waypoint's depth [m] (+ down; 0 = the surface): a 3-D mission; empty: at the surface
    depth_m: FloatArray = field(default_factory=lambda: np.empty(0))
    course_rad: FloatArray = field(init=False)  # eq. (7): π_p of each segment [rad]
    length_m: FloatArray = field(init=False)  # length of each segment [m]

    MIN_SEGMENT_M = 1e-3

    def __post_init__(self) -> None:
        points = np.array(self.points, dtype=np.float64, copy=True)
        if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] < 2:
            raise ValueError(f"a path needs an (n ≥ 2, 2) array of points, got {points.shape}")
        if not np.all(np.isfinite(points)):
            raise ValueError("path points must be finite")
        deltas = np.diff(points, axis=0)
        lengths = np.hypot(deltas[:, 0], deltas[:, 1])
        if np.any(lengths < self.MIN_SEGMENT_M):
            bad = int(np.argmin(lengths))
            raise ValueError(
                f"waypoints {bad} and {bad + 1} are closer than {self.MIN_SEGMENT_M} m"
            )
        acceptance = np.array(self.acceptance_m, dtype=np.float64, copy=True)
        if acceptance.size == 0:
            acceptance = np.full(points.shape[0], np.nan)
        if acceptance.shape != (points.shape[0],):
            raise ValueError("acceptance_m needs one radius per waypoint")
        depth = np.array(self.depth_m, dtype=np.float64, copy=True)
        if depth.size == 0:
            depth = np.zeros(points.shape[0])
        if depth.shape != (points.shape[0],) or not np.all(np.isfinite(depth) & (depth >= 0.0)):
            raise ValueError("depth_m needs one finite depth ≥ 0 per waypoint")
        courses = np.arctan2(deltas[:, 1], deltas[:, 0])
        for array in (points, acceptance, courses, lengths, depth):
            array.setflags(write=False)
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "acceptance_m", acceptance)
        object.__setattr__(self, "depth_m", depth)
        object.__setattr__(self, "course_rad", courses)
        object.__setattr__(self, "length_m", lengths)

    @property
    def has_depth(self) -> bool:
        """A 3-D mission: some waypoint is below the surface."""
        return bool(np.any(self.depth_m > 0.0))

    @property
    def n_waypoints(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_segments(self) -> int:
        return int(self.points.shape[0]) - 1


def course_ahead(path: WaypointPath, segment: int, along_m: float, distance_m: float) -> float:
    """The path's course π_p [rad] at ``distance_m`` [m] further along it than the point
    ``along_m`` [m] into ``segment``; past the last waypoint, the last segment's course.

    What the vehicle will have to be steering by then: the difference from the present
    segment's course is the bend ahead.
    """
    if not (math.isfinite(along_m) and math.isfinite(distance_m) and distance_m >= 0.0):
        raise ValueError(
            f"need a finite along-track position and distance ≥ 0, got {along_m}, {distance_m}"
        )
    k = min(max(segment, 0), path.n_segments - 1)
    remaining = distance_m + max(along_m, 0.0)
    while k < path.n_segments - 1 and remaining > float(path.length_m[k]):
        remaining -= float(path.length_m[k])
        k += 1
    return float(path.course_rad[k])
