"""experiment: the paper's study, simulated (Table II, Fig. 8)."""

from __future__ import annotations

import argparse
from pathlib import Path

from groundstation.cli.common import Adder, UsageError


def cmd_experiment(args: argparse.Namespace) -> int:
    from sitl_runner.experiment import run_experiment

    if args.seeds < 1:
        raise UsageError("--seeds must be at least 1")
    if args.timeout <= 0:
        raise UsageError("--timeout must be positive")
    results = run_experiment(
        args.out,
        feedback=args.feedback,
        seeds=args.seeds,
        jobs=args.jobs,
        scheduler=args.scheduler,
        timeout_s=args.timeout,
    )
    done = sum(r.completed for r in results)
    print(f"{len(results)} runs, {done} completed; results in {args.out}/:")
    for name in ("table2.md", "table2.csv", "summary.md", "fig8_1.5L.png", "fig8_1.75L.png",
                 "fig8_2.0L.png"):  # fmt: skip
        print(f"  {args.out / name}")
    print((args.out / "table2.md").read_text().split("## The whole grid")[0].strip())
    return 0 if done == len(results) else 1


def register(add: Adder, conn: argparse.ArgumentParser) -> None:
    """Add experiment to ``dolphin-gcs`` (``conn``: the connection options)."""
    p = add(
        "experiment",
        cmd_experiment,
        "Reproduce the paper's study: look-ahead 1.5/1.75/2.0 L x LOS/ALOS x maximum "
        "amplitude/amplitude control, simulated in parallel; writes Table II (Markdown, CSV), "
        "the Fig. 8 plots and a summary of where the results agree with the paper.",
    )
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    p.add_argument(
        "--feedback",
        choices=("ekf", "truth"),
        default="ekf",
        help="steer on the EKF over noisy sensors (default) or on ideal sensors",
    )
    p.add_argument(
        "--seeds", type=int, default=3, help="runs per configuration, seeds 0…K−1 (mean ± sd)"
    )
    p.add_argument("--jobs", type=int, default=0, help="local worker processes; 0 = all cores")
    p.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="run the grid on this Dask cluster"
    )
    p.add_argument("--timeout", type=float, default=200.0, help="simulated seconds allowed per run")
