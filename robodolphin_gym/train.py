"""Training as a command: ``dolphin-sitl learn`` (or ``python -m robodolphin_gym.train``).

    dolphin-sitl learn --algo ppo|sac [--env lookahead|mapping] --out DIR [--timesteps N]
                       [--budget-s S] [--seed 0]
                       [--envs 0] [--param NAME=VALUE ...] [--hp KEY=VALUE ...] [--resume]

stable-baselines3 PPO or SAC on ``robodolphin/PathFollow-v1`` (``--env lookahead``; or
``Mapping-v0``, ``--env mapping``: residuals on eq. 14–15) (random missions, the full
plant, the EKF on noisy sensors), one ``SubprocVecEnv`` worker per core (``--envs 0``),
``VecNormalize`` of observations and rewards with the algorithm's γ, seeded (the
environments' reset seeds are ``seed``, ``seed + 1``, …; torch's too). Every
``--checkpoint-every`` steps the model, its normaliser (and SAC's replay buffer) go to
``DIR/checkpoints``; ``--resume`` continues from the latest one to ``--timesteps`` in all. A
progress bar while it trains; ``--budget-s`` stops it after that much wall time (and saves).

Writes in ``DIR``: ``episodes.csv`` (every training episode: steps, wall time, return,
tracking RMSE, completed), ``progress.csv`` (SB3's logger), ``learning_curve.png``,
``model.zip`` and ``vecnormalize.pkl`` (for SB3), ``lookahead-policy.npz`` (the firmware's
weight file, ``robodolphin_gym.export``: ``dolphin-sitl run --policy`` flies it),
``predict-fixture.npz`` (observations of one validation mission with SB3's deterministic
actions on them: tests hold the firmware's MLP to them) and ``run.json`` (the command, the
hyper-parameters, steps, wall time, steps per second). Needs the ``rl`` extra
(``pip install -e '.[rl]'``: stable-baselines3, CPU torch).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import robodolphin_gym
from robodolphin_gym.export import export, predict_reference

# the "module:" prefix imports the package in the workers
ENV_IDS = {
    "lookahead": f"robodolphin_gym:{robodolphin_gym.PATH_FOLLOW_V1}",
    "mapping": f"robodolphin_gym:{robodolphin_gym.MAPPING_V0}",
}
VALIDATION_SEED = 9_999  # the fixture's mission: neither training (< 9 999) nor held out
# Kept after the trials of docs/gym.md ("Training"): γ 0.98 (a look-ahead acts within a
# few seconds: 25 s of horizon at 0.5 s per step), small nets (kilobytes in the firmware).
HYPER: dict[str, dict[str, Any]] = {
    "ppo": {
        "n_steps": 1024, "batch_size": 256, "n_epochs": 10, "gamma": 0.98,
        "gae_lambda": 0.95, "learning_rate": 3e-4, "clip_range": 0.2, "ent_coef": 0.0,
        "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -1.0},
    },
    "sac": {
        "buffer_size": 300_000, "learning_starts": 2_000, "batch_size": 256, "gamma": 0.98,
        "tau": 0.005, "train_freq": 1, "gradient_steps": 1, "learning_rate": 3e-4,
        "policy_kwargs": {"net_arch": [64, 64]},
    },
}  # fmt: skip
EPISODE_COLUMNS = ("steps", "wall_s", "return", "length", "rmse_m", "completed", "failsafe")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="dolphin-sitl learn",
        description=__doc__.split("\n\n")[0] + " PPO or SAC on PathFollow-v1.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--algo", choices=sorted(HYPER), default="ppo")
    p.add_argument(
        "--env", choices=sorted(ENV_IDS), default="lookahead",
        help="lookahead: PathFollow-v1 (exported for the firmware); mapping: Mapping-v0 "
        "(residuals on eq. 14–15; the model only)",
    )  # fmt: skip
    p.add_argument("--out", type=Path, required=True, help="the run's directory")
    p.add_argument("--timesteps", type=int, default=200_000, help="environment steps in all")
    p.add_argument("--budget-s", type=float, default=math.inf, help="stop after this wall time")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--envs", type=int, default=0, help="worker processes; 0 = one per core")
    p.add_argument("--plant-model", choices=("full", "paper"), default="full")
    p.add_argument("--time-limit", type=float, default=150.0, help="mission time limit [s]")
    p.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE",
        help="a firmware parameter of every episode (LOS_DELTA_L: the residual's base)",
    )  # fmt: skip
    p.add_argument("--ratio", type=float, default=3.0, help="residual: Δ = Δ_law·ratio^a")
    p.add_argument("--absolute", action="store_true", help="actions are Δ/L over 0.5–4 L")
    p.add_argument(
        "--hp", action="append", default=[], metavar="KEY=VALUE",
        help="override a hyper-parameter (VALUE as JSON), e.g. --hp gamma=0.99",
    )  # fmt: skip
    p.add_argument("--checkpoint-every", type=int, default=20_000, help="steps between saves")
    p.add_argument("--resume", action="store_true", help="continue from the latest checkpoint")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--finish", action="store_true",
        help="train nothing: from DIR's model.zip and vecnormalize.pkl write the weight file, "
        "the fixture, the curve and run.json again (after a run that stopped before them)",
    )  # fmt: skip
    return p


def parse_pairs(items: list[str], what: str, as_json: bool) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep:
            raise ValueError(f"{what} {item!r}: expected KEY=VALUE")
        out[key.strip() if as_json else key.strip().upper()] = (
            json.loads(text) if as_json else float(text)
        )
    return out


def env_config(args: argparse.Namespace) -> dict[str, Any]:
    """The environment's options for this run (what the export reads back)."""
    config: dict[str, Any] = {
        "plant_model": args.plant_model,
        "time_limit_s": args.time_limit,
        "params": tuple(parse_pairs(args.param, "--param", as_json=False).items()),
    }
    if args.env == "lookahead":
        config.update(residual=not args.absolute, residual_ratio=args.ratio)
    return config


