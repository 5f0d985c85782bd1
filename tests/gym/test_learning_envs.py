"""PathFollow-v1 (robodolphin_gym.residual): actions in [−1, 1], a residual whose 0 is the
controller as configured frame for frame, the firmware's own observation, a dense reward of
order 1 per step with a bounded failsafe cost — and a policy trained on it flies the same in
the firmware (LOS_DELTA_MODE = 2) as in the environment."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from firmware_py.body import BODY_LENGTH_M
from firmware_py.learned.mlp import load_policy, save_policy
from firmware_py.learned.observation import LOOKAHEAD_VIEW, field_names
from robodolphin_gym.residual import DenseReward, LookaheadEnv
from sitl_runner.run import RunSpec, run_inprocess

ZERO = np.zeros(1, dtype=np.float32)


def fly(env: LookaheadEnv, policy, steps: int = 10_000) -> list[tuple]:
    obs, _ = env.observe(env.episode), None
    out = []
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        out.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            break
    return out


def mission_track(env: LookaheadEnv) -> np.ndarray:
    truth = np.asarray(env.episode.sim.truth)
    started = env.episode.controller.mission_started_usec
    assert started is not None
    return truth[truth[:, 0] >= started][:, 1:3]


@pytest.mark.parametrize("params", [(), (("LOS_DELTA_MODE", 1.0),)], ids=["fixed", "adaptive"])
def test_action_zero_is_the_configured_controller_frame_for_frame(params) -> None:
    # Given PathFollow-v1 on the paper's sine, sensor seed 3, holding a = 0 for 8 s
    env = LookaheadEnv(path="sine", sensor_seed=3, time_limit_s=8.0, params=params)
    env.reset(seed=0)
    fly(env, lambda _obs: ZERO)
    # then the true track is dolphin-sitl run --inprocess's with the same law, frame for frame
    run = run_inprocess(RunSpec(seed=3, timeout_s=9.0, params=params))
    track = mission_track(env)
    assert len(track) >= 8.0 * 50 and len(run.track_xy) > len(track)
    np.testing.assert_array_equal(track, run.track_xy[: len(track)])
    guidance = env.episode.report.guidance
    assert guidance is not None
    if not params:
        assert guidance.lookahead_m == 1.75 * BODY_LENGTH_M  # the fixed default, exactly


def test_actions_span_a_factor_of_the_ratio_or_the_range() -> None:
    seen = {}
    for label, kwargs, action in (
        ("up", {}, 1.0), ("down", {}, -1.0),
        ("abs_low", {"residual": False}, -1.0), ("abs_high", {"residual": False}, 1.0),
    ):  # fmt: skip
        env = LookaheadEnv(path="sine", sensor_seed=0, time_limit_s=2.0, **kwargs)
        env.reset(seed=0)
        fly(env, lambda _obs, a=action: np.array([a], dtype=np.float32), steps=2)
        guidance = env.episode.report.guidance
        assert guidance is not None
        seen[label] = guidance.lookahead_m / BODY_LENGTH_M
    assert seen["up"] == pytest.approx(1.75 * 3.0) and seen["down"] == pytest.approx(1.75 / 3.0)
    assert seen["abs_low"] == pytest.approx(0.5) and seen["abs_high"] == pytest.approx(4.0)
    assert LookaheadEnv().action_space.low[0] == -1.0 and LookaheadEnv().action_space.high[0] == 1.0


def test_observation_is_the_firmware_view_in_body_lengths() -> None:
    env = LookaheadEnv(path="sine", sensor_seed=0, time_limit_s=10.0)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.shape == (len(LOOKAHEAD_VIEW),) and obs.dtype == np.float32
    steps = fly(env, lambda _obs: ZERO, steps=12)
    obs = steps[-1][0]
    names = field_names(LOOKAHEAD_VIEW)
    guidance = env.episode.guidance
    assert guidance is not None
    assert obs[names.index("cross_track_L")] == pytest.approx(
        guidance.cross_track_m / BODY_LENGTH_M, rel=1e-6
    )
    assert 0.1 < obs[names.index("speed_Lps")] < 1.0  # swimming: 0.1–0.3 m/s
    # the paper's sine bends at most A(2πN/L)² = 1.78 1/m, 1.35 1/L
    curvatures = [obs[names.index(n)] for n in names if n.startswith("curvature")]
    assert len(curvatures) == 3 and all(abs(k) < 2.0 for k in curvatures)
    assert any(abs(k) > 0.05 for k in curvatures)


def test_reward_is_of_order_one_per_step_and_a_failsafe_costs_a_bounded_amount() -> None:
    env = LookaheadEnv(path="random", time_limit_s=30.0)
    env.reset(seed=10)
    rewards = [s[1] for s in fly(env, lambda _obs: ZERO)]
    assert len(rewards) == 60 and all(r <= 0.0 for r in rewards)
    assert 0.02 < -float(np.mean(rewards)) < 3.0
    # a current across the pool: the fence's HOLD ends the episode, charged at most the cap
    env = LookaheadEnv(path="sine", sensor_seed=0, current_n_mps=(0.0, 0.4), time_limit_s=60)
    env.reset(seed=0)
    steps = fly(env, lambda _obs: ZERO)
    _, reward, terminated, truncated, info = steps[-1]
    assert terminated and not truncated and info["failsafe"].startswith("fence")
    cap = DenseReward().failsafe_cost_max
    assert -cap - 25.0 <= reward < -cap + 1e-9  # the step's own cost plus the bounded charge


def random_policy_file(path: Path, seed: int = 0, squash: str = "clip") -> Path:
    """A small policy with random weights in the firmware's format (no torch needed)."""
    rng = np.random.default_rng(seed)
    sizes = [len(LOOKAHEAD_VIEW), 16, 16, 1]
    weights = [rng.normal(0, 0.5, (o, i)) for i, o in itertools.pairwise(sizes)]
    biases = [rng.normal(0, 0.1, o) for o in sizes[1:]]
    meta = {
        "kind": "lookahead", "action": "residual", "base_L": 1.75, "ratio": 3.0,
        "decision_period_s": 0.5, "observation": list(field_names(LOOKAHEAD_VIEW)),
        "activation": "tanh", "squash": squash, "obs_clip": 10.0, "obs_epsilon": 1e-8,
        "training": {"what": "random weights, for tests"},
    }  # fmt: skip
    mean = rng.normal(0, 0.1, len(LOOKAHEAD_VIEW))
    var = rng.uniform(0.05, 2.0, len(LOOKAHEAD_VIEW))
    save_policy(path, weights, biases, mean, var, meta)
    return path


