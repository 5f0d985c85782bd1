"""Judged against the baselines: the look-ahead policies on held-out random missions, paired.

    python -m robodolphin_gym.compare --out DIR [--held-out 20] [--jobs 0]
        [--fixed 0.375,0.5,0.75,1,1.75] [--adaptive DMIN,DMAX,GAMMA | --tune-adaptive]
        [--policy NAME=FILE.npz ...]

Every configuration flies the same missions: reset seeds 10 000, 10 001, … of PathFollow-v1
(random path, sensor noise drawn from the seed; full plant, EKF on noisy sensors), so that
the comparisons are paired (``sitl_runner.comparisons``: the mean of the per-mission
relative RMSE differences with a 95 % percentile-bootstrap interval). The configurations:

* fixed Δ/L — a grid (``--fixed``); the best of it on these missions is the baseline every
  other row is compared with (picked on the held-out missions themselves: a baseline at
  least as strong as one picked on training missions);
* the adaptive look-ahead of Lekkas & Fossen (``LOS_DELTA_MODE`` 1) — its three
  parameters given, or (``--tune-adaptive``) the best of a grid on training missions
  (reset seeds 0 … ``--tune-missions`` − 1);
* the Optuna curvature schedule of docs/gym.md, Δ/L = 0.860 − 0.472·|κ_far| clipped to
  [0.5, 4] L (on PathFollow-v0, whose observation it reads; the same missions);
* each ``--policy NAME=FILE``: a learned look-ahead as the firmware flies it (the weight
  file's MLP on the firmware's observation; tests/gym/test_learning_envs.py shows that is the
  firmware's own flight, frame for frame).

Missions run in parallel on ``--jobs`` processes (0: one per core). Writes
``comparison.json`` (every mission's RMSE and completion) and ``comparison.md`` in ``DIR``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from sitl_runner.comparisons import PairedDifference, paired_difference

HELD_OUT_START = 10_000
OPTUNA_SCHEDULE = (0.860, -0.472)  # docs/gym.md: Δ₀ [L], g [L·m] on |κ_far| [1/m]
# Lekkas & Fossen's three parameters: Δmin, Δmax [L] about the best fixed Δ (≈ 0.5 L), and
# γ_Δ [1/L²] such that the law adapts at the cross-track errors seen (0.05–0.2 L)
ADAPTIVE_GRID = {
    "LOS_DMIN_L": (0.375, 0.5),
    "LOS_DMAX_L": (0.75, 1.25),
    "LOS_DGAMMA": (25.0, 100.0),
}


@dataclass(frozen=True)
class Config:
    """One row of the comparison: what flies, and with which firmware parameters."""

    label: str
    kind: str  # "law" (the firmware's own look-ahead law), "optuna", "policy"
    params: tuple[tuple[str, float], ...] = ()
    policy_file: str = ""
    time_limit_s: float = 150.0  # the mission's time limit (tests shorten it) [s]


def fly_one(config: Config, seed: int) -> tuple[float, bool]:
    """One mission of ``config`` from reset seed ``seed``: (RMSE [m], completed)."""
    from firmware_py.learned.mlp import load_policy
    from robodolphin_gym.envs import PathFollowEnv
    from robodolphin_gym.observe import FIRMWARE_VIEW
    from robodolphin_gym.residual import LookaheadEnv

    if config.kind == "optuna":
        env: Any = PathFollowEnv(time_limit_s=config.time_limit_s)
        far = [f.name for f in FIRMWARE_VIEW].index("curvature_far_per_m")
        base, gain = OPTUNA_SCHEDULE

        def act(obs: np.ndarray) -> np.ndarray:
            delta = min(max(base + gain * abs(float(obs[far])), 0.5), 4.0)
            return np.array([delta], dtype=np.float32)
    else:
        params = config.params
        if config.kind == "policy":
            policy = load_policy(Path(config.policy_file))
            params = (("LOS_DELTA_L", float(policy.meta["base_L"])),)
            residual = policy.meta["action"] == "residual"
            env = LookaheadEnv(
                params=params, residual=residual, time_limit_s=config.time_limit_s,
                **({"residual_ratio": float(policy.meta["ratio"])} if residual else
                   {"lookahead_range_L": (policy.meta["low_L"], policy.meta["high_L"])}),
            )  # fmt: skip
            act = policy.act
        else:
            env = LookaheadEnv(params=params, time_limit_s=config.time_limit_s)
            zero = np.zeros(1, dtype=np.float32)

            def act(obs: np.ndarray) -> np.ndarray:
                return zero

    obs, info = env.reset(seed=seed)
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        if terminated or truncated:
            return float(info["rmse_m"]), bool(info["completed"])


def run_all(configs: Sequence[Config], seeds: Sequence[int], jobs: int) -> dict[str, Any]:
    """Every (configuration, mission); {label: {seed: (rmse, completed)}}."""
    tasks = list(itertools.product(configs, seeds))
    out: dict[str, dict[int, tuple[float, bool]]] = {c.label: {} for c in configs}
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = [(c, s, pool.submit(fly_one, c, s)) for c, s in tasks]
        for i, (config, seed, future) in enumerate(futures, 1):
            out[config.label][seed] = future.result()
            print(f"  [{i}/{len(tasks)}] {config.label} seed {seed}: RMSE "
                  f"{out[config.label][seed][0]:.4f} m", flush=True)  # fmt: skip
    return out


def mean_rmse(results: dict[int, tuple[float, bool]]) -> float:
    return float(np.mean([r for r, _ in results.values()]))


def tune_adaptive(seeds: Sequence[int], jobs: int) -> tuple[Config, dict[str, float]]:
    """The best of ``ADAPTIVE_GRID`` (Δmin < Δmax) on the training missions ``seeds``."""
    grid = [
        dict(zip(ADAPTIVE_GRID, values, strict=True))
        for values in itertools.product(*ADAPTIVE_GRID.values())
    ]
    grid = [g for g in grid if g["LOS_DMIN_L"] < g["LOS_DMAX_L"]]
    configs = [Config(f"adaptive {g}", "law", (("LOS_DELTA_MODE", 1.0), *g.items())) for g in grid]
    results = run_all(configs, seeds, jobs)
    scores = {c.label: mean_rmse(results[c.label]) for c in configs}
    best = min(configs, key=lambda c: scores[c.label])
    return best, scores


def parse_floats(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split(",") if v.strip())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m robodolphin_gym.compare",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--held-out", type=int, default=20, help="missions: seeds 10 000 …")
    p.add_argument("--jobs", type=int, default=0, help="processes; 0 = one per core")
    p.add_argument("--fixed", type=parse_floats, default=(0.375, 0.5, 0.75, 1.0, 1.75))
    group = p.add_mutually_exclusive_group()
    group.add_argument("--adaptive", type=parse_floats, metavar="DMIN,DMAX,GAMMA")
    group.add_argument("--tune-adaptive", action="store_true")
    p.add_argument("--tune-missions", type=int, default=3, help="training missions to tune on")
    p.add_argument("--no-optuna", action="store_true", help="leave out the Optuna schedule")
    p.add_argument("--policy", action="append", default=[], metavar="NAME=FILE.npz")
    p.add_argument("--time-limit", type=float, default=150.0, help="mission time limit [s]")
    args = p.parse_args(argv)
    jobs = args.jobs or os.cpu_count() or 1
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    configs = [Config(f"fixed Δ = {d:g} L", "law", (("LOS_DELTA_L", d),)) for d in args.fixed]
    tuning: dict[str, Any] = {}
    if args.tune_adaptive:
        best, scores = tune_adaptive(range(args.tune_missions), jobs)
        tuning = {"missions": list(range(args.tune_missions)), "mean_rmse_m": scores,
                  "best": best.label}  # fmt: skip
        configs.append(Config("adaptive (tuned) " + best.label.removeprefix("adaptive "),
                              "law", best.params))  # fmt: skip
    elif args.adaptive:
        dmin, dmax, gamma = args.adaptive
        params = (("LOS_DELTA_MODE", 1.0), ("LOS_DMIN_L", dmin), ("LOS_DMAX_L", dmax),
                  ("LOS_DGAMMA", gamma))  # fmt: skip
        configs.append(Config(f"adaptive Δmin {dmin:g} L, Δmax {dmax:g} L, γ {gamma:g}", "law",
                              params))  # fmt: skip
    if not args.no_optuna:
        configs.append(Config("Optuna schedule 0.860 − 0.472·abs(κ_far) (v0)", "optuna"))
    for item in args.policy:
        name, sep, file = item.partition("=")
        if not sep:
            p.error(f"--policy {item!r}: expected NAME=FILE")
        configs.append(Config(name, "policy", policy_file=str(Path(file).resolve())))
    configs = [replace(c, time_limit_s=args.time_limit) for c in configs]
    seeds = list(range(HELD_OUT_START, HELD_OUT_START + args.held_out))
    results = run_all(configs, seeds, jobs)
    fixed = [c for c in configs if c.label.startswith("fixed")]
    best_fixed = min(fixed, key=lambda c: mean_rmse(results[c.label]))
    base = {s: r for s, (r, _) in results[best_fixed.label].items()}
    rows: list[dict[str, Any]] = []
    for config in configs:
        by_seed = {s: r for s, (r, _) in results[config.label].items()}
        diff: PairedDifference = paired_difference(
            f"{config.label} vs {best_fixed.label}", by_seed, base
        )
        rmse = [r for r, _ in results[config.label].values()]
        rows.append({
            "label": config.label, "rmse_m_mean": float(np.mean(rmse)),
            "rmse_m_sd": float(np.std(rmse, ddof=1)) if len(rmse) > 1 else math.nan,
            "completed": sum(c for _, c in results[config.label].values()), "n": len(rmse),
            "vs_best_fixed": None if config is best_fixed else {
                "mean_rel": diff.mean_rel, "low_rel": diff.low_rel, "high_rel": diff.high_rel,
                "verdict": diff.verdict, "shown": diff.shown(),
            },
            "by_seed": {str(s): list(v) for s, v in results[config.label].items()},
        })  # fmt: skip
    wall_s = time.perf_counter() - started
    body = {"command": "python -m robodolphin_gym.compare " + " ".join(argv or sys.argv[1:]),
            "held_out_seeds": seeds, "best_fixed": best_fixed.label, "adaptive_tuning": tuning,
            "wall_s": wall_s, "rows": rows}  # fmt: skip
    (args.out / "comparison.json").write_text(json.dumps(body, indent=1) + "\n")
    lines = [
        f"Held-out missions: {len(seeds)} (reset seeds {seeds[0]}–{seeds[-1]}); "
        f"baseline: the best fixed Δ, {best_fixed.label}.",
        "",
        "| configuration | RMSE mean ± sd [m] | completed | vs the best fixed Δ (95 % CI) |",
        "|---|---|---|---|",
    ]
    for row in rows:
        vs = row["vs_best_fixed"]
        verdict = (
            {"a smaller": "smaller", "a larger": "larger"}.get(vs["verdict"], vs["verdict"])
            if vs
            else ""
        )
        shown = "baseline" if vs is None else f"{vs['shown']} ({verdict})"
        lines.append(f"| {row['label']} | {row['rmse_m_mean']:.4f} ± {row['rmse_m_sd']:.4f} "
                     f"| {row['completed']}/{row['n']} | {shown} |")  # fmt: skip
    (args.out / "comparison.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {args.out} in {wall_s:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
