"""dolphin-sitl — the simulator launcher users run (as ArduPilot's sim_vehicle.py is).

dolphin-sitl [launch] [--speedup X | --lockstep] [options]
    start dolphin-plant and dolphin-fw, print where a ground station connects, stop
    both on Ctrl-C; exits non-zero with the dead process's log if either dies.
dolphin-sitl run [--guidance los|alos] [--lookahead 1.75] [--amp-control] ...
    one complete run of the paper's mission; prints (and writes) RMSE/MAE and more.
dolphin-sitl sweep --param NAME=V1,V2,... [run options] [--seeds K] [--out FILE.csv]
    the same run over a grid of firmware parameters, ranked by RMSE: the tuning
    procedure the repository keeps (README, "Tuning").
dolphin-sitl experiment --out DIR [--feedback ekf|truth] [--seeds K] [--scheduler URL]
    the paper's study (Table II, Fig. 8) over the 12-configuration grid; ``make run``.
    (``dolphin-gcs experiment``, its first name, hands over to this command.)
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

from sitl_plant.scenario import Scenario, parse_pair, parse_window
from sitl_runner.instances import instance
from sitl_runner.launcher import ProcessDied, SitlConfig, SitlProcesses
from sitl_runner.run import RunResult, RunSpec, run_inprocess, run_processes
from sitl_runner.sweep import parse_grid, rank, run_sweep, write_csv

SUBCOMMANDS = ("launch", "run", "sweep", "experiment")
EXPERIMENT_HELP = (
    "Reproduce the paper's study: look-ahead 1.5/1.75/2.0 L x LOS/ALOS x maximum "
    "amplitude/amplitude control, simulated in parallel; writes Table II (Markdown, CSV), "
    "the Fig. 8 plots and a summary of where the results agree with the paper."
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
    p.add_argument("--mission", type=Path, metavar="FILE", help="QGC WPL 110 mission file")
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
        help="vehicle N of several (ArduPilot's -I): sysid 1+N, GCS port 14550+10N, Zenoh "
        "port 7450+10N, run directory dolphin-sitl-N; explicit options below win",
    )  # fmt: skip
    launch.add_argument("--sysid", type=int, help="MAVLink system id (default 1 + N)")
    launch.add_argument(
        "--gcs",
        help="the firmware's ground-station link (default udpout:127.0.0.1:14550+10N; a GCS "
        "listens on udpin there)",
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
        help="the paper's study: Table II and Fig. 8",
        description=EXPERIMENT_HELP,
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
    p.add_argument(
        "--animate",
        action="store_true",
        help="also a video per look-ahead (ALOS with amplitude control, seed 0): "
        "anim_<Δ>L.mp4, its run in run_<Δ>L/ (1–2 minutes each)",
    )
    return parser


def spec_from_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> RunSpec:
    try:
        params = tuple(_param(item) for item in args.param)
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

    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    if args.timeout <= 0:
        parser.error("--timeout must be positive")
    results = run_experiment(
        args.out,
        feedback=args.feedback,
        seeds=args.seeds,
        jobs=args.jobs,
        scheduler=args.scheduler,
        timeout_s=args.timeout,
    )
    if args.animate:
        from sitl_runner.animation import animate_experiment
        from sitl_runner.experiment import LOOKAHEADS_L

        animate_experiment(args.out, LOOKAHEADS_L, args.feedback, args.timeout)
    done = sum(r.completed for r in results)
    print(f"{len(results)} runs, {done} completed; results in {args.out}/:")
    for name in ("table2.md", "table2.csv", "summary.md", "fig8_1.5L.png", "fig8_1.75L.png",
                 "fig8_2.0L.png"):  # fmt: skip
        print(f"  {args.out / name}")
    print((args.out / "table2.md").read_text().split("## The whole grid")[0].strip())
    return 0 if done == len(results) else 1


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
        gcs_url=args.gcs if args.gcs is not None else default.gcs_url,
        realtime=not args.lockstep,
        speedup=args.speedup,
        scenario=scenario,
        **_fleet_options(args),
    )
    args.gcs, args.sysid, args.run_dir = config.gcs_url, config.sysid, config.run_dir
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
    port = args.gcs.rsplit(":", 1)[-1]
    timing = "lockstep" if args.lockstep else f"real time ×{args.speedup:g}"
    print(
        f"dolphin-sitl: vehicle {args.sysid} running ({timing}); logs and state in "
        f"{args.run_dir}\n"
        f"  connect a ground station on UDP port {port}: `dolphin-gcs monitor`, or "
        f"`mavproxy.py --master udpin:127.0.0.1:{port}`\n  Ctrl-C stops both processes.",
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
    }[args.command]
    return handler(args, parser)


if __name__ == "__main__":
    sys.exit(main())
