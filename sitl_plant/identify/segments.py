"""A log cut into segments, and each segment replayed open loop through the plant.

A segment is a window of the log (``SegmentSettings.length_s``) inside one clock epoch with
no gap in its pulses or positions longer than ``max_gap_s``. Its replay starts from the
*measured* state at its start — the antenna's position and heading, the velocity of a local
straight-line fit to the positions, the yaw rate of one to the headings — so that one bad
guess of a coefficient cannot carry its error from one segment into the next. The joints'
and the foils' states are not measured: a lead-in (``lead_s``) runs the recorded pulses
before the start through the candidate plant to settle them (its servos then move as *its*
servos do), and the body is put back at the measured state when the window opens.

The pulses are those the vehicle logged, on the plant's control grid: at every logged
pulse when the log has them all (dolphin-gcs record at 50 Hz), linearly interpolated
between logged pulses when it has fewer (a note in the report says so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from sitl_plant.identify.logs import FlightLog, LogError
from sitl_plant.plant import PlantConfig, step
from sitl_plant.state import PlantState, TruthState


@dataclass(frozen=True)
class SegmentSettings:
    length_s: float = 10.0  # window compared with the log [s]
    lead_s: float = 2.0  # lead-in: its observers settle the start, joints and foils [s]
    max_gap_s: float = 0.5  # a longer gap in pulses or positions ends a segment [s]
    fit_window_s: float = 0.5  # half-width of the local fits of the start's velocity [s]
    holdout_every: int = 4  # every n-th segment is held out to judge the fit (0: none)

    def __post_init__(self) -> None:
        if not (self.length_s > 0 and self.lead_s >= 0 and self.max_gap_s > 0):
            raise ValueError("segment length and gap must be > 0, the lead-in ≥ 0")


@dataclass(frozen=True)
class Start:
    """The measured state a segment's replay starts from (the antenna's)."""

    x_m: float
    y_m: float
    psi_rad: float
    vn_mps: float  # velocity over ground, north [m/s]
    ve_mps: float  # east [m/s]
    r_radps: float  # yaw rate [rad/s]


@dataclass(frozen=True)
class Segment:
    index: int
    held_out: bool
    t0_s: float  # the window opens [s, the log's clock]
    period_s: float  # the plant's control period [s]
    n_lead: int  # control steps of lead-in before t0
    pulses_us: np.ndarray  # (n_lead + n_window, n_joints) the pulse of each step [µs]
    start: Start  # at t0, where the window opens
    lead: Start  # at the lead-in's start: its velocity starts the replay
    lead_measured: np.ndarray  # (n_lead + 1, 3) the log's antenna x, y [m] and ψ [rad]
    # (unwrapped) at the lead-in's steps: what its observer pulls the replay toward
    pose_t_s: np.ndarray  # measured positions inside the window: times [s]
    x_m: np.ndarray
    y_m: np.ndarray
    heading_t_s: np.ndarray  # measured headings inside the window [s]
    psi_rad: np.ndarray

    @property
    def n_window(self) -> int:
        return self.pulses_us.shape[0] - self.n_lead

    @property
    def length_s(self) -> float:
        return self.n_window * self.period_s


@dataclass(frozen=True)
class Track:
    """A replay: the antenna's predicted pose at the segment's measurement times."""

    x_m: np.ndarray  # at the segment's pose times
    y_m: np.ndarray
    psi_rad: np.ndarray  # at its heading times
    grid_t_s: np.ndarray  # the plant's own samples, for plots: times [s]
    grid_x_m: np.ndarray
    grid_y_m: np.ndarray


def _body_state(m: Start, antenna_x_m: float) -> tuple[np.ndarray, np.ndarray]:
    """η, ν of the body origin from the antenna's measured state."""
    c, s = math.cos(m.psi_rad), math.sin(m.psi_rad)
    u = c * m.vn_mps + s * m.ve_mps  # the antenna's velocity in the head frame
    v_antenna = -s * m.vn_mps + c * m.ve_mps
    eta = np.array([m.x_m - c * antenna_x_m, m.y_m - s * antenna_x_m, m.psi_rad])
    nu = np.array([u, v_antenna - m.r_radps * antenna_x_m, m.r_radps])
    return eta, nu


def wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _windows(t: np.ndarray, epoch: np.ndarray, max_gap_s: float) -> list[tuple[float, float]]:
    """Stretches [start, end] of one epoch without a gap > max_gap_s."""
    if t.size == 0:
        return []
    out, start = [], t[0]
    for i in range(1, t.size):
        if epoch[i] != epoch[i - 1] or t[i] - t[i - 1] > max_gap_s:
            out.append((start, t[i - 1]))
            start = t[i]
    out.append((start, t[-1]))
    return out


def _overlap(
    a: list[tuple[float, float]], b: list[tuple[float, float]]
) -> list[tuple[float, float]]:
    out = []
    for a0, a1 in a:
        for b0, b1 in b:
            lo, hi = max(a0, b0), min(a1, b1)
            if hi > lo:
                out.append((lo, hi))
    return out


