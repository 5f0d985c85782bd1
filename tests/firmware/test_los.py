import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from firmware_py.guidance import (
    BODY_LENGTH_M,
    GuidanceConfig,
    GuidanceState,
    LosGuidance,
    Switching,
    WaypointPath,
    los_step,
    sine_path,
)
from firmware_py.guidance.los import (
    beta_hat_rate,
    cross_track_error_3x3,
    path_tangential_angle,
    track_errors,
)

coord = st.floats(-50.0, 50.0)


@given(x=coord, y=coord, xk=coord, yk=coord, xk1=coord, yk1=coord)
def test_3x3_solve_of_eq_9_10_agrees_with_the_closed_form(
    x: float, y: float, xk: float, yk: float, xk1: float, yk1: float
) -> None:
    # Given a segment that is not due east/west (where the paper's A is singular)
    assume(math.hypot(xk1 - xk, yk1 - yk) > 0.1)
    pi_p = path_tangential_angle(xk, yk, xk1, yk1)
    assume(abs(math.cos(pi_p)) > 0.05)
    # when the cross-track error is computed both ways, then they agree
    x_p, y_p, y_e = cross_track_error_3x3(x, y, xk1, yk1, pi_p)
    _, closed = track_errors(x, y, xk, yk, pi_p)
    assert y_e == pytest.approx(closed, abs=1e-7)
    # and (x_p, y_p) is the foot of the perpendicular: on the line, at the vehicle's along-track
    assert math.tan(pi_p) * (x_p - xk1) - (y_p - yk1) == pytest.approx(0.0, abs=1e-6)


def test_cross_track_sign_is_positive_to_starboard() -> None:
    # path heading north; east of it is starboard
    along, cross = track_errors(3.0, 0.5, 0.0, 0.0, 0.0)
    assert along == pytest.approx(3.0)
    assert cross == pytest.approx(0.5)


def test_los_steers_back_toward_the_path() -> None:
    path = WaypointPath(np.array([[0.0, 0.0], [20.0, 0.0]]))
    delta = 1.75 * BODY_LENGTH_M
    g = LosGuidance(path, lookahead_m=delta)
    out = g.update(2.0, 0.5, dt=0.02)  # starboard of a northbound path
    assert out.cross_track_m == pytest.approx(0.5)
    assert out.course_rad == pytest.approx(-math.atan(0.5 / delta))  # eq. 8: turn to port
    out = g.update(2.0, -0.5, dt=0.02)
    assert out.course_rad == pytest.approx(math.atan(0.5 / delta))


def test_alos_integrates_eq_12_and_holds_its_bound() -> None:
    path = WaypointPath(np.array([[0.0, 0.0], [100.0, 0.0]]))
    cfg = GuidanceConfig(lookahead_m=1.3, adaptive=True, gamma=0.05)
    state = GuidanceState()
    state, out = los_step(path, state, 1.0, 0.4, 0.02, cfg)
    assert out.course_rad == pytest.approx(-math.atan(0.4 / 1.3))  # β̂ still 0 before the step
    assert state.beta_hat_rad == pytest.approx(0.02 * beta_hat_rate(0.4, 1.3, 0.05))
    state, out = los_step(path, state, 1.0, 0.4, 0.0, cfg)  # dt = 0 changes nothing
    assert out.beta_hat_rad == pytest.approx(0.02 * beta_hat_rate(0.4, 1.3, 0.05))
    assert out.course_rad == pytest.approx(-out.beta_hat_rad - math.atan(0.4 / 1.3))
    for _ in range(100_000):
        state, out = los_step(path, state, 1.0, 5.0, 0.02, cfg)
    assert state.beta_hat_rad == pytest.approx(cfg.beta_max_rad)


def test_plain_los_ignores_gamma() -> None:
    path = WaypointPath(np.array([[0.0, 0.0], [100.0, 0.0]]))
    cfg = GuidanceConfig(lookahead_m=1.3, adaptive=False, gamma=1.0)
    state, out = los_step(path, GuidanceState(), 1.0, 0.4, 1.0, cfg)
    assert state.beta_hat_rad == 0.0 and out.beta_hat_rad == 0.0


