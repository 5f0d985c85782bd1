"""dolphin-sitl — the simulator launcher users run (as ArduPilot's sim_vehicle.py is).

dolphin-sitl [launch] [--speedup X | --lockstep] [options]
    start dolphin-plant and dolphin-fw, print where a ground station connects, stop
    both on Ctrl-C; exits non-zero with the dead process's log if either dies.
dolphin-sitl run [--guidance los|alos] [--lookahead 1.75] [--amp-control] ...
    one complete run of the paper's mission; prints (and writes) RMSE/MAE and more.
dolphin-sitl sweep --param NAME=V1,V2,... [run options] [--seeds K] [--out FILE.csv]
    the same run over a grid of firmware parameters, ranked by RMSE: the tuning
    procedure the repository keeps (README, "Tuning").
dolphin-sitl tune [run options] --trials N [--json FILE] [--storage FILE]
    the controller's gains tuned by Optuna (TPE, Wilcoxon pruning) on the run's scenario,
    trials in parallel, the study stored so it resumes, judged on held-out seeds.
dolphin-sitl experiment --out DIR [--seeds K] [--models paper,full] [--currents 0,0.05] ...
    the paper's study (Table II, Fig. 8) over the 12-configuration grid, on the full plant
    model (and the paper's, when asked), in still water and a cross current, every claim
    tested over paired seeds;
    ``make run``. (``dolphin-gcs experiment``, its first name, hands over to this command.)
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import tempfile
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from firmware_py.param_table import PAPER_SETTINGS
from groundstation.cli.common import add_mission_file_option
from sitl_plant.rigid_body import PLANT_MODELS
from sitl_plant.scenario import Scenario, parse_pair, parse_window
from sitl_runner.experiment import ExperimentSettings
from sitl_runner.instances import instance
from sitl_runner.launcher import ProcessDied, SitlConfig, SitlProcesses
from sitl_runner.run import AMP_MODES, STEER_ON, RunResult, RunSpec, run_inprocess, run_processes
from sitl_runner.sweep import parse_grid, rank, run_sweep, write_csv

SUBCOMMANDS = ("launch", "run", "sweep", "experiment", "tune")
EXPERIMENT_HELP = (
    "Reproduce the paper's study: look-ahead 1.5/1.75/2.0 L x LOS/ALOS x maximum "
    "amplitude/amplitude control, on both plant models, in still water and a cross current, "
    "K seeds each, simulated in parallel; writes Table II (Markdown, CSV), the Fig. 8 plots, "
    "a forest plot and a summary that tests each of the paper's claims over paired seeds "
    "(bootstrap 95 %% intervals; a verdict only where the interval excludes 0)."
)


def _scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    p.add_argument(
        "--current", default="0,0", metavar="VN,VE", help="uniform water current, NED [m/s]"
    )
    p.add_argument(
        "--gps-dropout", action="append", default=[], metavar="START:END",
        help="sensor fault: no GPS fix from START to END simulated seconds (repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--gps-outliers", action="append", default=[], metavar="START:END",
        help="sensor fault: GPS outlier burst from START to END [s] (repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--model",
        choices=PLANT_MODELS,
        default="full",
        help="the plant's rigid-body model: full (articulated body: recoil, reactive forces, "
        "Coriolis) or paper (eq. 1-5 as the paper writes them)",
    )


def _steering_args(p: argparse.ArgumentParser) -> None:
    """The steering choices of docs/tuning.md, the paper's one switch away."""
    steer = p.add_mutually_exclusive_group()
    steer.add_argument(
        "--course",
        dest="steer_on",
        action="store_const",
        const="course",
        help="compare the desired course with the course over ground (LOS_FEEDBACK = 1, the "
        "default)",
    )
    steer.add_argument(
        "--heading",
        dest="steer_on",
        action="store_const",
        const="heading",
        help="compare it with the heading, as the paper does (LOS_FEEDBACK = 0)",
    )
    p.set_defaults(steer_on=None)
    p.add_argument(
        "--amp-mode",
        choices=AMP_MODES,
        default=None,
        help="what amplitude control (eq. 15) takes: the heading error now (paper) or the "
        "bend ahead (preview, MAP_AMP_MODE = 1, the default)",
    )
    p.add_argument(
        "--paper-settings",
        action="store_true",
        help="the paper's controller instead of the tuned defaults: heading feedback, eq. 15 "
        "on the heading error, X = 30 deg, b = 1, k = 1, R = 0.25 m (firmware_py/"
        "param_table.py PAPER_SETTINGS; --param still overrides)",
    )
    p.add_argument(
        "--run-up",
        type=float,
        default=0.0,
        metavar="S",
        help="seconds of straight swimming before the sine path's origin (0: start from "
        "rest at the origin, as the paper)",
    )


