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
dolphin-sitl learn --algo ppo|sac --out DIR [--timesteps N] [--budget-s S] [--resume] ...
    train a look-ahead policy on robodolphin/PathFollow-v1 (stable-baselines3, the ``rl``
    extra); hands over to ``python -m robodolphin_gym.train`` (the runner does not import
    the learning package, which imports it), whose --help lists its options.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import tempfile
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sitl_plant.process import ANSWER_WAIT_S
from sitl_plant.scenario import Scenario, parse_pair, parse_window
from sitl_runner.cli_options import run_args, scenario_args, spec_from_args
from sitl_runner.cli_studies import add_study_parsers, cmd_experiment, cmd_tune
from sitl_runner.instances import instance
from sitl_runner.launcher import ProcessDied, SitlConfig, SitlProcesses
from sitl_runner.run import RunResult, run_inprocess, run_processes
from sitl_runner.sweep import parse_grid, rank, run_sweep, write_csv
from vehicles.options import vehicle_from_args

SUBCOMMANDS = ("launch", "run", "sweep", "experiment", "tune", "learn")
LEARN_MODULE = "robodolphin_gym.train"  # dolphin-sitl learn hands over to it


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


def _answer_wait_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--answer-wait-ms", type=float, metavar="MS",
        help="real time: the plant waits for a late answer from the firmware while it has "
        f"been silent less than this [ms of wall clock] (dolphin-plant's default "
        f"{ANSWER_WAIT_S * 1e3:g}): on a busy machine the pace slips instead of the vehicle "
        "flying on stale commands; 0 = never wait, the plain wall clock of before",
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
    _answer_wait_arg(launch)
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
    scenario_args(launch)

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
    run_args(run)
    run.add_argument("--json", type=Path, metavar="FILE", help="write the result as JSON")
    run.add_argument("--plot", type=Path, metavar="FIG.png", help="plot track over path")
    run.add_argument("--run-dir", type=Path, help="keep the processes' logs here")
    run.add_argument(
        "--speedup", type=float, metavar="X",
        help="the processes in real time at this speed-up instead of lockstep (a busy "
        "machine may not keep it: the vehicle then says so, and the result shows the pace)",
    )  # fmt: skip
    _answer_wait_arg(run)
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
    run_args(sweep)
    sweep.add_argument("--seeds", type=int, default=1, help="seeds 0…K−1 per combination")
    sweep.add_argument("--out", type=Path, default=Path("sweep.csv"), help="CSV of every run")
    sweep.add_argument("--jobs", type=int, default=0, help="parallel runs; 0 = all cores")
    sweep.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask cluster instead"
    )

    add_study_parsers(sub)
    sub.add_parser(
        "learn",
        add_help=False,
        help="train a look-ahead policy (PPO, SAC) on PathFollow-v1: `dolphin-sitl learn --help`",
    )
    return parser


def print_result(r: RunResult) -> None:
    status = "completed" if r.completed else f"NOT completed within {r.spec.timeout_s:g} s"
    print(f"{r.spec.label()} [{r.transport}]: {status}")
    if not r.completed:
        print(f"  why: {r.why_not_completed()}")
    elif r.failsafes:
        print("  failsafes: " + "; ".join(f.describe() for f in r.failsafes))
    if r.fence_clearances:
        print(f"  the fence steered clear of a wall {r.fence_clearances}×; the mission went on")
    print(
        f"  tracking error (true position): RMSE {r.rmse_m:.4f} m, MAE {r.mae_m:.4f} m, "
        f"max {r.max_error_m:.3f} m over {r.samples} ticks"
    )
    if math.isfinite(r.depth_rmse_m):  # depth was controlled (DEPTH_HOLD, a 3-D mission)
        print(
            f"  depth error (true, at the pressure port): RMSE {r.depth_rmse_m:.4f} m, "
            f"max {r.depth_max_error_m:.3f} m"
        )
    print(f"  estimate vs truth: RMSE {r.est_rmse_m:.4f} m")
    print(
        f"  mission {r.mission_s:.1f} s; {r.sim_s:.1f} s simulated in {r.wall_s:.1f} s "
        f"(×{r.rtf:.1f}); overruns {r.overruns}, frames dropped {r.frames_dropped}, "
        f"wall contacts {r.wall_contacts}"
    )
    if r.transport.startswith("zenoh-realtime"):
        print(
            f"  real time: the plant's pace ×{r.plant_pace:.2f}; it waited for late answers "
            f"{r.answer_waits}× ({r.answer_wait_s:.2f} s of wall clock)"
        )


def _fleet_options(args: argparse.Namespace) -> dict[str, Any]:
    return {
        "zenoh_router": args.zenoh_router,
        "zenoh_acl": args.zenoh_acl,
        "signing_key": args.signing_key,
    }


def cmd_run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    spec = spec_from_args(args, parser)
    if args.speedup is not None and (args.inprocess or not args.speedup > 0.0):
        parser.error("--speedup takes a positive number, and the processes (not --inprocess)")
    if args.answer_wait_ms is not None and not (
        math.isfinite(args.answer_wait_ms) and args.answer_wait_ms >= 0 and args.speedup
    ):
        parser.error("--answer-wait-ms takes a number of milliseconds >= 0, with --speedup")
    options = {
        **_fleet_options(args), "speedup": args.speedup, "answer_wait_ms": args.answer_wait_ms
    }  # fmt: skip
    if args.inprocess:
        result = run_inprocess(spec)
    elif args.run_dir is not None:
        result = run_processes(spec, args.run_dir, **options)
    else:
        with tempfile.TemporaryDirectory(prefix="dolphin-sitl-") as tmp:
            result = run_processes(spec, Path(tmp), **options)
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
    vehicle_from_args(args, parser)  # a bad vehicle file: every problem, exit 2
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
            vehicle=args.vehicle,
        )
    except ValueError as exc:
        parser.error(str(exc))
    if not (math.isfinite(args.speedup) and args.speedup > 0):
        parser.error("--speedup must be a positive number")
    if args.answer_wait_ms is not None and not (
        math.isfinite(args.answer_wait_ms) and args.answer_wait_ms >= 0
    ):
        parser.error("--answer-wait-ms takes a number of milliseconds >= 0")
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
        answer_wait_ms=args.answer_wait_ms,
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
    if argv[0] == "learn":  # the same process becomes the trainer: its output, its exit code
        os.execv(sys.executable, [sys.executable, "-m", LEARN_MODULE, *argv[1:]])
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
