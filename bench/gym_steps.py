"""Learning throughput: steps per second of ``robodolphin/PathFollow-v0``, alone and with one
copy per core in ``gymnasium.vector.AsyncVectorEnv``.

    gym_steps_per_s      one environment in this process: ``STEPS`` agent steps (0.5 s of
                         simulated time each, the default decision period) holding the
                         default Δ, over several random missions, resets included
    gym_vec_steps_per_s  environment steps per second summed over ``os.cpu_count()`` copies
                         in worker processes (worker start-up excluded, resets included)
"""

from __future__ import annotations

import os
import time

import gymnasium as gym
import numpy as np

import robodolphin_gym  # registers the environments
from bench.common import Figures

ENV_ID = robodolphin_gym.ENV_IDS[0]
STEPS = 400  # ≈ 2 random missions at 0.5 s per step
DEFAULT_LOOKAHEAD_L = 1.75


def _single() -> float:
    env = gym.make(ENV_ID)
    action = np.array([DEFAULT_LOOKAHEAD_L], dtype=np.float32)
    t0 = time.perf_counter()
    env.reset(seed=0)
    for _ in range(STEPS):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    wall = time.perf_counter() - t0
    env.close()
    return STEPS / wall


def _vector(n_envs: int) -> float:
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make(ENV_ID)] * n_envs)  # autoreset
    try:
        actions = np.full((n_envs, 1), DEFAULT_LOOKAHEAD_L, dtype=np.float32)
        envs.reset(seed=list(range(n_envs)))
        t0 = time.perf_counter()
        for _ in range(STEPS):
            envs.step(actions)
        wall = time.perf_counter() - t0
    finally:
        envs.close()
    return STEPS * n_envs / wall


def measure(repeat: int) -> Figures:
    figures = Figures()
    n_envs = os.cpu_count() or 1
    figures.add(
        "gym_steps_per_s", [_single() for _ in range(repeat)], "PathFollow-v0, 0.5 s per step"
    )
    figures.add(
        "gym_vec_steps_per_s",
        [_vector(n_envs) for _ in range(repeat)],
        f"AsyncVectorEnv, {n_envs} copies (one per core), summed",
    )
    return figures