def latest_checkpoint(folder: Path, algo: str) -> tuple[Path, Path, int] | None:
    found = []
    for path in folder.glob(f"{algo}_*_steps.zip"):
        match = re.fullmatch(rf"{algo}_(\d+)_steps\.zip", path.name)
        if match:
            found.append((int(match.group(1)), path))
    if not found:
        return None
    steps, model = max(found)
    return model, folder / f"{algo}_vecnormalize_{steps}_steps.pkl", steps


def make_callbacks(args: argparse.Namespace, started: float) -> list[Any]:
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

    class Episodes(BaseCallback):
        """Each finished training episode → episodes.csv; stops at the wall-time budget."""

        def __init__(self, path: Path) -> None:
            super().__init__()
            new = not path.exists()
            self.file = path.open("a", newline="")
            self.writer = csv.writer(self.file)
            if new:
                self.writer.writerow(EPISODE_COLUMNS)

        def _on_step(self) -> bool:
            for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
                if done and "episode" in info:
                    self.writer.writerow((
                        self.num_timesteps, round(time.perf_counter() - started, 2),
                        float(info["episode"]["r"]), int(info["episode"]["l"]),
                        float(info["rmse_m"]), int(bool(info["completed"])), info["failsafe"],
                    ))  # fmt: skip
                    self.file.flush()
            return time.perf_counter() - started < args.budget_s

        def _on_training_end(self) -> None:
            self.file.close()

    n_envs = max(args.n_envs, 1)
    checkpoints = CheckpointCallback(
        max(args.checkpoint_every // n_envs, 1), str(args.out / "checkpoints"), args.algo,
        save_replay_buffer=args.algo == "sac", save_vecnormalize=True,
    )  # fmt: skip
    return [Episodes(args.out / "episodes.csv"), checkpoints]


def plot_curve(out: Path, title: str) -> Path | None:
    """learning_curve.png from episodes.csv: return and tracking RMSE per episode against
    environment steps, with a running mean."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(csv.DictReader((out / "episodes.csv").open()))
    if not rows:
        return None
    steps = np.array([float(r["steps"]) for r in rows])
    series = {"episode return": [float(r["return"]) for r in rows],
              "tracking RMSE [m]": [float(r["rmse_m"]) for r in rows]}  # fmt: skip
    window = max(1, len(rows) // 20)
    fig, axes = plt.subplots(2, 1, figsize=(6.5, 5), sharex=True)
    for ax, (label, values) in zip(axes, series.items(), strict=True):
        ax.plot(steps, values, ".", ms=2, alpha=0.4)
        if len(values) >= window:
            mean = np.convolve(values, np.ones(window) / window, "valid")
            ax.plot(steps[window - 1 :], mean, "-", label=f"mean of {window} episodes")
            ax.legend(fontsize=8)
        ax.set_ylabel(label)
    axes[1].set_xlabel("environment steps (0.5 s of mission each)")
    axes[0].set_title(title, fontsize=10)
    fig.tight_layout()
    path = out / "learning_curve.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def record_fixture(
    model: Any, normalizer: Any, env_id: str, config: dict[str, Any], path: Path
) -> float:
    """Fly one validation mission with the trained policy; keep its raw observations and
    SB3's deterministic actions on them (``predict-fixture.npz``). Returns its RMSE [m]."""
    import gymnasium as gym

    env = gym.make(env_id, **config)
    obs, info = env.reset(seed=VALIDATION_SEED)
    observations = []
    while True:
        observations.append(obs)
        action = predict_reference(model, normalizer, obs[None, :])[0]
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    recorded = np.array(observations, dtype=np.float32)
    np.savez_compressed(
        path, observations=recorded, actions=predict_reference(model, normalizer, recorded)
    )
    return float(info["rmse_m"])


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        config = env_config(args)
        overrides = parse_pairs(args.hp, "--hp", as_json=True)
    except ValueError as exc:
        parser.error(str(exc))
    try:
        import torch
        from stable_baselines3 import PPO, SAC
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.logger import configure
        from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize
    except ImportError as exc:
        print(f"dolphin-sitl learn: {exc}: pip install -e '.[rl]'", file=sys.stderr)
        return 2
    algo_cls: Any = {"ppo": PPO, "sac": SAC}[args.algo]
    hyper = {**HYPER[args.algo], **overrides}
    args.n_envs = args.envs or os.cpu_count() or 1
    if args.finish:
        return finish(args, config, hyper, algo_cls)
    args.out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)  # the cores are the simulators'
    started = time.perf_counter()
    venv = make_vec_env(
        ENV_IDS[args.env], n_envs=args.n_envs, seed=args.seed, env_kwargs=config,
        vec_env_cls=SubprocVecEnv,
    )  # fmt: skip
    resume = latest_checkpoint(args.out / "checkpoints", args.algo) if args.resume else None
    if args.resume and resume is None:
        print(f"dolphin-sitl learn: no checkpoint in {args.out / 'checkpoints'}", file=sys.stderr)
        return 2
    if resume is not None:
        model_file, norm_file, done = resume
        normalizer = VecNormalize.load(str(norm_file), venv)
        model = algo_cls.load(str(model_file), env=normalizer, device="cpu")
        buffer = model_file.with_name(f"{args.algo}_replay_buffer_{done}_steps.pkl")
        if args.algo == "sac" and buffer.exists():
            model.load_replay_buffer(str(buffer))
        print(f"resuming from {model_file.name} ({done} steps)", flush=True)
    else:
        normalizer = VecNormalize(venv, gamma=hyper["gamma"], clip_obs=10.0)
        model = algo_cls("MlpPolicy", normalizer, seed=args.seed, device="cpu", verbose=0, **hyper)
    model.set_logger(configure(str(args.out), ["csv"]))
    before = model.num_timesteps
    model.learn(
        total_timesteps=max(args.timesteps - before, 0),
        callback=make_callbacks(args, started),
        reset_num_timesteps=False,
        progress_bar=not args.no_progress,
    )
    train_s = time.perf_counter() - started
    steps = model.num_timesteps - before
    model.save(args.out / "model.zip")
    normalizer.save(str(args.out / "vecnormalize.pkl"))
    venv.close()
    command = "dolphin-sitl learn " + " ".join(sys.argv[1:] if argv is None else argv)
    return write_outputs(args, config, hyper, model, normalizer, command, steps, train_s)