def test_the_firmware_flies_a_policy_as_the_environment_does(tmp_path: Path) -> None:
    # Given a policy file, driven from outside through PathFollow-v1 (its act() on each
    # observation) and flown by the firmware itself (LOS_DELTA_MODE = 2) on the same mission
    policy = load_policy(random_policy_file(tmp_path / "lookahead-policy.npz"))
    env = LookaheadEnv(path="sine", sensor_seed=5, time_limit_s=12.0)
    env.reset(seed=0)
    actions = []

    def agent(obs: np.ndarray) -> np.ndarray:
        actions.append(float(policy.act(obs)[0]))
        return np.array([actions[-1]], dtype=np.float32)

    fly(env, agent)
    assert max(actions) - min(actions) > 0.2  # the policy does change Δ
    file = tmp_path / "lookahead-policy.npz"
    run = run_inprocess(RunSpec(seed=5, timeout_s=13.0, policy_file=file))
    # then both fly the same track, frame for frame
    track = mission_track(env)
    assert len(track) >= 12.0 * 50
    np.testing.assert_array_equal(track, run.track_xy[: len(track)])
    assert not math.isnan(run.rmse_m)


def test_mapping_env_residual_zero_is_the_papers_mapping_and_actions_act() -> None:
    from robodolphin_gym.residual import MappingEnv

    # a = 0: the configured mapping (eq. 14–15), frame for frame
    env = MappingEnv(path="sine", sensor_seed=3, time_limit_s=6.0)
    env.reset(seed=0)
    assert env.action_space.shape == (2,) and env.decision_period_s == 0.2
    fly(env, lambda _obs: np.zeros(2, dtype=np.float32))
    run = run_inprocess(RunSpec(seed=3, timeout_s=7.0))
    track = mission_track(env)
    np.testing.assert_array_equal(track, run.track_xy[: len(track)])
    # a full starboard offset bends the body's yaw joints to their limit; no fluke stills it
    env = MappingEnv(path="sine", sensor_seed=3, time_limit_s=4.0, offset_scale=2.0, gain_scale=1.0)
    env.reset(seed=0)
    fly(env, lambda _obs: np.array([1.0, -1.0], dtype=np.float32), steps=10)
    angles = env.episode.report.joint_angles_rad
    x_max = np.radians(41.0)
    assert angles[0] > 0.9 * x_max  # J1 offset at +X1 (the CPG's amplitude there is 0)
    assert all(abs(angles[j]) < 0.05 for j in (4, 5, 6))  # flukes still: amplitude 0