def _choice_list(choices: Sequence[str]) -> Any:
    def parse(text: str) -> tuple[str, ...]:
        values = tuple(v.strip() for v in text.split(",") if v.strip())
        bad = [v for v in values if v not in choices]
        if not values or bad:
            raise argparse.ArgumentTypeError(f"expected some of {', '.join(choices)}, got {text!r}")
        return values

    return parse


def _float_list(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from exc
    if not values or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return values


def _run_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--guidance", choices=("los", "alos"), default="alos", help="guidance law")
    p.add_argument("--lookahead", type=float, default=1.75, help="look-ahead Δ in body lengths")
    p.add_argument(
        "--amp-control",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="fluke amplitude by eq. 15 (--no-amp-control: maximum amplitude)",
    )
    p.add_argument(
        "--feedback",
        choices=("ekf", "truth"),
        default="ekf",
        help="ekf: steer on the EKF over noisy sensors; truth: ideal sensors, no filter",
    )
    _scenario_args(p)
    _steering_args(p)
    add_mission_file_option(p, "fly this QGC WPL 110 mission instead of the paper's")
    p.add_argument("--timeout", type=float, default=200.0, help="simulated seconds allowed")
    p.add_argument(
        "--inprocess", action="store_true", help="step firmware and plant in one process"
    )
    p.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE",
        help="further firmware parameter for the run (repeatable)",
    )  # fmt: skip


