"""Steering (issue 13): course feedback, the bend ahead for eq. 15, ALOS's smooth projection."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from firmware_py.guidance.los import (
    PROJECTION_EPS,
    GuidanceConfig,
    GuidanceState,
    los_step,
    projected_rate,
)
from firmware_py.guidance.path import WaypointPath, course_ahead
from firmware_py.mapping import MappingConfig, cpg_targets
from firmware_py.messages import NavState
from firmware_py.steering import (
    AmplitudeMode,
    Feedback,
    SteeringConfig,
    SteeringState,
    drift_step,
    steer_step,
)

L_PATH = WaypointPath(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]))  # north 2 m, then east


def _nav(psi: float, speed: float, course: float) -> NavState:
    return NavState(0, 0.0, 0.0, psi, 0.0, True, speed * math.cos(course), speed * math.sin(course))


# -- ALOS's projection ---------------------------------------------------------------------
@given(st.floats(-1.0, 1.0), st.floats(-10.0, 10.0))
def test_projection_is_the_raw_rate_inside_and_never_pushes_past_the_bound(beta, rate) -> None:
    bound = 0.5
    out = projected_rate(beta, rate, bound)
    inner = bound / math.sqrt(1.0 + PROJECTION_EPS)
    if abs(beta) <= inner or beta * rate <= 0.0:
        assert out == rate  # inside the boundary layer, or heading inwards: untouched
    else:
        assert 0.0 <= out / rate <= 1.0  # outward: slowed
        if abs(beta) >= bound:
            assert out == 0.0  # at or past the bound: stopped


def test_projection_is_continuous_where_a_clamp_jumps() -> None:
    bound, rate = 0.5, 1.0
    betas = np.linspace(0.4, 0.5, 201)
    rates = np.array([projected_rate(b, rate, bound) for b in betas])
    assert np.max(np.abs(np.diff(rates))) < 0.05  # no jump from 1 to 0 at the bound
    assert rates[0] == rate and rates[-1] == 0.0


def test_alos_estimate_approaches_its_bound_smoothly_and_unwinds_at_once() -> None:
    path = WaypointPath(np.array([[0.0, 0.0], [100.0, 0.0]]))
    cfg = GuidanceConfig(lookahead_m=1.3, adaptive=True, gamma=0.5, beta_max_rad=0.3)
    state = GuidanceState()
    history = []
    for _ in range(5000):
        state, out = los_step(path, state, 1.0, 5.0, 0.02, cfg)
        history.append(out.beta_hat_rad)
    assert max(history) <= cfg.beta_max_rad + 1e-9 and history[-1] > 0.99 * cfg.beta_max_rad
    state, out = los_step(path, state, 1.0, -5.0, 0.02, cfg)  # the error changes side
    state, out = los_step(path, state, 1.0, -5.0, 0.02, cfg)
    assert out.beta_hat_rad < history[-1]  # the estimate comes off the bound at once


def test_a_zero_bound_holds_the_estimate_at_zero() -> None:
    assert projected_rate(0.0, 3.0, 0.0) == 0.0


# -- the bend ahead -------------------------------------------------------------------------
def test_course_ahead_walks_along_the_path() -> None:
    north, east = 0.0, math.pi / 2
    assert course_ahead(L_PATH, 0, 0.5, 1.0) == north  # still on the first leg
    assert course_ahead(L_PATH, 0, 0.5, 1.6) == east  # past the corner
    assert course_ahead(L_PATH, 1, 1.0, 50.0) == east  # past the end: the last leg
    with pytest.raises(ValueError):
        course_ahead(L_PATH, 0, 0.0, -1.0)


def _guidance(along: float, segment: int = 0):
    path_course = float(L_PATH.course_rad[segment])
    _, out = los_step(L_PATH, GuidanceState(segment=segment), along, 0.0, 0.0,
                      GuidanceConfig(lookahead_m=1.0))  # fmt: skip
    assert out.path_course_rad == path_course
    return out


def test_preview_feeds_eq_15_the_bend_ahead_so_the_fluke_slows_before_it() -> None:
    cfg = SteeringConfig(amplitude_mode=AmplitudeMode.PREVIEW, preview_tau_s=5.0)
    nav = _nav(0.0, 0.2, 0.0)  # on the first leg, heading north at 0.2 m/s: looks 1 m ahead
    _, far = steer_step(SteeringState(), _guidance(0.5), L_PATH, nav, 0.02, cfg)
    _, near = steer_step(SteeringState(), _guidance(1.5), L_PATH, nav, 0.02, cfg)
    assert far.amplitude_error_rad == 0.0  # the corner is 1.5 m away: nothing to prepare for
    assert near.amplitude_error_rad == pytest.approx(math.pi / 2)  # 0.5 m to a right angle
    assert near.heading_error_rad == pytest.approx(far.heading_error_rad, abs=0.2)
    mapping = MappingConfig()
    amp_near, _ = cpg_targets(near.heading_error_rad, mapping, near.amplitude_error_rad)
    amp_far, _ = cpg_targets(far.heading_error_rad, mapping, far.amplitude_error_rad)
    assert amp_near[6] < 0.4 * amp_far[6]  # J7 slows before the bend, not in it
    paper = SteeringConfig()  # the paper: eq. 15 on the heading error now
    _, now = steer_step(SteeringState(), _guidance(1.5), L_PATH, nav, 0.02, paper)
    assert now.amplitude_error_rad == now.heading_error_rad


# -- course feedback --------------------------------------------------------------------------
def test_heading_feedback_is_the_papers_error() -> None:
    nav = _nav(0.3, 0.2, 0.8)  # heading 0.3 rad, drifting: course 0.8 rad
    _, out = steer_step(SteeringState(), _guidance(0.5), L_PATH, nav, 0.02, SteeringConfig())
    assert not out.on_course
    g = _guidance(0.5)
    assert out.heading_error_rad == pytest.approx(g.course_rad - 0.3)


def test_course_feedback_low_passes_the_drift_to_the_course_over_ground() -> None:
    cfg = SteeringConfig(feedback=Feedback.COURSE, course_tau_s=1.0)
    state = SteeringState()
    nav = _nav(0.3, 0.2, 0.8)  # a steady drift of 0.5 rad
    for _ in range(round(5.0 / 0.02)):  # five time constants
        state, out = steer_step(state, _guidance(0.5), L_PATH, nav, 0.02, cfg)
    assert out.on_course and state.drift_rad == pytest.approx(0.5, abs=0.01)
    assert out.heading_error_rad == pytest.approx(_guidance(0.5).course_rad - 0.8, abs=0.01)
    # one time constant after a step: 1 − e^−1 of the way (forward Euler at dt ≪ τ)
    state = SteeringState()
    for _ in range(50):
        state = drift_step(state, nav, 0.02, cfg)
    assert state.drift_rad == pytest.approx(0.5 * (1 - math.exp(-1.0)), rel=0.02)


def test_a_swaying_course_is_smoothed_and_a_slow_or_unknown_velocity_gives_the_heading() -> None:
    cfg = SteeringConfig(feedback=Feedback.COURSE, course_tau_s=1.7)
    state = SteeringState()
    drifts = []
    for k in range(1000):  # the head's course swings ±0.6 rad at 1.2 Hz about a 0.2 rad drift
        t = k * 0.02
        state = drift_step(
            state, _nav(0.0, 0.2, 0.2 + 0.6 * math.sin(2 * math.pi * 1.2 * t)), 0.02, cfg
        )
        drifts.append(state.drift_rad)
    assert max(drifts[500:]) - min(drifts[500:]) < 0.15  # of the ±0.6 rad swing
    slow = SteeringState(0.4)
    for _ in range(500):
        slow = drift_step(slow, _nav(0.0, 0.01, 1.0), 0.02, cfg)  # below LOS_CRS_MINSPD
    assert abs(slow.drift_rad) < 0.01
    unknown = NavState(0, 0.0, 0.0, 0.0, 0.0, True)  # direct feedback: no velocity
    assert drift_step(SteeringState(0.2), unknown, 0.02, cfg).drift_rad < 0.2


def test_bad_steering_configs_are_refused() -> None:
    with pytest.raises(ValueError):
        SteeringConfig(course_tau_s=-1.0)
    with pytest.raises(ValueError):
        SteeringConfig(preview_tau_s=math.nan)
    with pytest.raises(ValueError):
        cpg_targets(0.1, MappingConfig(), math.nan)