def _slope(t: np.ndarray, v: np.ndarray, t0: float, half: float) -> float:
    near = np.abs(t - t0) <= half
    if np.sum(near) < 2:
        return 0.0
    return float(np.polyfit(t[near] - t0, v[near], 1)[0])


def measured_start(log: FlightLog, t0: float, half_s: float) -> Start:
    """The antenna's state at t0 from the log: position and heading interpolated; velocity
    and yaw rate the log's own (an EKF's, a gyro's) where it has them, else the slopes of
    local straight-line fits (±half_s) to the positions and headings."""
    x = float(np.interp(t0, log.pose_t_s, log.x_m))
    y = float(np.interp(t0, log.pose_t_s, log.y_m))
    psi_u = np.unwrap(log.psi_rad)
    psi = float(wrap(np.array(np.interp(t0, log.heading_t_s, psi_u))))
    if _covers(log.velocity_t_s, t0):
        vn = float(np.interp(t0, log.velocity_t_s, log.vn_mps))
        ve = float(np.interp(t0, log.velocity_t_s, log.ve_mps))
    else:
        vn = _slope(log.pose_t_s, log.x_m, t0, half_s)
        ve = _slope(log.pose_t_s, log.y_m, t0, half_s)
    if _covers(log.rate_t_s, t0):
        r = float(np.interp(t0, log.rate_t_s, log.r_radps))
    else:
        r = _slope(log.heading_t_s, psi_u, t0, half_s)
    return Start(x_m=x, y_m=y, psi_rad=psi, vn_mps=vn, ve_mps=ve, r_radps=r)


def _covers(t: np.ndarray, t0: float, within_s: float = 0.25) -> bool:
    """A measured rate within ``within_s`` of t0 on both sides."""
    if t.size < 2:
        return False
    i = int(np.searchsorted(t, t0))
    return 0 < i < t.size and t[i] - t0 <= within_s and t0 - t[i - 1] <= within_s


def cut(log: FlightLog, period_s: float, settings: SegmentSettings) -> list[Segment]:
    """The log's segments; raises `LogError` when not one fits."""
    if log.heading_t_s.size < 2:
        raise LogError(f"{log.source}: no headings in the log (ATTITUDE, or a heading column)")
    g = settings.max_gap_s
    spans = _overlap(
        _overlap(
            _windows(log.pulse_t_s, log.pulse_epoch, g), _windows(log.pose_t_s, log.pose_epoch, g)
        ),
        _windows(log.heading_t_s, log.heading_epoch, g),
    )
    n_lead = round(settings.lead_s / period_s)
    n_win = round(settings.length_s / period_s)
    segments: list[Segment] = []
    for lo, hi in spans:
        t0 = lo + n_lead * period_s + settings.fit_window_s
        while t0 + n_win * period_s <= hi:
            segments.append(_segment(log, len(segments), t0, period_s, n_lead, n_win, settings))
            t0 += n_win * period_s
    if not segments:
        longest = max((hi - lo for lo, hi in spans), default=0.0)
        raise LogError(
            f"{log.source}: shorter than one segment: its longest stretch without a gap "
            f"> {g:g} s is {longest:.1f} s; a segment needs {settings.lead_s:g} s of lead-in, "
            f"{settings.fit_window_s:g} s to measure its start and {settings.length_s:g} s to "
            "compare (--segment-s sets the last)"
        )
    return segments


def _segment(
    log: FlightLog, index: int, t0: float, period: float, n_lead: int, n_win: int,
    settings: SegmentSettings,
) -> Segment:  # fmt: skip
    grid = t0 + period * np.arange(-n_lead, n_win + 1)
    # each step holds the pulse logged at its start (interpolated between logged pulses)
    pulses = np.column_stack(
        [np.interp(grid, log.pulse_t_s, log.pulses_us[:, j]) for j in range(log.pulses_us.shape[1])]
    )
    # a joint the log says was not driven (0 µs) stays so; interpolation must not invent pulses
    idle = np.column_stack(
        [np.interp(grid, log.pulse_t_s, (log.pulses_us[:, j] == 0).astype(float)) > 0
         for j in range(log.pulses_us.shape[1])]
    )  # fmt: skip
    pulses[idle] = 0.0
    pulses = pulses[:-1]
    t1 = t0 + n_win * period
    in_pose = (log.pose_t_s > t0) & (log.pose_t_s <= t1)
    in_head = (log.heading_t_s > t0) & (log.heading_t_s <= t1)
    every = settings.holdout_every
    return Segment(
        index=index,
        held_out=every > 0 and index % every == every - 1,
        t0_s=t0,
        period_s=period,
        n_lead=n_lead,
        pulses_us=pulses,
        start=measured_start(log, t0, settings.fit_window_s),
        lead=measured_start(log, t0 - n_lead * period, settings.fit_window_s),
        lead_measured=np.column_stack(
            [
                np.interp(grid[: n_lead + 1], log.pose_t_s, log.x_m),
                np.interp(grid[: n_lead + 1], log.pose_t_s, log.y_m),
                np.interp(grid[: n_lead + 1], log.heading_t_s, np.unwrap(log.psi_rad)),
            ]
        ),
        pose_t_s=log.pose_t_s[in_pose],
        x_m=log.x_m[in_pose],
        y_m=log.y_m[in_pose],
        heading_t_s=log.heading_t_s[in_head],
        psi_rad=log.psi_rad[in_head],
    )