def _fleet_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--zenoh-router", metavar="ENDPOINT",
        help="both processes connect to this Zenoh router (python -m mavzenoh.router) "
        "instead of meeting on the plant's port: several vehicles on one network",
    )  # fmt: skip
    p.add_argument(
        "--zenoh-acl", action="store_true",
        help="Zenoh access control: only this vehicle's keys cross its processes' links",
    )  # fmt: skip
    p.add_argument(
        "--signing-key", type=Path, metavar="FILE",
        help="MAVLink 2 signing key of the firmware (dolphin-gcs keygen FILE)",
    )  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dolphin-sitl",
        description="robodolphin software-in-the-loop: plant + firmware, runs and sweeps.",
    )
    sub = parser.add_subparsers(dest="command")
    fmt = argparse.ArgumentDefaultsHelpFormatter

    launch = sub.add_parser(
        "launch",
        formatter_class=fmt,
        help="start plant and firmware for a ground station (the default)",
        description=(
            "Start dolphin-plant and dolphin-fw with matching settings and leave them "
            "running for a ground station. Real time (speed-up 1) by default; the vehicle "
            "starts disarmed at the south end of the pool facing north along it."
        ),
    )
    launch.add_argument("--speedup", type=float, default=1.0, help="real-time speed-up")
    launch.add_argument(
        "--lockstep",
        action="store_true",
        help="lockstep instead of real time (as fast as possible)",
    )
    launch.add_argument(
        "--instance", type=int, default=0, metavar="N",
        help="vehicle N of several (ArduPilot's -I): sysid 1+N, GCS ports 14550+10N and "
        "14551+10N, Zenoh port 7450+10N, run directory dolphin-sitl-N; explicit options "
        "below win",
    )  # fmt: skip
    launch.add_argument("--sysid", type=int, help="MAVLink system id (default 1 + N)")
    launch.add_argument(
        "--gcs",
        action="append",
        metavar="URL",
        help="a ground-station output of the firmware, repeatable, each with the same stream "
        "(default udpout:127.0.0.1:14550+10N for a live view or a stock GCS and "
        "udpout:127.0.0.1:14551+10N for dolphin-gcs commands; a GCS listens on udpin there)",
    )
    launch.add_argument("--zenoh-port", type=int, help="plant's Zenoh port (default 7450+10N)")
    launch.add_argument("--run-dir", type=Path, help="logs and firmware state (dolphin-sitl-N)")
    _fleet_args(launch)
    launch.add_argument(
        "--start", default="1,1,0", metavar="X,Y,PSI", help="start pose: NED m, heading deg"
    )
    _scenario_args(launch)

    run = sub.add_parser(
        "run",
        formatter_class=fmt,
        help="one complete run of the paper's mission",
        description=(
            "Start plant and firmware (lockstep over Zenoh, or --inprocess), upload the "
            "paper's sinusoidal mission from the vehicle's position over MAVLink, arm, start, "
            "wait for the last waypoint, and report the tracking error of the true position."
        ),
    )
    _run_args(run)
    run.add_argument("--json", type=Path, metavar="FILE", help="write the result as JSON")
    run.add_argument("--plot", type=Path, metavar="FIG.png", help="plot track over path")
    run.add_argument("--run-dir", type=Path, help="keep the processes' logs here")
    _fleet_args(run)

    sweep = sub.add_parser(
        "sweep",
        formatter_class=fmt,
        help="the run over a grid of firmware parameters, ranked by RMSE",
        description=(
            "Run the mission for every combination of --param NAME=V1,V2,... (and --seeds), "
            "in-process and in parallel, and write one CSV row per run; the summary ranks "
            "the combinations by mean RMSE."
        ),
    )
    _run_args(sweep)
    sweep.add_argument("--seeds", type=int, default=1, help="seeds 0…K−1 per combination")
    sweep.add_argument("--out", type=Path, default=Path("sweep.csv"), help="CSV of every run")
    sweep.add_argument("--jobs", type=int, default=0, help="parallel runs; 0 = all cores")
    sweep.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask cluster instead"
    )

    p = sub.add_parser(
        "experiment",
        help="the paper's study: Table II and Fig. 8, every claim tested",
        description=EXPERIMENT_HELP,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    p.add_argument(
        "--feedback",
        choices=("ekf", "truth"),
        default="ekf",
        help="steer on the EKF over noisy sensors or on ideal sensors",
    )
    p.add_argument(
        "--seeds", type=int, default=5, help="runs per configuration, seeds 0…K−1 (paired)"
    )
    p.add_argument(
        "--models",
        type=_choice_list(PLANT_MODELS),
        default=",".join(ExperimentSettings().plant_models),
        metavar="M1,M2",
        help=f"plant models to run, of {', '.join(PLANT_MODELS)} (default: the full model)",
    )
    p.add_argument(
        "--currents",
        type=_float_list,
        default=",".join(f"{c:g}" for c in ExperimentSettings().cross_currents_mps),
        metavar="C1,C2",
        help="cross-current speeds across the path [m/s]",
    )
    _steering_args(p)
    p.add_argument("--jobs", type=int, default=0, help="local worker processes; 0 = all cores")
    p.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="run the grid on this Dask cluster"
    )
    p.add_argument("--timeout", type=float, default=200.0, help="simulated seconds allowed per run")
    p.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE",
        help="further firmware parameter for every run (repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--animate",
        action="store_true",
        help="also a video per look-ahead (ALOS with amplitude control, seed 0): "
        "anim_<Δ>L.mp4, its run in run_<Δ>L/ (1–2 minutes each)",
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
            "flown on held-out seeds and compared pair by pair."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    _run_args(tune)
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
        type=_int_list,
        default="0,1,2,3",
        metavar="S1,S2",
        help="seeds of the study",
    )
    tune.add_argument(
        "--test-seeds",
        type=_int_list,
        default="100,101,102,103,104",
        metavar="S1,S2",
        help="held-out seeds the result is judged on",
    )
    tune.add_argument(
        "--space", type=_name_list, default="", metavar="NAME,NAME", help="tune only these"
    )
    tune.add_argument("--jobs", type=int, default=2, help="parallel trial workers")
    tune.add_argument("--sampler-seed", type=int, default=0, help="seed of the TPE sampler")
    tune.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="run the workers on this Dask cluster"
    )
    return parser


def _int_list(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers, got {text!r}"
        ) from exc


def _name_list(text: str) -> tuple[str, ...]:
    return tuple(v.strip().upper() for v in text.split(",") if v.strip())


def _steering(args: argparse.Namespace) -> tuple[str, str, tuple[tuple[str, float], ...]]:
    """(steer on, amplitude mode, firmware parameters) from the steering options: the tuned
    defaults, or with --paper-settings the paper's, each overridden by what is given."""
    params = tuple(_param(item) for item in args.param)
    if not args.paper_settings:
        return args.steer_on or "course", args.amp_mode or "preview", params
    paper = dict(PAPER_SETTINGS)
    steer_on = STEER_ON[int(paper.pop("LOS_FEEDBACK"))]
    amp_mode = AMP_MODES[int(paper.pop("MAP_AMP_MODE"))]
    return args.steer_on or steer_on, args.amp_mode or amp_mode, (*paper.items(), *params)


