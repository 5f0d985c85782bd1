"""dolphin-sitl learn (robodolphin_gym.train) and the export to the firmware's weight file,
live against stable-baselines3 — skipped where the ``rl`` extra is not installed (make test
does not need torch: tests/firmware/test_learned.py holds the firmware to a recorded
fixture instead)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from firmware_py.learned.mlp import load_policy
from robodolphin_gym.export import export, predict_reference
from robodolphin_gym.residual import LookaheadEnv

sb3 = pytest.importorskip("stable_baselines3")


@pytest.mark.parametrize("algo", ["PPO", "SAC"])
def test_the_exported_mlp_is_sb3s_deterministic_predict(tmp_path: Path, algo: str) -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = VecNormalize(DummyVecEnv([lambda: LookaheadEnv(time_limit_s=3.0)]), gamma=0.98)
    rng = np.random.default_rng(1)
    space = venv.observation_space
    observations = rng.uniform(space.low * 0.3, space.high * 0.3, (200, space.shape[0]))
    observations = observations.astype(np.float32)
    venv.obs_rms.update(observations)  # statistics as training would leave them
    cls = getattr(sb3, algo)
    model = cls("MlpPolicy", venv, seed=3, device="cpu", policy_kwargs={"net_arch": [32, 32]})
    config = {"residual": True, "residual_ratio": 3.0, "params": (("LOS_DELTA_L", 0.8),)}
    path = export(model, venv, config, tmp_path / "p.npz", {"test": True})
    policy = load_policy(path)
    assert policy.meta["base_L"] == 0.8 and policy.meta["squash"] == (
        "tanh" if algo == "SAC" else "clip"
    )
    ours = np.array([policy.act(obs) for obs in observations])
    theirs = predict_reference(model, venv, observations)
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-6)
    assert float(np.ptp(theirs)) > 1e-2


def test_learn_trains_checkpoints_resumes_and_exports(tmp_path: Path) -> None:
    out = tmp_path / "run"
    base = [
        sys.executable, "-m", "sitl_runner.cli", "learn", "--algo", "ppo", "--out", str(out),
        "--time-limit", "4", "--hp", "n_steps=32", "--hp", "batch_size=32",
        "--hp", "n_epochs=1", "--checkpoint-every", "64", "--no-progress", "--seed", "5",
    ]  # fmt: skip
    first = subprocess.run(
        [*base, "--timesteps", "64"], capture_output=True, text=True, timeout=600
    )
    assert first.returncode == 0, first.stdout + first.stderr
    assert (out / "checkpoints" / "ppo_64_steps.zip").exists()
    again = subprocess.run(
        [*base, "--timesteps", "128", "--resume"], capture_output=True, text=True, timeout=600
    )
    assert again.returncode == 0, again.stdout + again.stderr
    assert "resuming from ppo_64_steps.zip (64 steps)" in again.stdout
    run = json.loads((out / "run.json").read_text())
    assert run["steps"] == 128 and run["steps_this_run"] == 64 and run["envs"] >= 1
    assert run["steps_per_s"] > 0 and run["policy_bytes"] < 50_000
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    steps = [int(r["steps"]) for r in rows]  # 8-step episodes of both runs, appended
    assert len(rows) >= 128 // 8 - 2 and min(steps) <= 64 < max(steps)
    assert (out / "learning_curve.png").stat().st_size > 5_000
    fixture = np.load(out / "predict-fixture.npz")
    policy = load_policy(out / "lookahead-policy.npz")
    ours = np.array([policy.act(o) for o in fixture["observations"]])
    np.testing.assert_allclose(ours, fixture["actions"], rtol=0, atol=1e-6)
    missing = subprocess.run(
        [*base, "--resume", "--out", str(tmp_path / "none")], capture_output=True, text=True,
        timeout=600,
    )  # fmt: skip
    assert missing.returncode == 2 and "no checkpoint" in missing.stderr
