"""The 6-DOF plant (`--model 6dof`, sitl_plant/six_dof.py): its mass matrix, restoring
forces and surface, and the validation rows of docs/validation.md."""

import math
from dataclasses import replace

import numpy as np
import pytest

from sitl_plant import PlantConfig, PlantState, step
from sitl_plant import six_dof_kernel as kernel
from sitl_plant.gait import Gait, gait_pwm_us, nominal_pwm_us
from sitl_plant.inertia import chain_momentum_terms
from sitl_plant.kinematics import link_kinematics
from sitl_plant.restoring import restoring_wrench, submerged_fraction
from sitl_plant.rigid_body import SIX_DOF
from sitl_plant.six_dof import (
    derivative,
    floating_depth_m,
    joint_terms,
    kernel_arrays,
    neutral_trim,
    reference_step,
    six_dof_model,
)
from sitl_plant.six_dof_state import SixDofState, euler_zyx_rad, quaternion_of_euler
from sitl_plant.validate_six_dof import (
    BALLAST_M,
    pitch_period,
    planar_match,
    rest_hold,
    substep_convergence,
    swimming,
    vacuum_momentum,
)

CONFIG = PlantConfig()
SIX = CONFIG.with_model(SIX_DOF)
GAIT = Gait()
RNG = np.random.default_rng(25)


def test_the_planar_block_of_the_6x6_mass_matrix_is_the_planar_model_s() -> None:
    """At any bend (yaw and pitch joints, moving), M and b restricted to (u, v, r) are the
    planar model's chain_momentum_terms to rounding."""
    m = six_dof_model(SIX)
    theta = RNG.uniform(-0.8, 0.8, (3, 9))
    theta_dot = RNG.uniform(-2.0, 2.0, (3, 9))
    t = joint_terms(theta, theta_dot, m)
    kin = link_kinematics(theta, theta_dot, m.base.km)
    m3, b3 = chain_momentum_terms(kin, m.base.chain.inertia, m.base.chain.frame_point)
    planar = [0, 1, 5]
    np.testing.assert_allclose(t.m[:, planar][:, :, planar], m3, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(t.b[:, planar], b3, rtol=1e-12, atol=1e-12)
    for s in range(3):  # symmetric positive definite
        np.testing.assert_allclose(t.m[s], t.m[s].T, atol=1e-12)
        assert np.all(np.linalg.eigvalsh(t.m[s]) > 0.0)


def test_the_straight_body_s_mass_matrix_has_its_mass_and_its_heave_added_mass() -> None:
    m = six_dof_model(SIX)
    t = joint_terms(np.zeros((1, 9)), np.zeros((1, 9)), m)
    rigid = np.einsum("skab,kbc,skcd->sad", np.swapaxes(t.body_g, -1, -2), m.rigid, t.body_g)[0]
    np.testing.assert_allclose(np.diag(rigid)[:3], 6.0, rtol=1e-9)  # the file's 6 kg
    assert t.m[0, 2, 2] > 6.0 + 5.0  # heave: the hull's strips carry ~ its displaced water


def test_the_compiled_derivative_is_the_numpy_reference_s() -> None:
    """six_dof_kernel.derivative against six_dof.derivative: random bends and rates, random
    attitudes and momenta, wholly under water (the kernel's closed-form segments), deep,
    at the surface, above it and wholly out of it, in a current."""
    cfg = replace(SIX, world=replace(SIX.world, current_n_mps=(0.05, -0.03)))
    m = six_dof_model(cfg)
    t = joint_terms(RNG.uniform(-0.8, 0.8, (4, 9)), RNG.uniform(-2.0, 2.0, (4, 9)), m)
    arrays = kernel_arrays(t)
    for s in range(4):
        for depth in (1.0, 0.3, 0.03, -0.02, -1.0):
            q = RNG.normal(size=4)
            x = np.concatenate(
                ((1.0, 1.0, depth), q / np.linalg.norm(q), RNG.normal(size=6), RNG.normal(size=12))
            )
            reference = derivative(x, t, s, m)
            np.testing.assert_allclose(
                kernel.derivative(x, arrays, s, m.kernel),
                reference,
                rtol=0.0,
                atol=1e-13 * np.max(np.abs(reference)),
            )


def test_the_compiled_joint_terms_are_the_numpy_reference_s() -> None:
    """six_dof_kernel.joint_arrays (inside the compiled step) against six_dof.joint_terms:
    every array, at random bends and rates, to rounding."""
    m = six_dof_model(SIX)
    theta, theta_dot = RNG.uniform(-0.8, 0.8, (5, 9)), RNG.uniform(-2.0, 2.0, (5, 9))
    reference = kernel_arrays(joint_terms(theta, theta_dot, m))
    compiled = kernel.joint_arrays(theta, theta_dot, m.step_model)
    for name, want, got in zip(reference._fields, reference, compiled, strict=True):
        scale = max(1.0, float(np.max(np.abs(want))))
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-13 * scale, err_msg=name)