@pytest.mark.parametrize("switching", [Switching.ALONG_TRACK, Switching.CIRCLE])
def test_waypoint_switching_and_end_of_path(switching: Switching) -> None:
    path = WaypointPath(np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 5.0]]))
    g = LosGuidance(path, lookahead_m=1.0, switching=switching, switch_radius_m=0.3)
    assert g.update(4.0, 0.0, 0.02).segment == 0
    out = g.update(4.8, 0.1, 0.02)
    assert out.segment == 1 and out.reached == (1,)
    assert out.path_course_rad == pytest.approx(math.pi / 2)
    out = g.update(5.0, 4.9, 0.02)
    assert out.finished and out.reached == (2,) and out.segment == 1
    out = g.update(5.0, 6.0, 0.02)
    assert out.finished and out.reached == ()  # reported once


def test_passing_several_waypoints_in_one_update_reports_each() -> None:
    path = WaypointPath(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [10.0, 0.0]]))
    g = LosGuidance(path, lookahead_m=1.0, switch_radius_m=0.0)
    out = g.update(3.5, 0.0, 0.02)
    assert out.reached == (1, 2, 3) and out.segment == 3


def test_per_waypoint_acceptance_radius_overrides_default() -> None:
    points = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]])
    path = WaypointPath(points, acceptance_m=np.array([np.nan, 2.0, np.nan]))
    g = LosGuidance(path, lookahead_m=1.0, switching=Switching.CIRCLE, switch_radius_m=0.1)
    assert g.update(3.2, 0.0, 0.02).segment == 1


def test_follows_the_paper_path_course_on_the_path() -> None:
    # On the path itself the desired course is the segment's tangent (zero cross-track).
    path = WaypointPath(sine_path(0.5, 3, 10.0, 31))
    g = LosGuidance(path, lookahead_m=1.75 * BODY_LENGTH_M, switch_radius_m=0.0)
    mid = 0.5 * (path.points[3] + path.points[4])
    g.update(*path.points[1], 0.02)
    g.update(*path.points[2], 0.02)
    out = g.update(float(mid[0]), float(mid[1]), 0.02)
    assert out.segment == 3
    assert out.cross_track_m == pytest.approx(0.0, abs=1e-9)
    assert out.course_rad == pytest.approx(path.course_rad[3])


def test_bad_inputs_are_refused() -> None:
    with pytest.raises(ValueError, match="look-ahead"):
        GuidanceConfig(lookahead_m=0.0)
    with pytest.raises(ValueError, match="gamma"):
        GuidanceConfig(lookahead_m=1.0, gamma=math.nan)
    path = WaypointPath(np.array([[0.0, 0.0], [1.0, 0.0]]))
    cfg = GuidanceConfig(lookahead_m=1.0)
    with pytest.raises(ValueError, match="finite position"):
        los_step(path, GuidanceState(), math.nan, 0.0, 0.02, cfg)
    with pytest.raises(ValueError, match="dt"):
        los_step(path, GuidanceState(), 0.0, 0.0, -0.02, cfg)


@given(y_e=st.floats(-100, 100), delta=st.floats(0.1, 10.0))
def test_los_course_offset_is_bounded_by_a_right_angle(y_e: float, delta: float) -> None:
    path = WaypointPath(np.array([[0.0, 0.0], [1000.0, 0.0]]))
    _, out = los_step(path, GuidanceState(), 10.0, y_e, 0.02, GuidanceConfig(lookahead_m=delta))
    assert abs(out.course_rad) < math.pi / 2
    assert out.course_rad * y_e <= 0.0


def test_along_track_radius_longer_than_a_segment_does_not_skip_the_path() -> None:
    # Given short segments (0.1 m) and a switching radius longer than them
    points = np.column_stack((np.arange(11) * 0.1, np.zeros(11)))
    g = LosGuidance(WaypointPath(points), lookahead_m=1.0, switch_radius_m=0.5)
    # when the vehicle stands at the start, then it still heads for the first waypoints
    out = g.update(0.0, 0.0, 0.02)
    assert out.segment == 0 and not out.finished
    out = g.update(0.095, 0.0, 0.02)  # within a tenth of the first segment's end
    assert out.segment == 1 and out.reached == (1,)
