import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from firmware_py.guidance import WaypointPath, sine_path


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


def test_distance_to_polyline() -> None:
    path = WaypointPath(np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]]))
    assert path.distance_to(5.0, 2.0) == pytest.approx(2.0)
    assert path.distance_to(12.0, 3.0) == pytest.approx(2.0)  # nearest is the second leg
    assert path.distance_to(-3.0, -4.0) == pytest.approx(5.0)  # before the start
