"""Train stable-baselines3 PPO on robodolphin/PathFollow-v0: a look-ahead policy learned on
the controller that flies the robot.

Needs the optional extra: ``pip install -e '.[rl]'`` (stable-baselines3, which brings
torch; for a CPU-only torch, ``pip install torch --index-url
https://download.pytorch.org/whl/cpu`` first).

Every ``--decision-period`` (0.5 s of simulated time by default) the policy sets Δ/L from
what the firmware knows (FIRMWARE_VIEW); training flies random missions on ``--envs``
worker processes (SubprocVecEnv, one per core). Actions are rescaled to [−1, 1] and
observations divided by their bounds, as PPO's Gaussian policy expects; the environment's
own reward is used unchanged. The trained policy (deterministic) is then flown on held-out
missions (reset seeds 10 000–10 009) beside the fixed-Δ defaults (the paper's 1.5, 1.75,
2 L).

    python examples/train_ppo.py --out results/gym-ppo --timesteps 30000 [--train-budget-s 600]

Writes ``learning_curve.png`` (training episodes' return and tracking RMSE against
environment steps), ``ppo_pathfollow.zip`` (the policy), ``results.json`` and
``results.md`` (the held-out table) in ``--out``.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import matplotlib
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv

import robodolphin_gym  # registers the environments
from robodolphin_gym.evaluate import HELD_OUT_SEEDS, defaults, score, table, write

matplotlib.use("Agg")
import matplotlib.pyplot as plt

ENV_ID = robodolphin_gym.ENV_IDS[0]


def wrapped(**env_kwargs: Any) -> gym.Env[Any, Any]:
    """PathFollow-v0 with actions in [−1, 1] and observations divided by their bounds."""
    env = gym.make(ENV_ID, **env_kwargs)
    env = gym.wrappers.RescaleAction(env, -1.0, 1.0)
    space = env.observation_space
    assert isinstance(space, gym.spaces.Box)
    scale = np.maximum(np.abs(space.low), np.abs(space.high)).astype(np.float32)
    unit = gym.spaces.Box(space.low / scale, space.high / scale, dtype=np.float32)
    return gym.wrappers.TransformObservation(env, lambda obs: obs / scale, unit)


class Curve(BaseCallback):
    """Each finished training episode: (environment steps, return, RMSE, completed); stops
    training once ``deadline`` (a ``time.perf_counter()`` value) has passed."""

    def __init__(self, deadline: float = math.inf) -> None:
        super().__init__()
        self.rows: list[tuple[int, float, float, bool]] = []
        self.deadline = deadline

    def _on_step(self) -> bool:
        for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
            if done and "episode" in info:
                self.rows.append(
                    (self.num_timesteps, float(info["episode"]["r"]), float(info["rmse_m"]),
                     bool(info["completed"]))
                )  # fmt: skip
        return time.perf_counter() < self.deadline


def plot(rows: list[tuple[int, float, float, bool]], path: Path, default_rmse: float) -> None:
    steps, returns, rmse, _ = (np.array(c) for c in zip(*rows, strict=True))
    window = max(1, len(rows) // 10)
    smooth = np.ones(window) / window
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
    top.plot(steps, returns, ".", ms=3, alpha=0.5)
    if len(rows) >= window:
        top.plot(steps[window - 1 :], np.convolve(returns, smooth, "valid"), "-")
    top.set_ylabel("episode return")
    bottom.plot(steps, rmse, ".", ms=3, alpha=0.5, label="training episode")
    if len(rows) >= window:
        bottom.plot(steps[window - 1 :], np.convolve(rmse, smooth, "valid"), "-",
                    label=f"mean of {window}")  # fmt: skip
    bottom.axhline(default_rmse, color="k", ls="--", lw=1, label="fixed 1.75 L, held-out")
    bottom.set_ylabel("tracking RMSE [m]")
    bottom.set_xlabel("environment steps (0.5 s each)")
    bottom.legend(fontsize=8)
    top.set_title("PPO on PathFollow-v0 (random missions)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results/gym-ppo"))
    parser.add_argument("--timesteps", type=int, default=30_000)
    parser.add_argument("--envs", type=int, default=2, help="worker processes")
    parser.add_argument("--held-out", type=int, default=len(HELD_OUT_SEEDS))
    parser.add_argument("--plant-model", default="full", choices=("full", "paper"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--train-budget-s", type=float, default=math.inf, help="stop training after this wall time"
    )
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)  # the cores are for the simulators
    env_kwargs = {"plant_model": args.plant_model}
    t0 = time.perf_counter()
    venv = make_vec_env(
        lambda: wrapped(**env_kwargs), n_envs=args.envs, seed=args.seed,
        vec_env_cls=SubprocVecEnv,
    )  # fmt: skip
    model = PPO(
        "MlpPolicy", venv, n_steps=256, batch_size=128, n_epochs=10, gamma=0.99,
        learning_rate=3e-4, policy_kwargs={"net_arch": [64, 64], "log_std_init": -1.0},
        seed=args.seed, verbose=0,
    )  # fmt: skip
    curve = Curve(deadline=t0 + args.train_budget_s)
    model.learn(total_timesteps=args.timesteps, callback=curve)
    venv.close()
    train_s = time.perf_counter() - t0
    model.save(args.out / "ppo_pathfollow.zip")
    trained = model.num_timesteps
    print(f"trained {trained} steps, {len(curve.rows)} episodes in {train_s:.0f} s")

    seeds = HELD_OUT_SEEDS[: args.held_out]
    eval_env = wrapped(**env_kwargs)
    ppo = score(eval_env, lambda obs: model.predict(obs, deterministic=True)[0], "PPO", seeds)
    rows = [ppo, *defaults(gym.make(ENV_ID, **env_kwargs), seeds)]
    plot(curve.rows, args.out / "learning_curve.png", rows[2].rmse_m)
    wall_s = time.perf_counter() - t0
    text = table(rows)
    print(text)
    (args.out / "results.md").write_text(text + "\n")
    write(
        args.out / "results.json", rows,
        timesteps=trained, timesteps_asked=args.timesteps, envs=args.envs,
        plant_model=args.plant_model,
        train_wall_s=train_s, wall_s=wall_s, training_episodes=curve.rows,
    )  # fmt: skip
    print(f"wrote {args.out} in {wall_s:.0f} s")


if __name__ == "__main__":
    main()
