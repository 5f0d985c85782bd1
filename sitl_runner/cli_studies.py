"""`dolphin-sitl experiment` and `dolphin-sitl tune`: the studies over many runs — the
paper's experiment (sitl_runner/experiment.py) and the controller's tuning
(sitl_runner/tune.py) — their options and their commands."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import vehicles
from sitl_plant.rigid_body import PLANT_MODELS
from sitl_runner.cli_options import (
    choice_list,
    float_list,
    int_list,
    name_list,
    parse_param,
    run_args,
    spec_from_args,
    steering_args,
    steering_choice,
)
from sitl_runner.experiment import ExperimentSettings
from sitl_runner.run import FEEDBACKS, RunSpec
from vehicles.options import add_vehicle_option, vehicle_from_args

EXPERIMENT_HELP = (
    "Reproduce the paper's study: look-ahead 1.5/1.75/2.0 L x LOS/ALOS x maximum "
    "amplitude/amplitude control, on the full plant model (--models paper,full adds the "
    "paper's eq. 1-5), in still water and a cross current, K seeds each, simulated in "
    "parallel; writes Table II (Markdown, CSV), the Fig. 8 plots, "
    "a forest plot and a summary that tests each of the paper's claims over paired seeds "
    "(bootstrap 95 %% intervals; a verdict only where the interval excludes 0)."
)


def add_study_parsers(sub: Any) -> None:
    """The experiment and tune subcommands, on ``sub`` (the parser's subparsers)."""
    p = sub.add_parser(
        "experiment",
        help="the paper's study: Table II and Fig. 8, every claim tested",
        description=EXPERIMENT_HELP,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    add_vehicle_option(p)
    p.add_argument(
        "--feedback",
        choices=FEEDBACKS,
        default="ekf",
        help="steer on the EKF over noisy sensors (ekf), on ideal sensors with no filter "
        "(truth) or on the EKF over ideal sensors (ideal)",
    )
    p.add_argument(
        "--seeds", type=int, default=5, help="runs per configuration, seeds 0…K−1 (paired)"
    )
    p.add_argument(
        "--models",
        type=choice_list(PLANT_MODELS),
        default=",".join(ExperimentSettings().plant_models),
        metavar="M1,M2",
        help=f"plant models to run, of {', '.join(PLANT_MODELS)} (default: the full model)",
    )
    p.add_argument(
        "--currents",
        type=float_list,
        default=",".join(f"{c:g}" for c in ExperimentSettings().cross_currents_mps),
        metavar="C1,C2",
        help="cross-current speeds across the path [m/s]",
    )
    steering_args(p)
    p.add_argument("--jobs", type=int, default=0, help="local worker processes; 0 = all cores")
    p.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="run the grid on this Dask cluster"
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=None,
        help="simulated seconds allowed per run (default: 200; the vehicle study 300)",
    )
    p.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE",
        help="further firmware parameter for every run (repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--paper-set",
        action="store_true",
        help="also run the grid in the paper's own setting — its controller (as "
        "--paper-settings) on its plant (eq. 1-5), same seeds, currents and feedback — into "
        "OUT/paper/, and open summary.md with the paper's claims in both settings (make run)",
    )
    p.add_argument(
        "--animate",
        action="store_true",
        help="also a video per look-ahead (ALOS with amplitude control, seed 0): "
        "anim_<Δ>L.mp4, its run in run_<Δ>L/ (1–2 minutes each)",
    )
    p.add_argument(
        "--vehicles",
        type=vehicle_list,
        default=None,
        metavar="V1,V2,…",
        help="instead of the paper's grid, the look-ahead study across vehicles "
        "(shipped names or files): Δ = 0.5, 1, 1.5, 1.75, 2, 3 L, ALOS with amplitude "
        "control, each vehicle's tuned gains, the paper's path in its body lengths; "
        "summary.md answers whether the best Δ/L is a property of body length "
        "(sitl_runner/vehicle_study.py)",
    )

    tune = sub.add_parser(
        "tune",
        help="tune the controller's gains with Optuna, judged on held-out seeds",
        description=(
            "Tune firmware parameters (look-ahead LOS_DELTA_L, MAP_K, WP_RADIUS, the yaw "
            "offsets MAP_X1/3/4, and LOS_GAMMA, MAP_GAUSS_B, MAP_PREV_TAU where the scenario "
            "uses them) for the run the options describe: Optuna's TPE sampler, trials pruned "
            "seed by seed (Wilcoxon), in parallel, stored in --storage so that running the "
            "same command again resumes the study. The best point and the defaults are then "
            "flown on held-out seeds and compared pair by pair, and the best look-ahead "
            "profiled there (× 0.8, 0.9, 1.1, 1.2; a point outside LOS_DELTA_L's range is "
            "skipped and said so). A held-out run that fails is listed in the report, which "
            "is still written; the exit code is then 1."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    run_args(tune)
    tune.add_argument("--trials", type=int, default=60, help="trials to run now")
    tune.add_argument("--json", type=Path, metavar="FILE", help="write the report as JSON")
    tune.add_argument(
        "--storage",
        type=Path,
        default=Path("tune/study.journal"),
        metavar="FILE",
        help="the study's file: an Optuna journal, or SQLite if it ends in .db",
    )
    tune.add_argument("--study", default="robodolphin", help="the study's name in the file")
    tune.add_argument(
        "--train-seeds",
        type=int_list,
        default="0,1,2,3",
        metavar="S1,S2",
        help="seeds of the study",
    )
    tune.add_argument(
        "--test-seeds",
        type=int_list,
        default="100,101,102,103,104",
        metavar="S1,S2",
        help="held-out seeds the result is judged on",
    )
    tune.add_argument(
        "--space", type=name_list, default="", metavar="NAME,NAME", help="tune only these"
    )
    tune.add_argument("--jobs", type=int, default=2, help="parallel trial workers")
    tune.add_argument("--sampler-seed", type=int, default=0, help="seed of the TPE sampler")
    tune.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="run the workers on this Dask cluster"
    )


def vehicle_list(text: str) -> tuple[str, ...]:
    """Comma-separated vehicles, each checked (a bad one: argparse's error, exit 2)."""
    names = tuple(v.strip() for v in text.split(",") if v.strip())
    if not names:
        raise argparse.ArgumentTypeError("name at least one vehicle")
    for name in names:
        try:
            vehicles.load(name)
        except vehicles.VehicleFileError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from exc
    return names


def cmd_vehicle_study(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from sitl_runner.vehicle_study import StudySettings, answer, run_study

    try:
        params = tuple(parse_param(item) for item in args.param)
        settings = StudySettings(
            vehicles=args.vehicles,
            seeds=args.seeds,
            feedback=args.feedback,
            timeout_s=args.timeout if args.timeout is not None else StudySettings.timeout_s,
            params=params,
        )
    except ValueError as exc:
        parser.error(str(exc))
    found, written = run_study(settings, args.out, jobs=args.jobs, scheduler=args.scheduler)
    for v in found:
        band = ", ".join(f"{d:g}" for d in v.band_L) or "none"
        print(f"{v.vehicle} (L = {v.length_m:g} m): best Δ = {v.best_L:g} L, band {band} L")
    print(answer(found))
    for path in written:
        print(f"  {path}")
    return 0


def cmd_experiment(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from sitl_runner.experiment import run_experiment

    if args.timeout is not None and args.timeout <= 0:
        parser.error("--timeout must be positive")
    if args.vehicles is not None:
        return cmd_vehicle_study(args, parser)
    timeout_s = args.timeout if args.timeout is not None else 200.0
    try:
        vehicle = vehicle_from_args(args, parser)
        steer_on, amp_mode, params = steering_choice(args, vehicle)
        settings = ExperimentSettings(
            vehicle=args.vehicle,
            seeds=args.seeds,
            feedback=args.feedback,
            plant_models=args.models,
            cross_currents_mps=args.currents,
            steer_on=steer_on,
            amp_mode=amp_mode,
            run_up_s=args.run_up,
            timeout_s=timeout_s,
            params=params,
        )
        RunSpec(run_up_s=settings.run_up_s, params=settings.params)  # the same checks as a run
    except ValueError as exc:
        parser.error(str(exc))
    results = run_experiment(
        args.out, settings, jobs=args.jobs, scheduler=args.scheduler, paper_set=args.paper_set
    )
    if args.animate:
        from sitl_runner.animation import animate_experiment, animated_runs

        animate_experiment(args.out, animated_runs(settings))
    done = sum(r.completed for r in results)
    print(f"{len(results)} runs, {done} completed; results in {args.out}/:")
    for name in ("table2.md", "table2.csv", "summary.md", "forest.png", "fig8_1.75L.png"):
        print(f"  {args.out / name}")
    if args.paper_set:
        print(f"  {args.out / 'paper'}/ (the paper's setting: the same files)")
    print((args.out / "table2.md").read_text().split("## The whole grid")[0].strip())
    if done < len(results):
        # a mission that does not finish is a result (its row says so), not a failure of
        # the command: the experiment ran and wrote everything
        print(
            f"note: {len(results) - done} of {len(results)} runs did not reach the last "
            "waypoint (column `completed` of table2.csv; summary.md counts them)"
        )
    return 0


def cmd_tune(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from sitl_runner.tune import (
        TuneSettings,
        format_report,
        judge,
        run_study,
        space_for,
        write_json,
    )

    base = spec_from_args(args, parser)  # trials always run in-process (batch.run_many)
    try:
        settings = TuneSettings(
            base=base,
            storage=args.storage,
            study_name=args.study,
            trials=args.trials,
            train_seeds=args.train_seeds,
            test_seeds=args.test_seeds,
            space=tuple(space_for(base, args.space)),
            sampler_seed=args.sampler_seed,
            workers=args.jobs,
        )
    except ValueError as exc:
        parser.error(str(exc))
    print(
        f"tuning {', '.join(settings.space)} for {base.label()}: {settings.trials} trials on "
        f"seeds {list(settings.train_seeds)}, {settings.workers} workers, study {args.storage}",
        flush=True,
    )
    study = run_study(settings, args.scheduler)
    report = judge(study, settings, jobs=args.jobs)
    print(format_report(report))
    if args.json is not None:
        write_json(report, args.json)
        print(f"wrote {args.json}")
    if report.failed_runs:  # the report is whole but for these runs: say so in the exit code
        print(
            f"dolphin-sitl tune: {len(report.failed_runs)} held-out runs failed (listed above)",
            file=sys.stderr,
        )
        return 1
    return 0
