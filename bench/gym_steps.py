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
    gym_vec_barrier      Σ over vector steps of the workers' mean CPU for that step ÷ Σ of
                         their largest: how much of the batch's time the faster copies wait
                         at the barrier for the slowest (a reset costs several steps), from
                         each worker's own CPU per step; 1 when every copy's step costs the
                         same. CPU, not wall time: the machine's other work moves it little

    gym_vec_yardstick    the same scaling for a job with nothing to share: a loop of pure
                         Python arithmetic, one copy in a process alone and then one per
                         core at once (wall ÷ wall), measured right after the vector run:
                         what the machine gives a perfectly parallel job at that moment (≈
                         copies when idle; on a shared machine less). gym_vec_scaling near
                         it means the load, not the environments, set the figure

With these, the vectorised figure splits into its causes: scaling = copies × busy ×
(alone CPU ÷ vectorised CPU) (docs/performance.md, "Vector environments"), and busy is at
most ``gym_vec_barrier`` when nothing else runs.
"""

from __future__ import annotations

import multiprocessing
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
    (``AsyncVectorEnv.call("cpu_s")``), and the CPU of each call the vector env makes of it
    (``call("step_cpu_s")``: a step, or the reset that autoreset puts in a step's place)."""

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        self.calls_cpu_s: list[float] = []

    def cpu_s(self) -> float:
        return time.process_time()

    def step_cpu_s(self) -> list[float]:
        return self.calls_cpu_s

    def step(self, action: Any) -> Any:
        c0 = time.process_time()
        out = super().step(action)
        self.calls_cpu_s.append(time.process_time() - c0)
        return out

    def reset(self, **kwargs: Any) -> Any:
        c0 = time.process_time()
        out = super().reset(**kwargs)
        if self.calls_cpu_s or kwargs.get("seed") is None:  # autoreset: a step's turn
            self.calls_cpu_s.append(time.process_time() - c0)
        return out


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
        calls0 = [len(c) for c in envs.call("step_cpu_s")]
        workers0 = np.array(envs.call("cpu_s"))
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(STEPS):
            envs.step(actions)
        wall, parent = time.perf_counter() - t0, time.process_time() - c0
        workers = float(np.sum(np.array(envs.call("cpu_s")) - workers0))
        per_call = np.array([c[k:] for c, k in zip(envs.call("step_cpu_s"), calls0, strict=True)])
    finally:
        envs.close()
    return {
        "gym_vec_barrier": float(per_call.mean(axis=0).sum() / per_call.max(axis=0).sum()),
        "gym_vec_steps_per_s": STEPS * n_envs / wall,
        "gym_vec_cpu_ms_per_step": 1e3 * workers / (STEPS * n_envs),
        "gym_vec_worker_busy": workers / (n_envs * wall),
        "gym_vec_parent_cpu_ms_per_step": 1e3 * parent / STEPS,
    }


YARDSTICK_LOOP = 3_000_000  # iterations: ≈ 0.5 s of one core


def _spin() -> None:
    sum(i * i for i in range(YARDSTICK_LOOP))


def _yardstick(n_copies: int, pairs: int = 3) -> float:
    """n_copies × (wall of one copy alone) ÷ (wall of n_copies at once), each copy a
    forked process running `_spin`; the median of ``pairs`` alternating pairs."""
    ctx = multiprocessing.get_context("fork")

    def wall(n: int) -> float:
        procs = [ctx.Process(target=_spin) for _ in range(n)]
        t0 = time.perf_counter()
        for p in procs:
            p.start()
        for p in procs:
            p.join()
        return time.perf_counter() - t0

    return float(np.median([n_copies * wall(1) / wall(n_copies) for _ in range(pairs)]))


def measure(repeat: int) -> Figures:
    figures = Figures()
    n_envs = os.cpu_count() or 1
    rows = []
    for _ in range(repeat):
        row = {**_single(), **_vector(n_envs), "gym_vec_yardstick": _yardstick(n_envs)}
        row["gym_vec_scaling"] = row["gym_vec_steps_per_s"] / row["gym_steps_per_s"]
        rows.append(row)
    figures.add_repeats(rows)
    return figures