def spec_from_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> RunSpec:
    try:
        steer_on, amp_mode, params = _steering(args)
        return RunSpec(
            guidance=args.guidance,
            lookahead_L=args.lookahead,
            amp_control=args.amp_control,
            feedback=args.feedback,
            seed=args.seed,
            current_n_mps=parse_pair(args.current, "--current"),
            gps_dropouts_s=tuple(parse_window(w) for w in args.gps_dropout),
            gps_outliers_s=tuple(parse_window(w) for w in args.gps_outliers),
            mission_file=args.mission,
            timeout_s=args.timeout,
            params=params,
            plant_model=args.model,
            steer_on=steer_on,
            amp_mode=amp_mode,
            run_up_s=args.run_up,
        )
    except ValueError as exc:
        parser.error(str(exc))


def _param(item: str) -> tuple[str, float]:
    name, sep, value = item.partition("=")
    if not sep:
        raise ValueError(f"--param {item!r}: expected NAME=VALUE")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"--param {item!r}: not a finite number")
    return name.strip().upper(), number


def print_result(r: RunResult) -> None:
    status = "completed" if r.completed else f"NOT completed within {r.spec.timeout_s:g} s"
    print(f"{r.spec.label()} [{r.transport}]: {status}")
    print(
        f"  tracking error (true position): RMSE {r.rmse_m:.4f} m, MAE {r.mae_m:.4f} m, "
        f"max {r.max_error_m:.3f} m over {r.samples} ticks"
    )
    print(f"  estimate vs truth: RMSE {r.est_rmse_m:.4f} m")
    print(
        f"  mission {r.mission_s:.1f} s; {r.sim_s:.1f} s simulated in {r.wall_s:.1f} s "
        f"(×{r.rtf:.1f}); overruns {r.overruns}, frames dropped {r.frames_dropped}, "
        f"wall contacts {r.wall_contacts}"
    )


def _fleet_options(args: argparse.Namespace) -> dict[str, Any]:
    return {
        "zenoh_router": args.zenoh_router,
        "zenoh_acl": args.zenoh_acl,
        "signing_key": args.signing_key,
    }


def cmd_run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    spec = spec_from_args(args, parser)
    if args.inprocess:
        result = run_inprocess(spec)
    elif args.run_dir is not None:
        result = run_processes(spec, args.run_dir, **_fleet_options(args))
    else:
        with tempfile.TemporaryDirectory(prefix="dolphin-sitl-") as tmp:
            result = run_processes(spec, Path(tmp), **_fleet_options(args))
    print_result(result)
    if args.json is not None:
        args.json.write_text(result.to_json() + "\n")
        print(f"wrote {args.json}")
    if args.plot is not None:
        from sitl_runner.figures import plot_run

        plot_run(result, args.plot)
        print(f"wrote {args.plot}")
    return 0 if result.completed else 1