def write_outputs(
    args: argparse.Namespace, config: dict[str, Any], hyper: dict[str, Any], model: Any,
    normalizer: Any, command: str, steps: int, train_s: float,
) -> int:  # fmt: skip
    """After training: the weight file, the fixture, the learning curve and run.json."""
    normalizer.training = False  # from here on the statistics are the policy's, fixed
    training = {"command": command, "algorithm": args.algo.upper(), "steps": model.num_timesteps,
                "seed": args.seed, "hyper": hyper}  # fmt: skip
    policy = args.out / "model.zip"
    if args.env == "lookahead":  # the firmware flies it: its weight file
        policy = export(model, normalizer, config, args.out / "lookahead-policy.npz", training)
    fixture = args.out / "predict-fixture.npz"
    validation_rmse = record_fixture(model, normalizer, ENV_IDS[args.env], config, fixture)
    name = ENV_IDS[args.env].split("/")[-1]
    curve = plot_curve(args.out, f"{args.algo.upper()} on {name} (random missions)")
    summary = {
        **training, "envs": args.n_envs, "env": config, "steps_this_run": steps,
        "train_wall_s": train_s, "steps_per_s": steps / train_s if train_s > 0 else math.nan,
        "validation_seed": VALIDATION_SEED, "validation_rmse_m": validation_rmse,
        "policy": policy.name, "policy_bytes": policy.stat().st_size,
    }  # fmt: skip
    (args.out / "run.json").write_text(json.dumps(summary, indent=1, default=str) + "\n")
    print(
        f"trained {steps} steps ({model.num_timesteps} in all) in {train_s:.0f} s "
        f"({summary['steps_per_s']:.1f} steps/s on {args.n_envs} workers); validation "
        f"mission RMSE {validation_rmse:.4f} m; wrote {policy} ({summary['policy_bytes']} B)"
        + (f", {curve}" if curve else "")
    )
    return 0


def finish(args: argparse.Namespace, config: dict[str, Any], hyper: dict[str, Any],
           algo_cls: Any) -> int:  # fmt: skip
    """--finish: the outputs of a trained run again, from its saved model and normaliser;
    the training's wall time is then the last training episode's (episodes.csv)."""
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    model_file, norm_file = args.out / "model.zip", args.out / "vecnormalize.pkl"
    if not (model_file.exists() and norm_file.exists()):
        print(f"dolphin-sitl learn: no model.zip and vecnormalize.pkl in {args.out}",
              file=sys.stderr)  # fmt: skip
        return 2
    env = DummyVecEnv([lambda: gym.make(ENV_IDS[args.env], **config)])
    normalizer = VecNormalize.load(str(norm_file), env)
    model = algo_cls.load(str(model_file), env=normalizer, device="cpu")
    rows = list(csv.DictReader((args.out / "episodes.csv").open()))
    train_s = float(rows[-1]["wall_s"]) if rows else math.nan
    command = "dolphin-sitl learn " + " ".join(a for a in sys.argv[1:] if a != "--finish")
    return write_outputs(args, config, hyper, model, normalizer, command, model.num_timesteps,
                         train_s)  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