#: The lead-in's observer [rad/s]: position (and through it velocity) pulled toward the
#: log's by a critically damped second-order loop of this bandwidth, so that the window
#: opens with the velocity the candidate plant itself infers from the measured motion
#: (ω t = 4 over the default 2 s lead-in: a start's error down to 9 %).
LEAD_OBSERVER_RADPS = 2.0


def _correct(
    state: PlantState,
    e_xy: tuple[float, float],
    e_psi: float,
    w_pos: float,
    w_psi: float,
    dt: float,
) -> PlantState:
    """One step of the observers: position and heading errors (measured − predicted) pull
    the state by gains 2ω (position, heading) and ω² (velocity, yaw rate)."""
    eta, nu = state.eta.copy(), state.nu.copy()
    psi = eta[2]
    if w_pos > 0.0:
        eta[0] += 2.0 * w_pos * dt * e_xy[0]
        eta[1] += 2.0 * w_pos * dt * e_xy[1]
        dvn, dve = w_pos**2 * dt * e_xy[0], w_pos**2 * dt * e_xy[1]
        c, s = math.cos(psi), math.sin(psi)
        nu[0] += c * dvn + s * dve
        nu[1] += -s * dvn + c * dve
    eta[2] += 2.0 * w_psi * dt * e_psi
    nu[2] += w_psi**2 * dt * e_psi
    return replace(state, eta=eta, nu=nu)


def replay(segment: Segment, config: PlantConfig, observer_radps: float = 0.0) -> Track:
    """The segment's pulses through the plant ``config`` from its measured start.

    The lead-in runs from the log's state at its start with observers on position and
    heading (`LEAD_OBSERVER_RADPS`, ``observer_radps``): it ends where the log says the
    vehicle was, moving as the candidate plant infers from the log, its joints and foils
    settled. ``observer_radps`` > 0 keeps a heading observer on in the window too — the
    prediction-error form of the replay, which keeps the open-loop body's unstable yaw mode
    (the hull's Munk moment) from turning a start's small error into the whole segment's;
    0 predicts the window open loop. The predictions recorded are those before each
    correction."""
    ax = config.geometry.antenna_x_b_m
    eta, nu = _body_state(segment.lead, ax)
    servo = config.servo
    first = segment.pulses_us[0]
    theta = np.array(
        [
            0.0 if p == 0 else math.radians((p - cu) * g)
            for p, cu, g in zip(first, servo.centre_us, servo.deg_per_us, strict=True)
        ]
    )
    state = replace(config.initial_state(), eta=eta, nu=nu, theta_rad=theta)
    dt = segment.period_s
    w_lead = max(observer_radps, LEAD_OBSERVER_RADPS)
    m = segment.lead_measured
    for k in range(segment.n_lead):
        state = step(state, segment.pulses_us[k], dt, config)
        truth = TruthState.from_state(state, ax)
        e_psi = math.remainder(m[k + 1, 2] - truth.psi_rad, 2 * math.pi)
        state = _correct(
            state, (m[k + 1, 0] - truth.x_m, m[k + 1, 1] - truth.y_m), e_psi, LEAD_OBSERVER_RADPS,
            w_lead, dt,
        )  # fmt: skip
    state = replace(state, time_usec=0)
    n = segment.n_window
    xs, ys, psis = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)

    def record(i: int) -> None:
        truth = TruthState.from_state(state, ax)
        xs[i], ys[i], psis[i] = truth.x_m, truth.y_m, truth.psi_rad

    t = segment.t0_s + dt * np.arange(n + 1)
    psi_meas = np.interp(t, segment.heading_t_s, np.unwrap(segment.psi_rad))
    record(0)
    for k in range(n):
        state = step(state, segment.pulses_us[segment.n_lead + k], dt, config)
        record(k + 1)
        if observer_radps > 0.0:
            e = math.remainder(psi_meas[k + 1] - psis[k + 1], 2 * math.pi)
            state = _correct(state, (0.0, 0.0), e, 0.0, observer_radps, dt)
    psi_u = np.unwrap(psis)
    return Track(
        x_m=np.interp(segment.pose_t_s, t, xs),
        y_m=np.interp(segment.pose_t_s, t, ys),
        psi_rad=wrap(np.interp(segment.heading_t_s, t, psi_u)),
        grid_t_s=t,
        grid_x_m=xs,
        grid_y_m=ys,
    )
