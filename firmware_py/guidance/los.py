"""Line-of-sight (LOS) and adaptive LOS (ALOS) path-following guidance, eq. (7)–(12).

Pure mathematics: no MAVLink, clocks or parameter store. The control tick feeds it the
position estimate and the tick's time step; it keeps its own small state (active segment,
sideslip estimate) in a frozen ``GuidanceState`` that ``los_step`` returns anew.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import IntEnum

import numpy as np

from firmware_py.angles import wrap_pi
from firmware_py.guidance.lookahead import AdaptiveLookahead, adaptive_lookahead
from firmware_py.guidance.path import WaypointPath

ALONG_TRACK_MAX_FRACTION = 0.9  # along-track switching: R is capped at this × segment length
# Width of the smooth projection's boundary layer: it starts to act at |β̂| = β_max/√(1 + ε)
# (0.91 β_max) and stops the estimate at β_max (Lavretsky & Gibson 2011); chosen.
PROJECTION_EPS = 0.2


class Switching(IntEnum):
    """How guidance decides a waypoint is reached (parameter ``WP_SWITCH``)."""

    ALONG_TRACK = 0  # the along-track distance comes within R of the segment's end
    CIRCLE = 1  # the vehicle comes within R of the waypoint (circle of acceptance)


@dataclass(frozen=True)
class GuidanceConfig:
    """Guidance tuning, SI units.

    lookahead_m : Δ > 0 [m]; the paper uses 1.5–2.0 L (1.14–1.52 m).
    adaptive : False for LOS (eq. 8), True for ALOS (eq. 11–12).
    gamma : γ > 0, ALOS adaptation gain [rad/(m·s)]; 0.01–0.1 for this robot (FIELD-NOTES).
    beta_max_rad : |β̂| is kept within this bound [rad] by a smooth projection of eq. (12)
        (``projected_rate``, as Fossen & Aguiar 2024 bound their ALOS estimate), so that
        the estimate cannot wind up while the vehicle cannot yet follow (turning onto the
        path, a bend it cannot make).
    switching, switch_radius_m : waypoint switching rule and its default radius R [m].
    adaptive_lookahead : None keeps Δ = ``lookahead_m`` (the paper); Lekkas & Fossen's law
        makes Δ a function of the cross-track error (``firmware_py.guidance.lookahead``).
    """

    lookahead_m: float
    adaptive: bool = False
    gamma: float = 0.0
    beta_max_rad: float = math.radians(30.0)
    switching: Switching = Switching.ALONG_TRACK
    switch_radius_m: float = 0.25
    adaptive_lookahead: AdaptiveLookahead | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lookahead_m) and self.lookahead_m > 0.0):
            raise ValueError(f"look-ahead must be positive and finite, got {self.lookahead_m}")
        if not (math.isfinite(self.gamma) and self.gamma >= 0.0):
            raise ValueError(f"gamma must be ≥ 0 and finite, got {self.gamma}")
        if not (math.isfinite(self.switch_radius_m) and self.switch_radius_m >= 0.0):
            raise ValueError(f"switch radius must be ≥ 0, got {self.switch_radius_m}")


@dataclass(frozen=True)
class GuidanceState:
    segment: int = 0  # active segment k: from waypoint k to waypoint k+1
    beta_hat_rad: float = 0.0  # ALOS sideslip estimate β̂ [rad], eq. (12)
    finished: bool = False  # the last waypoint has been reached


@dataclass(frozen=True)
class GuidanceOutput:
    course_rad: float  # desired course χ_d [rad], wrapped to (−π, π]
    cross_track_m: float  # y_e^p [m], positive when the vehicle is to starboard of the path
    along_track_m: float  # distance along the active segment from its start [m]
    segment: int  # active segment after this update
    path_course_rad: float  # π_p of the active segment [rad], eq. (7)
    beta_hat_rad: float  # β̂ [rad] (0 for plain LOS)
    reached: tuple[int, ...]  # waypoints reached during this update, in order
    finished: bool  # the last waypoint has been reached
    lookahead_m: float = math.nan  # the look-ahead Δ this update steered by [m]


def path_tangential_angle(x_k: float, y_k: float, x_k1: float, y_k1: float) -> float:
    """Eq. (7): π_p = atan2(y_{k+1} − y_k, x_{k+1} − x_k) [rad]."""
    return math.atan2(y_k1 - y_k, x_k1 - x_k)


def track_errors(
    x_m: float, y_m: float, x_k: float, y_k: float, pi_p: float
) -> tuple[float, float]:
    """Along-track and cross-track errors [m] of (x, y) for a segment starting at
    (x_k, y_k) with course π_p, in closed form (the same quantity as eq. 9–10)::

        x_e =  (x − x_k) cos π_p + (y − y_k) sin π_p
        y_e = −(x − x_k) sin π_p + (y − y_k) cos π_p
    """
    c, s = math.cos(pi_p), math.sin(pi_p)
    dx, dy = x_m - x_k, y_m - y_k
    return dx * c + dy * s, -dx * s + dy * c


def cross_track_error_3x3(
    x_m: float, y_m: float, x_k1: float, y_k1: float, pi_p: float
) -> tuple[float, float, float]:
    """Eq. (9)–(10) as the paper writes them: solve A·[x_p, y_p, y_e]ᵀ = b.

    (x_p, y_p) is the vehicle's projection on the path line through waypoint k+1 and y_e
    the cross-track error. A is singular when cos π_p = 0 (a path due east or west), which
    is why the controller uses the closed form of ``track_errors``; a test shows the two agree.
    """
    c, s, t = math.cos(pi_p), math.sin(pi_p), math.tan(pi_p)
    a = np.array([[c, s, 0.0], [-s, c, 1.0], [t, -1.0, 0.0]])
    b = np.array([c * x_m + s * y_m, -s * x_m + c * y_m, t * x_k1 - y_k1])
    x_p, y_p, y_e = np.linalg.solve(a, b)
    return float(x_p), float(y_p), float(y_e)


def los_course(pi_p: float, cross_track_m: float, lookahead_m: float, beta_hat: float) -> float:
    """Eq. (8) (β̂ = 0) and eq. (11): χ_d = π_p − β̂ − atan(y_e/Δ) [rad], wrapped."""
    return wrap_pi(pi_p - beta_hat - math.atan(cross_track_m / lookahead_m))


def beta_hat_rate(cross_track_m: float, lookahead_m: float, gamma: float) -> float:
    """Eq. (12): dβ̂/dt = γ·Δ/√(Δ² + y_e²)·y_e [rad/s]."""
    return gamma * lookahead_m / math.hypot(lookahead_m, cross_track_m) * cross_track_m


def projected_rate(beta_hat: float, rate: float, beta_max: float) -> float:
    """Smooth projection of an adaptation rate that keeps |β̂| ≤ β_max [rad/s].

    Fossen (2023) and Fossen & Aguiar (2024) write ALOS as dβ̂/dt = γ Δ/√(Δ²+y_e²)·Proj(β̂, y_e);
    here the projection is the smooth (Lipschitz) one of Lavretsky & Gibson (2011):

        f(β̂) = ((1 + ε) β̂² − β_max²) / (ε β_max²)
        Proj = rate · (1 − f)   if f > 0 and β̂ · rate > 0,   else rate

    f reaches 1 at |β̂| = β_max, where an outward rate is stopped; an inward one always acts.
    Unlike a hard clamp it neither jumps nor sticks at the bound. β_max = 0 holds β̂ at 0.
    """
    if beta_max <= 0.0:
        return 0.0
    if beta_hat * rate > 0.0 and abs(beta_hat) >= beta_max:
        return 0.0  # exactly: f = 1 here, but rounding must not let the estimate creep on
    f = ((1.0 + PROJECTION_EPS) * beta_hat * beta_hat - beta_max * beta_max) / (
        PROJECTION_EPS * beta_max * beta_max
    )
    if f > 0.0 and beta_hat * rate > 0.0:
        return rate * max(0.0, 1.0 - f)
    return rate


def _switch_radius(path: WaypointPath, waypoint: int, cfg: GuidanceConfig) -> float:
    radius = float(path.acceptance_m[waypoint])
    return radius if math.isfinite(radius) and radius > 0.0 else cfg.switch_radius_m


def _reached_end(
    path: WaypointPath, segment: int, x_m: float, y_m: float, cfg: GuidanceConfig
) -> bool:
    radius = _switch_radius(path, segment + 1, cfg)
    if cfg.switching is Switching.CIRCLE:
        x_k1, y_k1 = path.points[segment + 1]
        return math.hypot(x_m - x_k1, y_m - y_k1) <= radius
    x_k, y_k = path.points[segment]
    along, _ = track_errors(x_m, y_m, x_k, y_k, float(path.course_rad[segment]))
    length = float(path.length_m[segment])
    # A radius as long as the segment would switch the moment the segment begins and run
    # through every short segment in one update; keep at least a tenth of each segment.
    return along >= length - min(radius, ALONG_TRACK_MAX_FRACTION * length)


def los_step(
    path: WaypointPath,
    state: GuidanceState,
    x_m: float,
    y_m: float,
    dt_s: float,
    cfg: GuidanceConfig,
    lookahead_scale: float = 1.0,
) -> tuple[GuidanceState, GuidanceOutput]:
    """One guidance update at the control tick.

    Switches waypoints (several in one update if the vehicle passed them), computes the
    errors on the active segment, the desired course by LOS or ALOS, and integrates β̂ by
    one forward-Euler step of the projected eq. (12) over ``dt_s`` [s] (dt = 0 leaves β̂
    unchanged). Δ is ``cfg``'s (fixed, or adaptive on this update's y_e) times
    ``lookahead_scale`` (a learned policy's or an agent's residual; 1 leaves it as it is).
    After the last waypoint the state is ``finished`` and the output keeps steering along
    the last segment's line (the mode decides what to do then).
    """
    if not (math.isfinite(x_m) and math.isfinite(y_m)):
        raise ValueError(f"guidance needs a finite position, got ({x_m}, {y_m})")
    if not (math.isfinite(dt_s) and dt_s >= 0.0):
        raise ValueError(f"dt must be ≥ 0 and finite, got {dt_s}")
    segment, finished = state.segment, state.finished
    reached: list[int] = []
    while not finished and _reached_end(path, segment, x_m, y_m, cfg):
        reached.append(segment + 1)
        if segment + 1 == path.n_segments:
            finished = True
        else:
            segment += 1

    x_k, y_k = path.points[segment]
    pi_p = float(path.course_rad[segment])
    along, cross = track_errors(x_m, y_m, float(x_k), float(y_k), pi_p)
    beta_hat = state.beta_hat_rad if cfg.adaptive else 0.0
    lookahead = cfg.lookahead_m
    if cfg.adaptive_lookahead is not None:
        lookahead = adaptive_lookahead(cross, cfg.adaptive_lookahead)
    if lookahead_scale != 1.0:
        lookahead *= lookahead_scale
    course = los_course(pi_p, cross, lookahead, beta_hat)
    if cfg.adaptive and not finished:
        rate = beta_hat_rate(cross, lookahead, cfg.gamma)
        beta_hat += dt_s * projected_rate(beta_hat, rate, cfg.beta_max_rad)
    new_state = replace(state, segment=segment, beta_hat_rad=beta_hat, finished=finished)
    output = GuidanceOutput(
        course_rad=course,
        cross_track_m=cross,
        along_track_m=along,
        segment=segment,
        path_course_rad=pi_p,
        beta_hat_rad=beta_hat,
        reached=tuple(reached),
        finished=finished,
        lookahead_m=lookahead,
    )
    return new_state, output


class LosGuidance:
    """LOS / ALOS guidance on one path, holding its ``GuidanceState`` between updates.

    >>> path = WaypointPath(sine_path(0.5, 3, 10.0, 31))
    >>> g = LosGuidance(path, lookahead_m=1.75 * BODY_LENGTH_M)  # firmware_py.body
    >>> out = g.update(0.0, 0.1, dt=0.02)   # desired course, cross-track error, segment
    """

    def __init__(
        self,
        path: WaypointPath,
        lookahead_m: float,
        adaptive: bool = False,
        gamma: float = 0.0,
        *,
        beta_max_rad: float = math.radians(30.0),
        switching: Switching = Switching.ALONG_TRACK,
        switch_radius_m: float = 0.25,
    ) -> None:
        self.path = path
        self.config = GuidanceConfig(
            lookahead_m=lookahead_m,
            adaptive=adaptive,
            gamma=gamma,
            beta_max_rad=beta_max_rad,
            switching=switching,
            switch_radius_m=switch_radius_m,
        )
        self.state = GuidanceState()

    def update(self, x_m: float, y_m: float, dt: float) -> GuidanceOutput:
        self.state, output = los_step(self.path, self.state, x_m, y_m, dt, self.config)
        return output
