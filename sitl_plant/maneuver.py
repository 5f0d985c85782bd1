"""Standard maneuvering trials, open loop, in open water.

The marine-engineering way to characterise a vehicle (ITTC / IMO MSC.137(76) definitions):

* straight — steady speed: from rest with the paper's gait until steady, speed over the
  last whole gait periods (distance made good / time).
* turning circle — after the straight approach, the yaw offset ("rudder") is applied at
  t₀ and held. Advance = distance along the approach course from the execute point to
  where the heading has changed 90°; transfer = distance perpendicular to it at 90°;
  tactical diameter = perpendicular distance at 180°; steady turning diameter = the
  diameter of a least-squares circle through the track over the last full 360° of turn.
* zig-zag (ψ_th/δ, default 20°/30°) — offset +δ at t₀; each time the heading change passes
  ±ψ_th the offset flips sign. Overshoot angle = how far the heading goes beyond ψ_th
  after each flip.

The track is that of the body origin (mid-length of the straight body, in the head frame;
the reported position, the GPS antenna, is 0.26 m ahead of it on the head):
where the GPS antenna and compass are). The pool (15 m × 2 m) is far too small for these
trials, so they run in open water (`WorldConfig.open_water()`); the JSON says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from sitl_plant.gait import Gait, gait_pwm_us
from sitl_plant.plant import PlantConfig, step
from sitl_plant.state import wrap_pi
from sitl_plant.world import WorldConfig

MANEUVERS = ("straight", "turning-circle", "zigzag")


@dataclass(frozen=True)
class ManeuverSettings:
    """Trial parameters (gait from the paper, timings chosen for a steady state)."""

    gait: Gait = field(default_factory=Gait)
    yaw_offset_deg: float = 30.0  # "rudder" χ1 = χ3 = χ4 [deg]; paper §III-C (turning)
    approach_s: float = 60.0  # straight approach from rest [s]; chosen: > 6 surge time consts
    speed_window_s: float = 20.0  # speed averaged over the last window [s] (12 gait periods)
    # Turning circle: revolutions are fitted one by one; the turn is steady when two
    # successive diameters agree within steady_tol (the yaw transient here lasts ~150 s).
    steady_tol: float = 0.01  # [-]
    min_turns: int = 2  # at least this many revolutions
    max_turns: int = 40  # at most this many
    max_turn_s: float = 600.0  # give up after this long [s]
    zigzag_threshold_deg: float = 20.0  # heading change that flips the offset [deg]
    zigzag_flips: int = 4  # how many flips (overshoots) to measure
    max_zigzag_s: float = 300.0  # [s]


@dataclass(frozen=True)
class ManeuverResult:
    """What a trial measured. Lengths in m, angles in deg, speed in m/s and L/s."""

    maneuver: str  # straight | turning-circle | zigzag
    world: str  # "open water (no walls)"
    speed_mps: float  # steady straight speed before the maneuver [m/s]
    speed_bl_s: float  # the same in body lengths per second [L/s]
    turning_diameter_m: float | None = None  # steady turning diameter [m]
    tactical_diameter_m: float | None = None  # lateral distance at 180° heading change [m]
    advance_m: float | None = None  # at 90° heading change [m]
    transfer_m: float | None = None  # at 90° heading change [m]
    turn_direction: str | None = None  # "starboard" (ψ increasing) or "port"
    steady_yaw_rate_deg_s: float | None = None  # mean r over the last revolution [deg/s]
    steady_turn_speed_mps: float | None = None  # mean speed along the track, last turn [m/s]
    turn_steady: bool | None = None  # successive revolutions agreed within the tolerance
    diameters_per_turn_m: list[float] | None = None  # circle fit of each revolution [m]
    overshoot_deg: list[float] | None = None  # zig-zag overshoot angles, in order [deg]
    yaw_offset_deg: float | None = None  # the "rudder" used [deg]
    threshold_deg: float | None = None  # zig-zag heading threshold [deg]
    sim_time_s: float = 0.0  # simulated duration of the trial [s]
    gait: dict[str, object] = field(default_factory=dict)  # the gait used


class _Run:
    """Open-loop driver: the plant stepped at its control period with the gait's pulses."""

    def __init__(self, config: PlantConfig) -> None:
        self.config = config
        self.dt = config.control_period_s
        self.state = config.initial_state(x_m=0.0, y_m=0.0, psi_rad=0.0)
        self.heading_rad = 0.0  # unwrapped heading [rad]
        self.k = 0

    def advance(self, gait: Gait) -> None:
        t = self.k * self.dt
        prev = float(self.state.eta[2])
        self.state = step(self.state, gait_pwm_us(gait, t), self.dt, self.config)
        self.heading_rad += wrap_pi(float(self.state.eta[2]) - prev)
        self.k += 1

    @property
    def t_s(self) -> float:
        return self.k * self.dt

    @property
    def xy(self) -> tuple[float, float]:
        return float(self.state.eta[0]), float(self.state.eta[1])


