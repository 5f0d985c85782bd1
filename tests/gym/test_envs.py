"""The Gymnasium environments (robodolphin_gym): registered, correct by Gymnasium's own
checker, deterministic under a seed, flying the same run as ``run_inprocess``, drawn, and
vectorised. Every episode here is a few simulated seconds."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import robodolphin_gym
from robodolphin_gym.envs import GAIT_ACTIONS, GaitEnv, PathFollowEnv
from robodolphin_gym.observe import FIRMWARE_VIEW
from robodolphin_gym.render import BODY, MARGIN_PX, PIXELS_PER_M, WATER
from sitl_runner.run import RunSpec, run_inprocess

DEFAULT_LOOKAHEAD = np.array([1.75], dtype=np.float32)  # the firmware's LOS_DELTA_L default


def run_steps(env: gym.Env, actions: list[np.ndarray]) -> list[tuple]:
    out = []
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs.copy(), reward, terminated, truncated, info["tracking_error_m"]))
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize("env_id", robodolphin_gym.ENV_IDS)
def test_gymnasium_checker_passes(env_id: str) -> None:
    # Given either environment made by id, with frames; then Gymnasium's checker passes
    # (spaces, reset/step signatures, seeded-reset determinism, render).
    env = gym.make(env_id, render_mode="rgb_array", time_limit_s=5.0)
    check_env(env.unwrapped, skip_render_check=False)
    env.close()


def test_importing_the_package_registers_every_environment() -> None:
    # As Gymnasium 1.x packages do (it loads no plugin entry points): the import registers,
    # and registering again is a no-op.
    code = (
        "import gymnasium as gym; before = sorted(i for i in gym.registry if 'robodolphin' in i);"
        " import robodolphin_gym; robodolphin_gym.register_envs();"
        " print(before, sorted(i for i in gym.registry if i.startswith('robodolphin/')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"[] {sorted(robodolphin_gym.ENV_IDS)}"


@pytest.mark.parametrize(
    ("env_id", "cls", "width"),
    [("PathFollow-v0", "PathFollowEnv", 8), ("PathFollow-v1", "LookaheadEnv", 8)],
)
def test_made_by_module_prefixed_id_in_a_fresh_interpreter(env_id: str, cls: str, width: int):
    # Without importing the package first, the "module:id" form makes the environment.
    code = (
        f"import gymnasium as gym; e = gym.make('robodolphin_gym:robodolphin/{env_id}');"
        " print(type(e.unwrapped).__name__, e.observation_space.shape)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [cls, f"({width},)"]


def test_spaces_are_documented_boxes_with_units() -> None:
    env = PathFollowEnv(actions=("lookahead_L", "map_k", "amp_scale"))
    assert isinstance(env.observation_space, gym.spaces.Box)
    assert env.observation_space.shape == (len(FIRMWARE_VIEW),)
    assert [f.name for f in env.action_fields()] == ["lookahead_L", "map_k", "amp_scale"]
    assert env.action_fields()[0].unit == "L"
    assert GaitEnv().action_space.shape == (len(GAIT_ACTIONS),) == (14,)
    with pytest.raises(ValueError, match=r"0\.25–10 L"):
        PathFollowEnv(lookahead_range_L=(0.1, 3.0))  # outside LOS_DELTA_L's range
    with pytest.raises(ValueError, match="actions"):
        PathFollowEnv(actions=("map_k",))


def test_same_seed_same_first_observation_and_same_episode() -> None:
    # Given two environments reset with the same seed (random path, drawn sensor seed)
    rng = np.random.default_rng(5)
    actions = [rng.uniform(0.5, 4.0, 1).astype(np.float32) for _ in range(6)]
    first, second = PathFollowEnv(), PathFollowEnv()
    obs_a, info_a = first.reset(seed=11)
    obs_b, info_b = second.reset(seed=11)
    # then the first observations and, with the same actions, the episodes are identical
    np.testing.assert_array_equal(obs_a, obs_b)
    assert info_a["sensor_seed"] == info_b["sensor_seed"]
    steps_a, steps_b = run_steps(first, actions), run_steps(second, actions)
    for a, b in zip(steps_a, steps_b, strict=True):
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:] == b[1:]
    # and another seed is another episode (path and sensor noise)
    other = PathFollowEnv()
    _, info_c = other.reset(seed=12)
    assert info_c["sensor_seed"] != info_a["sensor_seed"]
    assert not np.array_equal(other.episode.path_xy, first.episode.path_xy)


def test_default_lookahead_flies_the_run_of_run_inprocess() -> None:
    # Given the paper's sine and sensor seed 3, holding the firmware's default Δ for 8 s
    env = PathFollowEnv(path="sine", sensor_seed=3, time_limit_s=8.0)
    env.reset(seed=0)
    while not run_steps(env, [DEFAULT_LOOKAHEAD])[-1][3]:
        pass
    # then the true track is the one dolphin-sitl run --inprocess flies, frame for frame
    run = run_inprocess(RunSpec(seed=3, timeout_s=9.0))
    truth = np.asarray(env.episode.sim.truth)
    started = env.episode.controller.mission_started_usec
    assert started is not None
    mission = truth[truth[:, 0] >= started][:, 1:3]
    assert len(mission) >= 8.0 * 50 and len(run.track_xy) > len(mission)
    np.testing.assert_array_equal(mission, run.track_xy[: len(mission)])
    np.testing.assert_array_equal(env.episode.path_xy, run.path_xy)


def test_truncated_at_the_time_limit_and_terminated_on_a_failsafe() -> None:
    env = PathFollowEnv(path="sine", sensor_seed=0, time_limit_s=2.0)
    env.reset(seed=0)
    steps = run_steps(env, [DEFAULT_LOOKAHEAD] * 10)
    assert [s[3] for s in steps] == [False, False, False, True]  # 4 × 0.5 s
    assert not any(s[2] for s in steps)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(DEFAULT_LOOKAHEAD)
    # A current across the pool carries the vehicle to the east wall: the fence's HOLD
    # ends the episode, charged for the time left.
    env = PathFollowEnv(path="sine", sensor_seed=0, current_n_mps=(0.0, 0.4), time_limit_s=60)
    env.reset(seed=0)
    steps = run_steps(env, [DEFAULT_LOOKAHEAD] * 60)
    _, reward, terminated, truncated, _ = steps[-1]
    assert terminated and not truncated
    assert env.episode.outcome().failsafe.startswith("fence")
    assert reward < -10.0 * (60 - env.episode.mission_s) + 1e-9


def test_rgb_array_draws_pool_path_and_body() -> None:
    env = PathFollowEnv(path="sine", sensor_seed=0, render_mode="rgb_array")
    env.reset(seed=0)
    run_steps(env, [DEFAULT_LOOKAHEAD] * 4)
    frame = env.render()
    assert frame is not None and frame.dtype == np.uint8
    assert frame.shape == (2 * MARGIN_PX + 96, 2 * MARGIN_PX + 720, 3)  # 15 × 2 m at 48 px/m

    def pixel(x_m: float, y_m: float) -> tuple[int, ...]:
        col, row = MARGIN_PX + x_m * PIXELS_PER_M, MARGIN_PX + y_m * PIXELS_PER_M
        return tuple(int(c) for c in frame[round(row), round(col)])

    _, x, y, _ = env.episode.sim.truth[-1]
    assert pixel(x, y) == BODY  # the body where the plant is
    assert pixel(14.0, 0.3) == WATER  # far from the vehicle: open water
    body = np.all(frame == BODY, axis=2)
    cols = np.nonzero(body.any(axis=0))[0]
    assert 25 <= cols.max() - cols.min() <= 40  # ≈ L = 0.758 m ≈ 36 px along the pool
    path_px = np.all(frame == (250, 250, 250), axis=2)
    assert path_px.sum() > 300  # the 10 m sine is drawn
    assert PathFollowEnv().render() is None  # no render mode: no frame


def test_async_vector_env_on_two_processes() -> None:
    # Given two copies in two processes, seeded 1 and 2
    envs = gym.vector.AsyncVectorEnv(
        [lambda: gym.make("robodolphin/PathFollow-v0", time_limit_s=5.0)] * 2
    )
    try:
        obs, _ = envs.reset(seed=[1, 2])
        assert obs.shape == (2, len(FIRMWARE_VIEW))
        for _ in range(3):
            obs, reward, _, _, _ = envs.step(np.full((2, 1), 1.75, dtype=np.float32))
    finally:
        envs.close()
    # then each is the episode a single environment flies with that seed
    single = PathFollowEnv(time_limit_s=5.0)
    single.reset(seed=2)
    last = run_steps(single, [DEFAULT_LOOKAHEAD] * 3)[-1]
    np.testing.assert_array_equal(obs[1], last[0])
    assert reward[1] == pytest.approx(last[1], rel=1e-12)


def test_gait_targets_drive_the_cpg() -> None:
    # Given Gait-v0: zero amplitudes and offsets leave the body still; the paper's tail
    # amplitudes make it swim (the firmware's own CPG and servo mapping in between)
    still = np.zeros(14, dtype=np.float32)
    swim = still.copy()
    swim[4:7] = np.radians([20.0, 40.0, 60.0])
    speeds = {}
    for name, action in (("still", still), ("swim", swim)):
        env = GaitEnv(path="sine", sensor_seed=0, time_limit_s=10.0)
        env.reset(seed=0)
        run_steps(env, [action] * 50)
        x0, y0 = env.episode.sim.truth[0][1:3]
        x1, y1 = env.episode.sim.truth[-1][1:3]
        speeds[name] = np.hypot(x1 - x0, y1 - y0) / env.episode.sim.sim_s
        joints = env.episode.report.joint_angles_rad[:7]
        if name == "still":
            assert np.allclose(joints, 0.0, atol=1e-3)
    assert speeds["still"] < 0.01 < 0.1 < speeds["swim"]


def test_plant_model_and_current_reach_the_plant() -> None:
    tracks = {}
    for label, kwargs in (
        ("full", {}),
        ("paper", {"plant_model": "paper"}),
        ("current", {"current_n_mps": (0.0, 0.1)}),
    ):
        env = PathFollowEnv(path="sine", sensor_seed=0, time_limit_s=3.0, **kwargs)
        env.reset(seed=0)
        run_steps(env, [DEFAULT_LOOKAHEAD] * 6)
        tracks[label] = np.asarray(env.episode.sim.truth)[:, 1:3]
        assert env.episode.sim.scenario.plant_model == kwargs.get("plant_model", "full")
    assert not np.allclose(tracks["full"], tracks["paper"])
    assert tracks["current"][-1, 1] > tracks["full"][-1, 1] + 0.05  # carried east


def test_evaluation_scores_a_policy_on_held_out_seeds() -> None:
    from robodolphin_gym.evaluate import fixed_lookahead, score, table

    env = PathFollowEnv(time_limit_s=2.0)
    scores = score(env, fixed_lookahead(1.75), "fixed", [10_000, 10_001])
    assert [e.seed for e in scores.episodes] == [10_000, 10_001]
    assert not any(e.completed for e in scores.episodes)  # 2 s is no whole mission
    assert all(0.0 <= e.rmse_m < 0.5 and e.mission_s == pytest.approx(2.0) for e in scores.episodes)
    assert "| fixed |" in table([scores]) and "0/2" in table([scores])


def test_docs_show_the_spaces_the_code_declares() -> None:
    from pathlib import Path

    from firmware_py.learned.observation import LOOKAHEAD_VIEW
    from robodolphin_gym.envs import AMP_SCALE, LOOKAHEAD, MAP_K
    from robodolphin_gym.observe import markdown
    from robodolphin_gym.residual import LookaheadEnv, MappingEnv

    doc = (Path(__file__).parents[2] / "docs" / "gym.md").read_text()
    v1 = (LookaheadEnv().action_fields(), LookaheadEnv(residual=False).action_fields())
    for fields in (FIRMWARE_VIEW, (LOOKAHEAD, MAP_K, AMP_SCALE), GAIT_ACTIONS, LOOKAHEAD_VIEW,
                   *v1, MappingEnv().action_fields()):  # fmt: skip
        assert markdown(fields) in doc