@pytest.mark.parametrize("where", ["floating", "deep", "on the floor"])
def test_the_compiled_step_is_the_numpy_reference_step(where: str) -> None:
    """six_dof.step (one compiled call) against six_dof.reference_step (numpy joint terms
    and derivative) over a second of the turning gait: floating at the surface (the slices
    cut by it), trimmed neutral under water (the closed-form segments), sinking onto the
    floor (its contact)."""
    if where == "floating":
        cfg, state = SIX, CONFIG.initial_state(u_mps=0.1)
    elif where == "deep":
        cfg, state = neutral_trim(SIX, BALLAST_M), SixDofState.at((1.0, 1.0, 0.2))
    else:
        cfg = replace(SIX, geometry=replace(SIX.geometry, mass_kg=12.0))
        state = SixDofState.at((1.0, 1.0, 0.33), nu6=(0.1, 0.0, 0.3, 0.0, 0.0, 0.0))
    gait = Gait(yaw_offset_deg=15.0)
    compiled: PlantState = state
    reference: PlantState = state
    for k in range(50):
        pwm = gait_pwm_us(gait, 0.02 * k)
        compiled = step(compiled, pwm, 0.02, cfg)
        reference = reference_step(reference, pwm, 0.02, cfg)
    assert isinstance(compiled, SixDofState) and isinstance(reference, SixDofState)
    for name in ("position_n", "attitude_q", "nu6", "foil_states", "theta_rad", "eta", "nu"):
        np.testing.assert_allclose(
            getattr(compiled, name), getattr(reference, name), rtol=0.0, atol=1e-10, err_msg=name
        )
    assert (compiled.wall_contacts, compiled.in_contact) == (
        reference.wall_contacts,
        reference.in_contact,
    )
    if where == "on the floor":
        assert compiled.wall_contacts >= 1  # the beating body touches it again and again
    elif where == "deep":
        assert 0.15 < compiled.depth_m < 0.25


def test_quaternion_and_euler_round_trip() -> None:
    for rpy in ((0.1, -0.4, 2.5), (-1.0, 1.2, -3.0), (0.0, 0.0, 0.0)):
        np.testing.assert_allclose(euler_zyx_rad(quaternion_of_euler(*rpy)), rpy, atol=1e-12)


def test_submerged_fraction_is_the_circular_segment() -> None:
    assert submerged_fraction(np.array([-2.0, -1.0, 0.0, 1.0, 3.0])).tolist() == pytest.approx(
        [0.0, 0.0, 0.5, 1.0, 1.0]
    )
    # ζ = 0.5: the segment of a unit disk below a chord 0.5 above the centre
    zeta = 0.5
    assert submerged_fraction(np.array([zeta]))[0] == pytest.approx(
        1.0 - (math.acos(zeta) - zeta * math.sqrt(1 - zeta * zeta)) / math.pi
    )


def test_buoyancy_submerged_is_the_file_s_displaced_volume_and_acts_at_its_cb() -> None:
    """Fully under water the slices' buoyancy is ρ g × the file's displaced volume; the net
    force acts at the file's centre of buoyancy (0.3555 m aft of the nose, the origin at
    0.379 m), and trimmed neutral (weight = buoyancy, CG = CB) there is no moment."""
    m = six_dof_model(SIX)
    t = joint_terms(np.zeros((1, 9)), np.zeros((1, 9)), m)
    r = restoring_wrench(1.0, np.array((0.0, 0.0, 1.0)), t.slices_at(0, m.restoring), m.restoring)
    assert r.buoyancy_n == pytest.approx(1000.0 * 9.80665 * 0.006534, rel=2e-4)
    assert r.wrench_b[2] == pytest.approx(9.80665 * (6.0 - 6.534), rel=5e-3)  # it floats
    assert -r.wrench_b[4] / r.wrench_b[2] == pytest.approx(0.379 - 0.3555, abs=5e-4)  # x [m]
    trim = neutral_trim(SIX, 0.0)
    mt = six_dof_model(trim)
    tt = joint_terms(np.zeros((1, 9)), np.zeros((1, 9)), mt)
    neutral = restoring_wrench(
        1.0, np.array((0.0, 0.0, 1.0)), tt.slices_at(0, m.restoring), mt.restoring
    )
    assert np.max(np.abs(neutral.wrench_b)) < 1e-12  # N, N·m: the mass's own slices
    np.testing.assert_allclose(r.segment_wet, 1.0)
    above = restoring_wrench(
        -1.0, np.array((0.0, 0.0, 1.0)), t.slices_at(0, m.restoring), m.restoring
    )
    assert above.buoyancy_n == 0.0 and above.wrench_b[2] == pytest.approx(6.0 * 9.80665)


