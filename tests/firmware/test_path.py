import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from firmware_py.guidance import WaypointPath, sine_path
from firmware_py.guidance.path import (
    DEFAULT_POINTS,
    PAPER_AMPLITUDE_M,
    PAPER_LENGTH_M,
    PAPER_PERIODS,
)


def paper_path(x0: float, y0: float, theta: float) -> np.ndarray:
    return sine_path(
        PAPER_AMPLITUDE_M, PAPER_PERIODS, PAPER_LENGTH_M, DEFAULT_POINTS, x0, y0, theta
    )


def eq16(
    i: int, n: int, x0: float, y0: float, theta: float, a: float, big_n: float, length: float
) -> tuple[float, float]:
    """Eq. (16) of the paper written out for waypoint i, with s_i = i·L/(n−1)."""
    s = i * length / (n - 1)
    across = a * math.sin(2 * math.pi * big_n * s / length)
    return (
        s * math.cos(theta) - across * math.sin(theta) + x0,
        s * math.sin(theta) + across * math.cos(theta) + y0,
    )


@pytest.mark.parametrize("theta", [0.0, 0.3, math.pi / 2, -2.5])
def test_sine_path_is_eq16_point_by_point(theta: float) -> None:
    # given the paper's A, N, L and 31 points from an arbitrary origin and heading
    points = paper_path(1.0, 0.8, theta)
    # then every waypoint is eq. (16) with the index restored
    assert points.shape == (31, 2)
    for i, point in enumerate(points):
        assert tuple(point) == pytest.approx(eq16(i, 31, 1.0, 0.8, theta, 0.5, 3, 10.0), abs=1e-12)


def test_sine_path_shape_facts() -> None:
    points = paper_path(0.0, 0.0, 0.0)
    assert tuple(points[0]) == (0.0, 0.0)  # starts at the vehicle
    assert points[-1, 0] == pytest.approx(10.0)  # ends L along the heading
    # ten waypoints per period sample the crest at 2π/5 from the zero crossing
    assert np.max(np.abs(points[:, 1])) == pytest.approx(0.5 * math.sin(2 * math.pi / 5))
    assert np.diff(points[:, 0]) == pytest.approx(np.full(30, 10.0 / 30))  # s_i spacing
    # three periods: the cross offset changes sign 2·N − 1 = 5 times between the ends
    signs = np.sign(np.round(points[1:-1, 1], 9))
    assert np.count_nonzero(np.diff(signs[signs != 0])) == 5


def test_paper_path_shape_and_endpoints() -> None:
    # Given the paper's parameters, when the path is made at the origin heading north,
    # then it starts at the origin, ends 10 m ahead and stays within ±A across.
    p = sine_path(0.5, 3, 10.0, 31)
    assert p.shape == (31, 2)
    np.testing.assert_allclose(p[0], [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(p[-1], [10.0, 0.0], atol=1e-9)
    assert np.max(np.abs(p[:, 1])) <= 0.5 + 1e-12
    # the index of eq. 16 restored: s_i = i·L/(n−1) and sin(2πN·s_i/L)
    s = 10.0 * 7 / 30
    np.testing.assert_allclose(p[7], [s, 0.5 * math.sin(2 * math.pi * 3 * s / 10.0)])


@given(
    heading=st.floats(-math.pi, math.pi),
    x0=st.floats(-100, 100),
    y0=st.floats(-100, 100),
    amplitude=st.floats(0.0, 3.0),
    n=st.integers(2, 200),
)
def test_rotation_and_translation_are_rigid(
    heading: float, x0: float, y0: float, amplitude: float, n: int
) -> None:
    base = sine_path(amplitude, 3, 10.0, n)
    moved = sine_path(amplitude, 3, 10.0, n, x0_m=x0, y0_m=y0, heading_rad=heading)
    c, s = math.cos(heading), math.sin(heading)
    expected = base @ np.array([[c, s], [-s, c]]) + [x0, y0]
    np.testing.assert_allclose(moved, expected, atol=1e-9)
    # along-path progress of the last point is the full length, in the heading direction
    end = moved[-1] - [x0, y0]
    assert math.isclose(end[0] * c + end[1] * s, 10.0, abs_tol=1e-9)


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(ValueError, match="n_points"):
        sine_path(0.5, 3, 10.0, 1)
    with pytest.raises(ValueError, match="length"):
        sine_path(0.5, 3, 0.0, 10)
    with pytest.raises(ValueError, match="finite"):
        sine_path(math.nan, 3, 10.0, 10)
    with pytest.raises(ValueError, match="finite"):
        sine_path(0.5, math.inf, 10.0, 10)


def test_waypoint_path_validates_and_is_immutable() -> None:
    path = WaypointPath(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 1.0]]))
    assert path.n_segments == 2
    np.testing.assert_allclose(path.course_rad, [math.pi / 4, 0.0])
    np.testing.assert_allclose(path.length_m, [math.sqrt(2), 1.0])
    with pytest.raises(ValueError):
        path.points[0, 0] = 5.0
    with pytest.raises(ValueError, match="closer"):
        WaypointPath(np.array([[0.0, 0.0], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="finite"):
        WaypointPath(np.array([[0.0, 0.0], [math.nan, 0.0]]))
    with pytest.raises(ValueError, match="n ≥ 2"):
        WaypointPath(np.array([[0.0, 0.0]]))
