"""The articulated body's inertia: masses, strip added mass, M(θ) and b(θ, θ̇) checked by hand."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sitl_plant.geometry import body_segments, default_geometry
from sitl_plant.inertia import (
    _hull_slices,
    build_chain_inertia,
    centre_of_mass_b,
    chain_momentum_terms,
    ellipse_edge_factor,
    lamb_k_factors,
    plate_added_mass,
)
from sitl_plant.kinematics import build_kinematic_model, link_kinematics
from sitl_plant.rigid_body import RigidBodyConfig, build_rigid_body_model

G = default_geometry()
FLUKE = G.foils[0]  # the dolphin's fluke, on link 7
KM = build_kinematic_model(G)
CHAIN = build_chain_inertia(G, 1000.0)
PAPER = build_rigid_body_model(G, RigidBodyConfig(model="paper"), 1000.0)
joint_angles = st.lists(st.floats(-1.2, 1.2), min_size=7, max_size=7)
joint_rates = st.lists(st.floats(-3.0, 3.0), min_size=7, max_size=7)


def _kin(theta, theta_dot):
    th = np.zeros(9)
    thd = np.zeros(9)
    th[:7], thd[:7] = theta, theta_dot
    return link_kinematics(th[None, :], thd[None, :], KM)


def test_the_robot_weighs_6_kg_and_floats() -> None:
    assert math.isclose(float(CHAIN.mass_kg.sum()), G.mass_kg, rel_tol=1e-12)
    assert (
        850.0 < CHAIN.body_density_kg_m3 < 1000.0
    )  # lighter than water: the paper's surface swimmer
    assert np.all(CHAIN.mass_kg[8:] == 0.0)  # the fins' own mass is neglected


def test_straight_body_mass_matrix_agrees_with_lambs_eq4() -> None:
    """The strips of the straight body carry Lamb's sway added mass (k₂ makes them); surge and
    yaw come out within a few per cent of eq. (4) without being made to."""
    m, b = chain_momentum_terms(_kin([0.0] * 7, [0.0] * 7), CHAIN.inertia, CHAIN.frame_point)
    np.testing.assert_allclose(b[0], 0.0, atol=1e-15)
    diag = np.diag(m[0])
    np.testing.assert_allclose(diag, PAPER.m_diag, rtol=0.03)
    assert abs(m[0, 0, 1]) < 1e-12 and abs(m[0, 0, 2]) < 1e-12  # symmetric about the x axis
    # the CoM lies ahead of the mid-length origin (the tail stock tapers): sway-yaw coupling
    assert m[0, 1, 2] > 0.0


def test_lighthill_virtual_mass_per_metre_at_mid_body() -> None:
    """πρ(h/2)² × k₂ for sideways motion: ≈ 13 kg/m at the thickest section (issue: 8–14)."""
    k2 = lamb_k_factors(G.spheroid_a_m, G.spheroid_b_m).k2
    per_metre = k2 * math.pi * 1000.0 * (0.5 * G.height_m) ** 2
    assert 8.0 < per_metre < 14.0
    assert CHAIN.hull_strip_factor == k2


def test_jones_edge_factor_makes_the_disk_exact() -> None:
    """Strip theory over a disk gives (4/3)πρR³; the exact added mass is (8/3)ρR³ (Lamb)."""
    r = 0.1
    assert math.isclose(ellipse_edge_factor(2 * r, 2 * r), math.pi / 2, rel_tol=1e-9)
    disk = plate_added_mass(2 * r, math.pi * r * r, 1000.0)
    assert math.isclose(disk.normal_kg, 8.0 / 3.0 * 1000.0 * r**3, rel_tol=1e-9)
    fluke = plate_added_mass(FLUKE.span_m, FLUKE.area_m2, 1000.0)
    assert 0.25 < fluke.normal_kg < 0.35  # ≈ 0.30 kg of water moves with the fluke


def _brute_force_momentum(theta, theta_dot, nu):
    """P = [p_x, p_y, h_z] summed slice by slice, rigid and water, by finite differences."""
    segs = body_segments(G)
    edges = (0.0, *G.joint_station_m, G.hull_end_station_m)
    k1, k2, _ = lamb_k_factors(G.spheroid_a_m, G.spheroid_b_m)
    h = 1e-6

    def pose(sign):
        th = np.zeros(9)
        th[:7] = np.asarray(theta) + sign * h * np.asarray(theta_dot)
        kin = link_kinematics(th[None, :], np.zeros((1, 9)), KM)
        psi = sign * h * nu[2]
        rot = np.array(
            ((math.cos(psi), -math.sin(psi), 0.0), (math.sin(psi), math.cos(psi), 0.0), (0, 0, 1))
        )
        origin = np.array((sign * h * nu[0], sign * h * nu[1], 0.0))
        return kin, rot, origin

    (kp, rp, op), (km, rm, om), (k0, _, _) = pose(1), pose(-1), pose(0)
    p = np.zeros(3)
    h_z = 0.0

    def add(point_b_fn, frame_index, masses, own=None):
        nonlocal p, h_z
        x_p = rp @ point_b_fn(kp) + op
        x_m = rm @ point_b_fn(km) + om
        x_0 = point_b_fn(k0)
        v = (x_p - x_m) / (2 * h)  # NED at ψ = 0, i.e. {b}
        r_link = k0.r_b[0, frame_index]
        impulse = r_link @ (np.asarray(masses) * (r_link.T @ v))
        p += impulse
        h_z += x_0[0] * impulse[1] - x_0[1] * impulse[0]
        if own is not None:
            r_dot = (rp @ kp.r_b[0, frame_index] - rm @ km.r_b[0, frame_index]) / (2 * h)
            w = r_link.T @ r_dot
            omega = np.array((w[2, 1], w[0, 2], w[1, 0]))
            h_z += float((r_link @ (np.asarray(own) * omega))[2])

    for k in range(8):
        point = int(CHAIN.frame_point[k])
        s, hw, hh, ds = _hull_slices(G, edges[k], edges[k + 1])
        for si, w2, h2 in zip(s, hw, hh, strict=True):
            x = segs[k].centroid_m - si
            dv = math.pi * w2 * h2 * ds
            dm = CHAIN.body_density_kg_m3 * dv

            def at(kin, x=x, point=point):
                return kin.p_b[0, point] + x * kin.r_b[0, point][:, 0]

            own = (
                dm * (w2 * w2 + h2 * h2) / 4,
                dm * (h2 * h2 / 4 + ds * ds / 12),
                dm * (w2 * w2 / 4 + ds * ds / 12),
            )
            water = (
                k1 * 1000.0 * dv,
                k2 * math.pi * 1000.0 * h2 * h2 * ds,
                k2 * math.pi * 1000.0 * w2 * w2 * ds,
            )
            add(at, point, (dm, dm, dm), own)
            add(at, point, water)
    fluke = plate_added_mass(FLUKE.span_m, FLUKE.area_m2, 1000.0)
    x_f = segs[7].centroid_m - (FLUKE.le_station_m + 0.5 * FLUKE.chord_m)
    add(lambda kin: kin.p_b[0, 7] + x_f * kin.r_b[0, 7][:, 0], 7, (0.0, 0.0, fluke.normal_kg))
    add(lambda kin: kin.p_b[0, 7], 7, (0.0, 0.0, 0.0), (0.0, fluke.pitch_kg_m2, 0.0))
    return np.array((p[0], p[1], h_z))


@settings(max_examples=5, deadline=None)
@given(
    joint_angles,
    joint_rates,
    st.tuples(st.floats(-0.5, 0.5), st.floats(-0.3, 0.3), st.floats(-1, 1)),
)
def test_momentum_matches_a_slice_by_slice_sum(theta, theta_dot, nu) -> None:
    """P = M ν_r + b agrees with the momentum of every slice of robot and water computed from
    its own motion — an independent path through the same strip model."""
    m, b = chain_momentum_terms(_kin(theta, theta_dot), CHAIN.inertia, CHAIN.frame_point)
    model = m[0] @ np.asarray(nu) + b[0]
    np.testing.assert_allclose(
        model, _brute_force_momentum(theta, theta_dot, nu), rtol=1e-6, atol=1e-8
    )


@settings(deadline=None)  # the first call loads the compiled code (sitl_plant/compiled.py)
@given(joint_angles, joint_rates)
def test_mass_matrix_is_symmetric_positive_definite_and_b_linear_in_the_rates(theta, rates) -> None:
    m, b = chain_momentum_terms(_kin(theta, rates), CHAIN.inertia, CHAIN.frame_point)
    _, b2 = chain_momentum_terms(
        _kin(theta, [2.0 * x for x in rates]), CHAIN.inertia, CHAIN.frame_point
    )
    np.testing.assert_allclose(m[0], m[0].T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(m[0]) > 0.01)  # [kg·m²]: the yaw inertia sets the scale
    np.testing.assert_allclose(b2[0], 2.0 * b[0], rtol=1e-9, atol=1e-12)


def test_bending_moves_the_centre_of_mass_and_changes_the_yaw_inertia() -> None:
    straight = _kin([0.0] * 7, [0.0] * 7)
    bent = _kin([math.radians(60), 0, math.radians(60), math.radians(60), 0, 0, 0], [0.0] * 7)
    c0, c1 = centre_of_mass_b(straight, CHAIN)[0], centre_of_mass_b(bent, CHAIN)[0]
    assert abs(c0[1]) < 1e-12 and c1[1] > 0.03  # the tail swings to starboard, so does the CoM
    mass = float(CHAIN.mass_kg.sum())

    def yaw_inertia_about_com(kin, c):
        m = chain_momentum_terms(kin, CHAIN.rigid, CHAIN.frame_point)[0][0]
        # the coupling terms are the first moment of the mass about the origin: m·c
        np.testing.assert_allclose((m[1, 2], -m[0, 2]), mass * c[:2], rtol=1e-9, atol=1e-12)
        assert math.isclose(m[0, 0], mass, rel_tol=1e-12)  # rigid mass is mass
        return m[2, 2] - mass * (c[0] ** 2 + c[1] ** 2)  # parallel axes

    i0, i1 = yaw_inertia_about_com(straight, c0), yaw_inertia_about_com(bent, c1)
    assert 0.14 < i0 < 0.16  # the straight body (a tapered spheroid of 6 kg)
    assert i1 < 0.6 * i0  # curled up, the body turns about its CoM more easily


@pytest.mark.parametrize("joint", [0, 2, 3])
def test_a_yaw_joint_makes_lateral_momentum_and_a_pitch_joint_none(joint) -> None:
    rates = [0.0] * 7
    rates[joint] = 1.0
    b = chain_momentum_terms(_kin([0.0] * 7, rates), CHAIN.inertia, CHAIN.frame_point)[1][0]
    assert abs(b[1]) > 0.05 and abs(b[0]) < 1e-12
    rates = [0.0] * 7
    rates[5] = 1.0  # J6 pitches the tail: vertical momentum only, dropped by the 3-DOF model
    b = chain_momentum_terms(_kin([0.0] * 7, rates), CHAIN.inertia, CHAIN.frame_point)[1][0]
    np.testing.assert_allclose(b, 0.0, atol=1e-12)