def test_the_file_s_dolphin_floats_with_92_percent_of_its_volume_under_water() -> None:
    z = floating_depth_m(SIX)
    m = six_dof_model(SIX)
    t = joint_terms(np.zeros((1, 9)), np.zeros((1, 9)), m)
    r = restoring_wrench(z, np.array((0.0, 0.0, 1.0)), t.slices_at(0, m.restoring), m.restoring)
    assert r.buoyancy_n == pytest.approx(6.0 * 9.80665, rel=1e-6)
    assert 0.0 < z < 0.068  # the origin under water, the back above it


def test_a_planar_state_is_lifted_and_the_step_returns_a_six_dof_state() -> None:
    state = step(CONFIG.initial_state(), nominal_pwm_us(np.zeros(9)), 0.02, SIX)
    assert isinstance(state, SixDofState) and isinstance(state, PlantState)
    assert state.depth_m == pytest.approx(floating_depth_m(SIX), abs=1e-4)
    assert state.time_usec == 20_000
    assert state.eta.shape == (3,) and state.nu.shape == (3,)


def test_the_floor_stops_a_heavy_body() -> None:
    """Twice the file's mass: it sinks to the pool's floor, which holds it (a contact)."""
    heavy = replace(SIX, geometry=replace(SIX.geometry, mass_kg=12.0))
    state: PlantState = SixDofState.at((5.0, 1.0, 0.3))
    for _ in range(150):
        state = step(state, nominal_pwm_us(np.zeros(9)), 0.02, heavy)
    assert isinstance(state, SixDofState)
    assert 0.3 < state.depth_m < 0.45 - 0.06  # the hull's half height above the floor
    assert state.wall_contacts == 1 and state.in_contact
    assert abs(state.vertical_velocity_mps) < 1e-6


def test_at_rest_the_neutral_trim_holds_its_depth() -> None:
    row = rest_hold(CONFIG, seconds=6.0)
    assert row["depth_drift_mm_s"] < 1.0
    assert row["max_vertical_speed_mm_s"] < 1.0


def test_the_pitch_period_is_the_metacentric_one() -> None:
    row = pitch_period(CONFIG, seconds=14.0)
    assert row["bg_m"] == BALLAST_M and row["periods"] >= 2
    assert abs(row["error"]) < 0.05


def test_in_vacuum_the_centre_of_mass_stays_and_the_angular_momentum_at_zero() -> None:
    row = vacuum_momentum(CONFIG, GAIT, seconds=6.0)
    assert row["com_drift_m"] < 1e-3
    assert row["head_pitch_range_deg"] > 5.0 and row["head_yaw_range_deg"] > 5.0
    assert row["angular_momentum_max_kg_m2_s"] < 1e-3 * row["angular_momentum_scale_kg_m2_s"]


def test_with_the_pitch_joints_held_the_horizontal_motion_is_the_planar_model_s() -> None:
    row = planar_match(CONFIG, GAIT, seconds=8.0)
    assert row["distance_m"] > 0.1
    assert row["relative_error"] < 0.01


def test_straight_swimming_heaves_and_pitches_the_head() -> None:
    """The same whether the config handed in is the planar or the 6-DOF one."""
    row = swimming(SIX, GAIT, trimmed=True, seconds=12.0)
    assert row["heave_amplitude_mm"] > 1.0 and row["pitch_amplitude_deg"] > 1.0
    assert 0.5 < row["speed_ratio"] < 1.0  # it loses speed to the heave and pitch
    assert row == swimming(CONFIG, GAIT, trimmed=True, seconds=12.0)


def test_halving_the_substep_converges() -> None:
    row = substep_convergence(CONFIG, GAIT, seconds=4.0)
    assert row["halving_change_m"] < 1e-3
    assert row["second_halving_change_m"] < row["halving_change_m"]


def test_a_neutral_body_drifts_with_a_uniform_current() -> None:
    """At rest relative to the water in a 0.1 m/s north-east current: it drifts with it,
    feeling no force (ν_r = 0), at its depth and heading."""
    cfg = neutral_trim(
        replace(SIX, world=replace(SIX.world, walls=False, current_n_mps=(0.1, 0.1))), 0.01
    )
    psi = 0.6
    c, s = math.cos(psi), math.sin(psi)
    nu = (c * 0.1 + s * 0.1, -s * 0.1 + c * 0.1, 0.0, 0.0, 0.0, 0.0)  # the current in {b}
    state: PlantState = SixDofState.at((1.0, 1.0, 0.2), (0.0, 0.0, psi), nu)
    for _ in range(50):
        state = step(state, nominal_pwm_us(np.zeros(9)), 0.02, cfg)
    assert isinstance(state, SixDofState)
    np.testing.assert_allclose(state.position_n, (1.1, 1.1, 0.2), atol=1e-5)
    np.testing.assert_allclose(state.nu6, nu, atol=1e-6)
    assert state.roll_pitch_yaw_rad()[2] == pytest.approx(psi, abs=1e-6)