def cmd_sweep(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    args.sweep_params, args.param = args.param, []
    base = spec_from_args(args, parser)
    try:
        grid = parse_grid(args.sweep_params)
    except ValueError as exc:
        parser.error(str(exc))
    results = run_sweep(base, grid, args.seeds, args.jobs, args.scheduler)
    write_csv(args.out, results)
    print(f"wrote {args.out}; best first (mean over {args.seeds} seed(s)):")
    for row in rank(results, grid)[:10]:
        flag = "" if row.completed else "  (not all completed)"
        print(f"  RMSE {row.rmse_m:.4f} m  MAE {row.mae_m:.4f} m  {json.dumps(row.point)}{flag}")
    return 0


def cmd_experiment(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from sitl_runner.experiment import run_experiment

    if args.timeout <= 0:
        parser.error("--timeout must be positive")
    try:
        steer_on, amp_mode, params = _steering(args)
        settings = ExperimentSettings(
            seeds=args.seeds,
            feedback=args.feedback,
            plant_models=args.models,
            cross_currents_mps=args.currents,
            steer_on=steer_on,
            amp_mode=amp_mode,
            run_up_s=args.run_up,
            timeout_s=args.timeout,
            params=params,
        )
        RunSpec(run_up_s=settings.run_up_s, params=settings.params)  # the same checks as a run
    except ValueError as exc:
        parser.error(str(exc))
    results = run_experiment(args.out, settings, jobs=args.jobs, scheduler=args.scheduler)
    if args.animate:
        from sitl_runner.animation import animate_experiment, animated_runs

        animate_experiment(args.out, animated_runs(settings))
    done = sum(r.completed for r in results)
    print(f"{len(results)} runs, {done} completed; results in {args.out}/:")
    for name in ("table2.md", "table2.csv", "summary.md", "forest.png", "fig8_1.75L.png"):
        print(f"  {args.out / name}")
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
    return 0


def where_to_connect(gcs_urls: Sequence[str]) -> str:
    """What to run against the vehicle's outputs: the first for a live view or a stock GCS,
    the second for dolphin-gcs's commands — each tool on a port of its own, so that none
    takes the datagrams another waits for."""
    ports = [int(url.rsplit(":", 1)[-1]) for url in gcs_urls]

    def at(port: int, default: int) -> str:
        return "" if port == default else f" --connect udpin:127.0.0.1:{port}"

    live = ports[0]
    lines = [
        f"  connect a ground station on UDP port {live}: `dolphin-gcs monitor{at(live, 14550)}`"
        f", `dolphin-gcs web{at(live, 14550)}` or `mavproxy.py --master udpin:127.0.0.1:{live}`"
    ]
    if len(ports) > 1:
        command = ports[1]
        lines.append(
            f"  commands on UDP port {command}: `dolphin-gcs upload{at(command, 14551)}`, "
            "then arm, start, param get …"
        )
    else:
        lines.append("  (one output: one ground-station tool at a time; --gcs adds more)")
    lines += [f"  another ground station on UDP port {port}" for port in ports[2:]]
    return "\n".join(lines)


def cmd_launch(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    try:
        x, y, psi = (float(v) for v in args.start.split(","))
        scenario = Scenario(
            seed=args.seed,
            x_m=x,
            y_m=y,
            psi_deg=psi,
            current_n_mps=parse_pair(args.current, "--current"),
            gps_dropouts_s=tuple(parse_window(w) for w in args.gps_dropout),
            gps_outliers_s=tuple(parse_window(w) for w in args.gps_outliers),
            plant_model=args.model,
        )
    except ValueError as exc:
        parser.error(str(exc))
    if not (math.isfinite(args.speedup) and args.speedup > 0):
        parser.error("--speedup must be a positive number")
    try:
        default = instance(args.instance)
    except ValueError as exc:
        parser.error(str(exc))
    config = SitlConfig(
        run_dir=args.run_dir if args.run_dir is not None else default.run_dir,
        sysid=args.sysid if args.sysid is not None else default.sysid,
        zenoh_port=args.zenoh_port if args.zenoh_port is not None else default.zenoh_port,
        gcs_urls=tuple(args.gcs) if args.gcs else default.gcs_urls,
        realtime=not args.lockstep,
        speedup=args.speedup,
        scenario=scenario,
        **_fleet_options(args),
    )
    args.sysid, args.run_dir = config.sysid, config.run_dir
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    procs = SitlProcesses(config)
    procs.start()
    try:
        procs.wait_ready()
    except (ProcessDied, TimeoutError) as exc:
        print(f"dolphin-sitl: {exc}", file=sys.stderr)
        procs.stop()
        return 1
    timing = "lockstep" if args.lockstep else f"real time ×{args.speedup:g}"
    print(
        f"dolphin-sitl: vehicle {args.sysid} running ({timing}); logs and state in "
        f"{args.run_dir}\n{where_to_connect(config.gcs_urls)}\n"
        "  Ctrl-C stops both processes.",
        flush=True,
    )
    try:
        while not stop.wait(0.5):
            procs.check_alive()
    except ProcessDied as exc:
        print(f"dolphin-sitl: {exc}", file=sys.stderr)
        procs.stop()
        return 1
    codes = procs.stop()
    print(f"dolphin-sitl: stopped ({codes})")
    return 0 if all(code in (0, None) for code in codes.values()) else 1


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in (*SUBCOMMANDS, "-h", "--help"):
        argv.insert(0, "launch")
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = {
        "launch": cmd_launch,
        "run": cmd_run,
        "sweep": cmd_sweep,
        "experiment": cmd_experiment,
        "tune": cmd_tune,
    }[args.command]
    return handler(args, parser)


if __name__ == "__main__":
    sys.exit(main())
