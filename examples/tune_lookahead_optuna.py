"""Tune the look-ahead Δ/L with Optuna through robodolphin/PathFollow-v0.

The policy tuned is the paper's question made a little richer: a look-ahead that lengthens
on bends the vehicle can see coming,

    Δ/L = Δ₀ + g · |κ_far|        (κ_far: the path's mean curvature over the next 1.5 m,
                                   observation ``curvature_far_per_m`` [1/m])

with Δ₀ ∈ [0.5, 4] L and g ∈ [−2, 2] L·m (g = 0 is a fixed Δ). Each trial flies
``--train-seeds`` random missions (reset seeds 0, 1, …) and scores their mean tracking
RMSE; an episode that does not complete scores 1 m. Optuna's TPE sampler proposes the
trials. The best policy is then flown on held-out missions (seeds 10 000–10 009) beside
the fixed-Δ defaults (the paper's 1.5, 1.75 and 2 L).

    python examples/tune_lookahead_optuna.py --out results/gym-optuna --trials 20

Writes ``learning_curve.png`` (each trial's objective and the best so far),
``results.json`` and ``results.md`` (the held-out table) in ``--out``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import matplotlib
import numpy as np
import optuna

import robodolphin_gym  # registers the environments
from robodolphin_gym.evaluate import HELD_OUT_SEEDS, defaults, score, table, write
from robodolphin_gym.observe import FIRMWARE_VIEW

matplotlib.use("Agg")
import matplotlib.pyplot as plt

KAPPA_FAR = [f.name for f in FIRMWARE_VIEW].index("curvature_far_per_m")
NOT_COMPLETED_RMSE_M = 1.0


def curvature_policy(base_L: float, gain: float, low: float, high: float):
    def policy(obs: np.ndarray) -> np.ndarray:
        lookahead = base_L + gain * abs(float(obs[KAPPA_FAR]))
        return np.array([min(max(lookahead, low), high)], dtype=np.float32)

    return policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results/gym-optuna"))
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--train-seeds", type=int, default=3, help="missions per trial")
    parser.add_argument("--held-out", type=int, default=len(HELD_OUT_SEEDS))
    parser.add_argument("--plant-model", default="full", choices=("full", "paper"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    env = gym.make(robodolphin_gym.ENV_IDS[0], plant_model=args.plant_model)
    low, high = (float(b) for b in (env.action_space.low[0], env.action_space.high[0]))
    t0 = time.perf_counter()

    def objective(trial: optuna.Trial) -> float:
        policy = curvature_policy(
            trial.suggest_float("base_L", low, high), trial.suggest_float("gain", -2.0, 2.0),
            low, high,
        )  # fmt: skip
        result = score(env, policy, f"trial {trial.number}", range(args.train_seeds))
        rmse = [e.rmse_m if e.completed else NOT_COMPLETED_RMSE_M for e in result.episodes]
        return float(np.mean(rmse))

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(sampler=optuna.samplers.TPESampler(seed=0))
    study.enqueue_trial({"base_L": 1.75, "gain": 0.0})  # the firmware's default first
    study.optimize(objective, n_trials=args.trials)
    tune_s = time.perf_counter() - t0
    best = study.best_params
    print(f"best after {args.trials} trials ({tune_s:.0f} s): {best}, {study.best_value:.4f} m")

    values = [t.value for t in study.trials]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(range(len(values)), values, "o", ms=4, label="trial")
    ax.plot(range(len(values)), np.minimum.accumulate(values), "-", label="best so far")
    ax.set_xlabel("trial")
    ax.set_ylabel(f"mean RMSE over {args.train_seeds} training missions [m]")
    ax.set_title("Optuna TPE on Δ/L = Δ₀ + g·|κ_far| (PathFollow-v0)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "learning_curve.png", dpi=120)

    seeds = HELD_OUT_SEEDS[: args.held_out]
    tuned = score(
        env,
        curvature_policy(best["base_L"], best["gain"], low, high),
        f"tuned Δ₀ = {best['base_L']:.3f} L, g = {best['gain']:.3f} L·m",
        seeds,
    )
    rows = [tuned, *defaults(env, seeds)]
    wall_s = time.perf_counter() - t0
    text = table(rows)
    print(text)
    (args.out / "results.md").write_text(text + "\n")
    write(
        args.out / "results.json", rows,
        best_params=best, best_train_rmse_m=study.best_value, trials=args.trials,
        train_seeds=args.train_seeds, plant_model=args.plant_model,
        tune_wall_s=tune_s, wall_s=wall_s, learning_curve=values,
    )  # fmt: skip
    print(f"wrote {args.out} in {wall_s:.0f} s")


if __name__ == "__main__":
    main()
