"""The random missions stay inside the pool and the paper's envelope; the controller's
``command_gait`` hook replaces the mapping's targets only while it is set and checks them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_py import cpg
from firmware_py.frame import DOLPHIN
from robodolphin_gym.envs import PathFollowEnv
from robodolphin_gym.missions import PAPER_MAX_CURVATURE_PER_M, RANDOM_AMPLITUDE_M, path_points

N_BODY_JOINTS = DOLPHIN.n_gait


def curvature(points: np.ndarray) -> np.ndarray:
    """Turning angle per metre at each interior waypoint [1/m]."""
    d = np.diff(points, axis=0)
    course = np.arctan2(d[:, 1], d[:, 0])
    turn = np.angle(np.exp(1j * np.diff(course)))
    return turn / (0.5 * (np.hypot(*d[:-1].T) + np.hypot(*d[1:].T)))


@pytest.mark.parametrize("seed", range(40))
def test_random_paths_fit_the_pool_and_bend_no_more_than_the_paper(seed: int) -> None:
    # From the default start (1 m into the pool, on its centre line, facing north)
    points = path_points("random", 1.0, 1.0, 0.0, np.random.default_rng(seed), n_points=201)
    np.testing.assert_allclose(points[0], (1.0, 1.0))
    assert np.all((points[:, 0] > 0.5) & (points[:, 0] < 14.5))
    assert np.all(np.abs(points[:, 1] - 1.0) <= RANDOM_AMPLITUDE_M[1] + 1e-9)  # ≤ 0.5 m
    assert np.max(np.abs(curvature(points))) <= 1.05 * PAPER_MAX_CURVATURE_PER_M


def test_sine_is_the_papers_and_a_seed_draws_its_path() -> None:
    rng = np.random.default_rng(0)
    sine = path_points("sine", 1.0, 1.0, 0.0, rng)
    np.testing.assert_allclose(sine[-1], (11.0, 1.0), atol=1e-9)
    a = path_points("random", 1.0, 1.0, 0.0, np.random.default_rng(1))
    b = path_points("random", 1.0, 1.0, 0.0, np.random.default_rng(1))
    c = path_points("random", 1.0, 1.0, 0.0, np.random.default_rng(2))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    with pytest.raises(ValueError, match="path must be"):
        path_points("zigzag", 0.0, 0.0, 0.0, rng)


def test_command_gait_overrides_the_mapping_while_set() -> None:
    env = PathFollowEnv(path="sine", sensor_seed=0)
    env.reset(seed=0)
    episode = env.episode
    controller = episode.controller
    offset = np.zeros(N_BODY_JOINTS)
    offset[0] = math.radians(25.0)  # J1 yaw offset
    controller.command_gait(cpg.CpgCommand(np.zeros(N_BODY_JOINTS), offset))
    for _ in range(50):  # 1 s: the offset law (τ = 0.1 s) has settled
        episode.tick()
    angles = episode.report.joint_angles_rad
    assert angles[0] == pytest.approx(math.radians(25.0), abs=1e-3)
    assert np.allclose(angles[1:N_BODY_JOINTS], 0.0, atol=1e-3)  # no amplitude anywhere
    assert episode.report.guidance is not None  # guidance still runs
    controller.command_gait(None)  # the mapping's targets again: the fluke swings
    fluke = []
    for _ in range(100):
        episode.tick()
        fluke.append(episode.report.joint_angles_rad[6])
    assert max(np.abs(fluke)) > math.radians(20.0)
    bad = [
        (np.zeros(6), np.zeros(7), "shape"),
        (np.full(7, np.nan), np.zeros(7), "finite"),
        (np.full(7, -0.1), np.zeros(7), "≥ 0"),
    ]
    for amp, off, what in bad:
        with pytest.raises(ValueError, match=what):
            controller.command_gait(cpg.CpgCommand(amp, off))
