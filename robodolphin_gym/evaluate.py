"""Scoring a policy on held-out missions, beside the fixed-Δ defaults (the examples use it).

A policy maps an observation to an action. ``score`` flies one episode per seed of
``seeds`` — ``reset(seed=s)`` draws the random path and the sensor noise, so seeds not used
in training are missions the policy has not seen — and reports each episode's tracking
RMSE (DESIGN.md's, the plant's true position against the path), whether it completed and
its return. ``HELD_OUT_SEEDS`` are the examples' evaluation missions; training there uses
seeds below 10 000.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt

Policy = Callable[[npt.NDArray[np.float32]], npt.NDArray[np.float32]]
HELD_OUT_SEEDS = tuple(range(10_000, 10_010))
PAPER_LOOKAHEADS_L = (1.5, 1.75, 2.0)  # the paper's grid; 1.75 is the firmware's default


@dataclass(frozen=True)
class EpisodeScore:
    seed: int
    rmse_m: float  # tracking error over the mission [m]
    completed: bool
    mission_s: float  # simulated mission time [s]
    episode_return: float


@dataclass(frozen=True)
class Scores:
    """One policy over a set of missions."""

    label: str
    episodes: tuple[EpisodeScore, ...]

    @property
    def rmse_m(self) -> float:
        """Mean of the episodes' RMSE [m]."""
        return float(np.mean([e.rmse_m for e in self.episodes]))

    @property
    def rmse_sd_m(self) -> float:
        """Their sample standard deviation [m]; NaN for fewer than two."""
        rmse = [e.rmse_m for e in self.episodes]
        return float(np.std(rmse, ddof=1)) if len(rmse) > 1 else math.nan

    @property
    def completed(self) -> int:
        return sum(e.completed for e in self.episodes)

    def summary(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "rmse_m_mean": self.rmse_m,
            "rmse_m_sd": self.rmse_sd_m,
            "completed": self.completed,
            "episodes": [asdict(e) for e in self.episodes],
        }


def fly(env: gym.Env[Any, Any], policy: Policy, seed: int) -> EpisodeScore:
    """One episode of ``policy`` from ``reset(seed=seed)``."""
    obs, info = env.reset(seed=seed)
    total = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += float(reward)
        if terminated or truncated:
            return EpisodeScore(
                seed, float(info["rmse_m"]), bool(info["completed"]),
                float(info["mission_s"]), total,
            )  # fmt: skip


def score(env: gym.Env[Any, Any], policy: Policy, label: str, seeds: Sequence[int]) -> Scores:
    return Scores(label, tuple(fly(env, policy, s) for s in seeds))


def fixed_lookahead(lookahead_L: float, n_actions: int = 1) -> Policy:
    """Hold Δ = ``lookahead_L`` [L] (and, for further action entries, nothing else
    is expected: PathFollow-v0 with its default single action)."""
    action = np.array([lookahead_L] * n_actions, dtype=np.float32)
    return lambda _obs: action


def defaults(env: gym.Env[Any, Any], seeds: Sequence[int]) -> list[Scores]:
    """The fixed-Δ defaults on ``seeds``: the paper's three look-aheads."""
    return [score(env, fixed_lookahead(d), f"fixed Δ = {d:g} L", seeds) for d in PAPER_LOOKAHEADS_L]


def table(rows: Sequence[Scores]) -> str:
    """A Markdown table of mean ± sd RMSE and completions."""
    lines = ["| policy | RMSE mean ± sd [m] | completed |", "|---|---|---|"]
    for row in rows:
        lines.append(
            f"| {row.label} | {row.rmse_m:.4f} ± {row.rmse_sd_m:.4f} "
            f"| {row.completed}/{len(row.episodes)} |"
        )
    return "\n".join(lines)


def write(path: Path, rows: Sequence[Scores], **extra: Any) -> None:
    body = {**extra, "held_out": [r.summary() for r in rows]}
    path.write_text(json.dumps(body, indent=1, default=float) + "\n")
