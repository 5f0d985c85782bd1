"""Stage 2 — link kinematics: joint sign conventions (docs/interface.md) and velocities."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sitl_plant.geometry import default_geometry
from sitl_plant.kinematics import (
    build_kinematic_model,
    hull_points_b,
    joint_frames,
    link_kinematics,
    point_velocity_b,
)

KM = build_kinematic_model(default_geometry())
FLUKE = 8


def _kin(theta: np.ndarray, theta_dot: np.ndarray | None = None):
    rates = np.zeros(9) if theta_dot is None else theta_dot
    return link_kinematics(theta[None, :], rates[None, :], KM)


def test_straight_body_lies_on_the_x_axis() -> None:
    frames, p_joint = joint_frames(np.zeros((1, 9)), KM)
    g = default_geometry()
    np.testing.assert_allclose(frames[0], np.broadcast_to(np.eye(3), (10, 3, 3)), atol=1e-15)
    np.testing.assert_allclose(
        p_joint[0, :, 0], [g.origin_station_m - s for s in g.joint_station_m]
    )
    np.testing.assert_allclose(p_joint[0, :, 1:], 0.0)


def test_positive_yaw_swings_the_tail_to_starboard() -> None:
    for j in (0, 2, 3):  # J1, J3, J4
        theta = np.zeros(9)
        theta[j] = math.radians(20)
        p = _kin(theta).p_b[0, FLUKE]
        assert p[1] > 0.01 and abs(p[2]) < 1e-12


def test_positive_pitch_swings_the_tail_down() -> None:
    for j in (1, 4, 5, 6):  # J2, J5, J6, J7
        theta = np.zeros(9)
        theta[j] = math.radians(20)
        p = _kin(theta).p_b[0, FLUKE]
        assert p[2] > 0.005 and abs(p[1]) < 1e-12


def test_positive_flipper_angle_is_leading_edge_up_on_both_sides() -> None:
    theta = np.zeros(9)
    theta[7] = theta[8] = math.radians(15)
    r_b = _kin(theta).r_b[0]
    for point in (9, 10):
        leading_edge_b = r_b[point] @ np.array([1.0, 0.0, 0.0])
        assert leading_edge_b[2] < -0.2  # z down: negative is up


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-1.2, 1.2), min_size=9, max_size=9),
    st.lists(st.floats(-3.0, 3.0), min_size=9, max_size=9),
)
def test_complex_step_velocity_equals_finite_difference(theta_l, rate_l) -> None:
    theta, rate = np.array(theta_l), np.array(rate_l)
    h = 1e-6
    p_plus = _kin(theta + h * rate).p_b[0]
    p_minus = _kin(theta - h * rate).p_b[0]
    fd = (p_plus - p_minus) / (2 * h)
    np.testing.assert_allclose(_kin(theta, rate).v_joint_b[0], fd, atol=1e-7)


def test_joint_velocity_equals_omega_cross_r_for_one_joint() -> None:
    theta = np.zeros(9)
    rate = np.zeros(9)
    rate[4] = 2.0  # J5 pitch, about +y
    kin = _kin(theta, rate)
    p_j5 = joint_frames(theta[None, :], KM).p_joint_b[0, 4]
    omega = np.array([[0.0, 2.0, 0.0]])
    expected = np.cross(omega, kin.p_b[0, FLUKE][None, :] - p_j5)[0]
    np.testing.assert_allclose(kin.v_joint_b[0, FLUKE], expected, atol=1e-12)


def test_body_motion_velocity_of_points() -> None:
    """A point at (x, y) of a body moving with ν = [u, v, r] moves at [u − r y, v + r x]."""
    kin = _kin(np.zeros(9))
    nu = np.array([0.3, -0.1, 0.5])
    v_b = point_velocity_b(kin, 0, nu)
    p = kin.p_b[0]
    np.testing.assert_allclose(v_b[:, 0], nu[0] - nu[2] * p[:, 1], atol=1e-12)
    np.testing.assert_allclose(v_b[:, 1], nu[1] + nu[2] * p[:, 0], atol=1e-12)
    np.testing.assert_allclose(v_b[:, 2], 0.0, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-math.pi / 2, math.pi / 2), min_size=9, max_size=9))
def test_reach_bounds_every_outline_point(theta_l) -> None:
    kin = _kin(np.array(theta_l))
    hull = hull_points_b(kin, 0, KM)
    assert np.all(np.hypot(hull[:, 0], hull[:, 1]) <= KM.reach_m + 1e-12)