def _approach(run: _Run, s: ManeuverSettings) -> float:
    """Swim straight from rest; return the steady speed over the last window [m/s]."""
    n_total = round(s.approach_s / run.dt)
    n_window = round(s.speed_window_s / run.dt)
    start_xy = run.xy
    for i in range(n_total):
        if i == n_total - n_window:
            start_xy = run.xy
        run.advance(s.gait.with_offset(0.0))
    x0, y0 = start_xy
    x1, y1 = run.xy
    return math.hypot(x1 - x0, y1 - y0) / (n_window * run.dt)


def _fit_circle(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Algebraic (Kåsa) least-squares circle: centre x, centre y, radius [m]."""
    a = np.column_stack((x, y, np.ones_like(x)))
    b = x * x + y * y
    (c0, c1, c2), *_ = np.linalg.lstsq(a, b, rcond=None)
    cx, cy = 0.5 * c0, 0.5 * c1
    return float(cx), float(cy), float(math.sqrt(c2 + cx * cx + cy * cy))


def _base(maneuver: str, s: ManeuverSettings, speed: float, config: PlantConfig) -> dict[str, Any]:
    return {
        "maneuver": maneuver,
        "world": "open water (no walls)",
        "speed_mps": speed,
        "speed_bl_s": speed / config.geometry.length_m,
        "gait": {
            "frequency_hz": s.gait.frequency_hz,
            "amplitude_deg": list(s.gait.amplitude_deg),
            "phase_lag_rad": s.gait.phase_lag_rad,
        },
    }


def open_water(config: PlantConfig | None = None) -> PlantConfig:
    """`config` (default: the plant's defaults) with the walls removed."""
    cfg = config if config is not None else PlantConfig()
    return replace(cfg, world=WorldConfig.open_water(cfg.world.current_n_mps))


def run_straight(
    settings: ManeuverSettings | None = None, config: PlantConfig | None = None
) -> ManeuverResult:
    """Steady straight-swim speed of the gait."""
    s = settings if settings is not None else ManeuverSettings()
    cfg = open_water(config)
    run = _Run(cfg)
    speed = _approach(run, s)
    return ManeuverResult(**_base("straight", s, speed, cfg), sim_time_s=run.t_s)


def run_turning_circle(
    settings: ManeuverSettings | None = None, config: PlantConfig | None = None
) -> ManeuverResult:
    """Turning circle with the yaw offset held (positive offset → expected starboard)."""
    s = settings if settings is not None else ManeuverSettings()
    cfg = open_water(config)
    run = _Run(cfg)
    speed = _approach(run, s)
    x0, y0 = run.xy
    psi0 = run.heading_rad
    ex, ey = math.cos(psi0), math.sin(psi0)  # approach course (unit, NED)
    gait = s.gait.with_offset(s.yaw_offset_deg)
    t0 = run.t_s
    track: list[tuple[float, float, float]] = []  # (x, y, heading change) this revolution
    advance = transfer = tactical = None
    diameters: list[float] = []
    rate = turn_speed = None
    steady = False
    while run.t_s - t0 < s.max_turn_s and len(diameters) < s.max_turns:
        run.advance(gait)
        dpsi = run.heading_rad - psi0
        x, y = run.xy
        along = (x - x0) * ex + (y - y0) * ey
        across = -(x - x0) * ey + (y - y0) * ex  # + to starboard of the approach course
        track.append((x, y, dpsi))
        if advance is None and abs(dpsi) >= math.pi / 2:
            advance, transfer = along, abs(across)
        if tactical is None and abs(dpsi) >= math.pi:
            tactical = abs(across)
        if abs(dpsi) >= 2.0 * math.pi * (len(diameters) + 1):  # a revolution completed
            seg = np.array(track)
            track = [track[-1]]
            diameters.append(2.0 * _fit_circle(seg[:, 0], seg[:, 1])[2])
            n = seg.shape[0]
            rate = math.degrees((seg[-1, 2] - seg[0, 2]) / ((n - 1) * run.dt))
            path = float(np.sum(np.hypot(np.diff(seg[:, 0]), np.diff(seg[:, 1]))))
            turn_speed = path / ((n - 1) * run.dt)
            if len(diameters) >= max(2, s.min_turns):
                steady = abs(diameters[-1] - diameters[-2]) <= s.steady_tol * diameters[-1]
                if steady:
                    break
    total = run.heading_rad - psi0
    direction = "starboard" if total > 0 else "port"
    diameter = diameters[-1] if diameters else None
    return ManeuverResult(
        **_base("turning-circle", s, speed, cfg),
        turning_diameter_m=diameter,
        tactical_diameter_m=tactical,
        advance_m=advance,
        transfer_m=transfer,
        turn_direction=direction,
        steady_yaw_rate_deg_s=rate,
        steady_turn_speed_mps=turn_speed,
        turn_steady=steady,
        diameters_per_turn_m=diameters,
        yaw_offset_deg=s.yaw_offset_deg,
        sim_time_s=run.t_s,
    )


def run_zigzag(
    settings: ManeuverSettings | None = None, config: PlantConfig | None = None
) -> ManeuverResult:
    """Zig-zag ψ_th/δ: the offset flips sign each time the heading change passes ±ψ_th."""
    s = settings if settings is not None else ManeuverSettings()
    cfg = open_water(config)
    run = _Run(cfg)
    speed = _approach(run, s)
    psi0 = run.heading_rad
    th = math.radians(s.zigzag_threshold_deg)
    sign = 1.0
    t0 = run.t_s
    overshoots: list[float] = []
    flipped = False
    extreme = 0.0
    while run.t_s - t0 < s.max_zigzag_s and len(overshoots) < s.zigzag_flips:
        run.advance(s.gait.with_offset(sign * s.yaw_offset_deg))
        dpsi = run.heading_rad - psi0
        if sign * dpsi >= th:  # passed the threshold on this side: flip
            if flipped:
                overshoots.append(math.degrees(extreme) - s.zigzag_threshold_deg)
            sign = -sign
            flipped = True
            extreme = abs(dpsi)
        elif flipped:
            # after a flip toward `sign`, the heading still runs the other way for a while
            extreme = max(extreme, -sign * dpsi)
    if flipped and len(overshoots) < s.zigzag_flips:
        overshoots.append(math.degrees(extreme) - s.zigzag_threshold_deg)
    return ManeuverResult(
        **_base("zigzag", s, speed, cfg),
        overshoot_deg=overshoots[: s.zigzag_flips],
        yaw_offset_deg=s.yaw_offset_deg,
        threshold_deg=s.zigzag_threshold_deg,
        sim_time_s=run.t_s,
    )


def run_maneuver(
    name: str, settings: ManeuverSettings | None = None, config: PlantConfig | None = None
) -> ManeuverResult:
    """Dispatch by name: straight | turning-circle | zigzag."""
    if name == "straight":
        return run_straight(settings, config)
    if name == "turning-circle":
        return run_turning_circle(settings, config)
    if name == "zigzag":
        return run_zigzag(settings, config)
    raise ValueError(f"unknown maneuver {name!r}; choose one of {', '.join(MANEUVERS)}")
