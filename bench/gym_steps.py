"""Learning throughput: steps per second of ``robodolphin/PathFollow-v1``, alone and with one
copy per core in ``gymnasium.vector.AsyncVectorEnv``, and where the vectorised time goes.

    gym_steps_per_s      one environment in this process: ``STEPS`` agent steps (0.5 s of
                         simulated time each, the default decision period) holding a = 0
                         (the firmware's default Δ), over several random missions, resets
                         included
    gym_vec_steps_per_s  environment steps per second summed over ``os.cpu_count()`` copies
                         in worker processes (worker start-up excluded, resets included)
    gym_vec_scaling      gym_vec_steps_per_s ÷ gym_steps_per_s (issue 29: ≥ 1.6 on 2 cores)
    gym_cpu_ms_per_step  CPU time of one environment step alone [ms]
    gym_vec_cpu_ms_per_step   the same inside a worker while every worker runs: more than
                         alone when the copies slow one another down (cores that share a
                         physical core or its caches), not when they wait for one another
    gym_vec_worker_busy  the workers' CPU time ÷ (workers × wall time): below 1 when they
                         wait — for each other at the batch's barrier, for the parent, or for
                         the machine's other work
    gym_vec_parent_cpu_ms_per_step   the parent's CPU per vector step (actions out, results
                         in, autoreset bookkeeping)

With these, the vectorised figure splits into its causes: scaling = copies × busy ×
(alone CPU ÷ vectorised CPU) (docs/performance.md, "Vector environments").
"""

from __future__ import annotations

import os
import time
from typing import Any

import gymnasium as gym
import numpy as np

import robodolphin_gym
from bench.common import Figures

ENV_ID = robodolphin_gym.PATH_FOLLOW_V1
STEPS = 400  # ≈ 2 random missions at 0.5 s per step
ZERO = np.zeros(1, dtype=np.float32)  # a = 0: the firmware's default look-ahead


class CpuClock(gym.Wrapper[Any, Any, Any, Any]):
    """The environment with its process's CPU time readable from the parent
    (``AsyncVectorEnv.call("cpu_s")``)."""

    def cpu_s(self) -> float:
        return time.process_time()


def _make() -> gym.Env[Any, Any]:
    return CpuClock(gym.make(ENV_ID))


def _single() -> dict[str, float]:
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(STEPS):
        _, _, terminated, truncated, _ = env.step(ZERO)
        if terminated or truncated:
            env.reset()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    env.close()
    return {"gym_steps_per_s": STEPS / wall, "gym_cpu_ms_per_step": 1e3 * cpu / STEPS}


def _vector(n_envs: int) -> dict[str, float]:
    envs = gym.vector.AsyncVectorEnv([_make] * n_envs)  # autoreset
    try:
        actions = np.zeros((n_envs, 1), dtype=np.float32)
        envs.reset(seed=list(range(n_envs)))
        workers0 = np.array(envs.call("cpu_s"))
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(STEPS):
            envs.step(actions)
        wall, parent = time.perf_counter() - t0, time.process_time() - c0
        workers = float(np.sum(np.array(envs.call("cpu_s")) - workers0))
    finally:
        envs.close()
    return {
        "gym_vec_steps_per_s": STEPS * n_envs / wall,
        "gym_vec_cpu_ms_per_step": 1e3 * workers / (STEPS * n_envs),
        "gym_vec_worker_busy": workers / (n_envs * wall),
        "gym_vec_parent_cpu_ms_per_step": 1e3 * parent / STEPS,
    }


def measure(repeat: int) -> Figures:
    figures = Figures()
    n_envs = os.cpu_count() or 1
    rows = []
    for _ in range(repeat):
        row = {**_single(), **_vector(n_envs)}
        row["gym_vec_scaling"] = row["gym_vec_steps_per_s"] / row["gym_steps_per_s"]
        rows.append(row)
    figures.add_repeats(rows)
    return figures
