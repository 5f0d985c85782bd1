"""`dolphin-plant run`'s command line: the options, the scenario they describe, and the
process that runs the plant against one firmware over Zenoh (the loops are
sitl_plant/process.py's ``PlantRunner``).

Exit codes: 0 done, 2 bad options, 3 a ``PeerTimeout`` (the firmware stopped or never
started answering, or the hold at t = 0 was never released), 4 the Zenoh listen endpoint
is taken (a launcher picks another port).
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
from dataclasses import replace
from pathlib import Path

import numpy as np

from mavzenoh import FrameLink, VehicleKeys
from mavzenoh.cli import add_zenoh_arguments, endpoints_from_args
from sitl_plant.hil import HilEncoder, Home
from sitl_plant.plant import Plant
from sitl_plant.plant import step as plant_step
from sitl_plant.process import ANSWER_WAIT_S, PlantRunner, RunOptions, TruthLog
from sitl_plant.rigid_body import PLANT_MODELS
from sitl_plant.scenario import Scenario, parse_pair, parse_window
from vehicles.options import add_vehicle_option, vehicle_from_args

EXIT_PEER_TIMEOUT = 3
EXIT_ADDRESS_IN_USE = 4  # the Zenoh listen endpoint is taken (a launcher picks another)
LISTENING_BANNER = "dolphin-plant: listening"


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sysid", type=int, default=1, help="the simulated vehicle's system id")
    add_zenoh_arguments(parser, default_role="listen")
    timing = parser.add_mutually_exclusive_group()
    timing.add_argument(
        "--lockstep", dest="realtime", action="store_false", help="wait for every answer (default)"
    )
    timing.add_argument("--realtime", action="store_true", help="step on the wall clock")
    parser.set_defaults(realtime=False)
    parser.add_argument(
        "--speedup", type=float, default=1.0, help="real time: simulated seconds per wall second"
    )
    parser.add_argument(
        "--answer-wait-ms",
        type=float,
        default=ANSWER_WAIT_S * 1e3,
        metavar="MS",
        help="real time: when a period ends with no answer to its frame, wait for it while "
        "the firmware has been silent less than this [ms of wall clock] "
        "(the pace slips, counted in the stats, instead of the vehicle flying on stale "
        "commands on a busy machine); a paused or killed firmware costs one wait, then the "
        "plant steps on the wall clock; 0 = never wait, the plain wall clock of before",
    )
    parser.add_argument(
        "--duration", type=float, default=0.0, help="stop after this simulated time [s]; 0 = never"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    parser.add_argument(
        "--loop-hz",
        type=int,
        default=None,
        help="frames per second: the firmware's SCHED_LOOP_HZ (dolphin-fw refuses to run "
        "against another period); default: the vehicle's control rate",
    )
    parser.add_argument(
        "--clock-start",
        type=float,
        default=0.0,
        metavar="S",
        help="start the simulation clock here [s], e.g. just before 4294.967296 s, where "
        "SERVO_OUTPUT_RAW.time_usec (uint32) wraps",
    )
    parser.add_argument(
        "--start", default="1,1,0", metavar="X,Y,PSI", help="start pose: NED metres, heading deg"
    )
    parser.add_argument(
        "--current", default="0,0", metavar="VN,VE", help="uniform current, NED [m/s]"
    )
    parser.add_argument("--gps-sigma", type=float, default=0.1, help="GPS noise per axis [m]")
    parser.add_argument("--gps-rate", type=float, default=5.0, help="GPS fix rate [Hz]")
    parser.add_argument(
        "--gps-dropout", action="append", default=[], metavar="START:END",
        help="no GPS fix in this window of simulated time [s] (repeatable)",
    )  # fmt: skip
    parser.add_argument(
        "--gps-outliers", action="append", default=[], metavar="START:END",
        help="GPS outlier burst in this window [s] (repeatable)",
    )  # fmt: skip
    parser.add_argument(
        "--outlier-sigma", type=float, default=3.0, help="error of fixes in a burst [m]"
    )
    parser.add_argument(
        "--outlier-rate", type=float, default=0.0, help="random outlier bursts per second"
    )
    parser.add_argument(
        "--outlier-duration", type=float, default=0.1, help="length of a random burst [s]"
    )
    parser.add_argument(
        "--ideal-sensors", action="store_true", help="exact fixes at the control rate, no noise"
    )
    parser.add_argument("--open-water", action="store_true", help="no pool walls")
    parser.add_argument(
        "--model",
        choices=PLANT_MODELS,
        default="full",
        help="rigid-body model: full (articulated, recoil, Coriolis) or paper (eq. 1-5 as written)",
    )
    add_vehicle_option(parser)
    parser.add_argument(
        "--home", default=None, metavar="LAT,LON,ALT", help="WGS84 position of the NED origin"
    )
    parser.add_argument("--truth-log", type=Path, help="write full-precision truth as CSV")
    parser.add_argument("--stats-json", type=Path, help="write the run report as JSON on exit")
    parser.add_argument(
        "--start-paused",
        action="store_true",
        help=(
            "lockstep: after the first frame is answered, hold the clock at t = 0 until "
            "SIGUSR1 (a launcher uploads and starts a mission at a deterministic time)"
        ),
    )
    parser.add_argument(
        "--peer-timeout",
        type=float,
        default=10.0,
        help="lockstep: wall seconds without an answer that end the run with an error",
    )
    parser.add_argument(
        "--startup-timeout",
        type=float,
        default=RunOptions.startup_timeout_s,
        help="lockstep: wall seconds allowed for the firmware's first answer and for the "
        "hold of --start-paused; past them the run ends with the peer-timeout exit code",
    )
    parser.add_argument(
        "--resend",
        type=float,
        default=RunOptions.resend_s,
        help="lockstep: wall seconds before an unanswered frame is sent again",
    )
    parser.add_argument(
        "--allow-remote", action="store_true", help="accept Zenoh endpoints off loopback"
    )


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    x, y, psi = (float(v) for v in args.start.split(","))
    return Scenario(
        seed=args.seed,
        x_m=x,
        y_m=y,
        psi_deg=psi,
        current_n_mps=parse_pair(args.current, "--current"),
        ideal_sensors=args.ideal_sensors,
        gps_sigma_m=args.gps_sigma,
        gps_rate_hz=args.gps_rate,
        gps_dropouts_s=tuple(parse_window(w) for w in args.gps_dropout),
        gps_outliers_s=tuple(parse_window(w) for w in args.gps_outliers),
        gps_outlier_sigma_m=args.outlier_sigma,
        gps_outlier_rate_hz=args.outlier_rate,
        gps_outlier_duration_s=args.outlier_duration,
        open_water=args.open_water,
        loop_hz=args.loop_hz,
        plant_model=args.model,
        vehicle=args.vehicle,
    )


def run_from_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    vehicle_from_args(args, parser)  # a bad vehicle file: every problem, exit 2
    try:
        scenario = scenario_from_args(args)
        home = Home(*(float(v) for v in args.home.split(","))) if args.home else Home()
        keys = VehicleKeys(args.sysid)
        endpoints = endpoints_from_args(args, "listen", args.allow_remote)
        if not (math.isfinite(args.speedup) and args.speedup > 0):
            raise ValueError("--speedup must be a positive number")
        if not (math.isfinite(args.answer_wait_ms) and args.answer_wait_ms >= 0):
            raise ValueError("--answer-wait-ms must be a number of milliseconds >= 0")
    except (ValueError, TypeError) as exc:
        parser.error(str(exc))
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    paused = threading.Event()
    if args.start_paused:
        paused.set()
        signal.signal(signal.SIGUSR1, lambda *_: paused.clear())
    initial = scenario.initial_state()
    if args.clock_start:
        if not (math.isfinite(args.clock_start) and args.clock_start > 0):
            parser.error("--clock-start must be a positive number of seconds")
        initial = replace(initial, time_usec=round(args.clock_start * 1e6))
    plant = Plant(scenario.plant_config(), seed=scenario.seed, initial=initial)
    # One step of a throw-away copy, servos at trim: numba loads the compiled step from its
    # cache on the first call (0.1–0.2 s), which belongs to start-up, before "listening".
    trim = np.full(len(plant.state.theta_rad), 1500.0)
    plant_step(plant.state, trim, plant.config.control_period_s, plant.config)
    for name in ("peer_timeout", "startup_timeout", "resend"):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0):
            parser.error(f"--{name.replace('_', '-')} must be a positive number of seconds")
    options = RunOptions(
        duration_s=args.duration,
        resend_s=args.resend,
        peer_timeout_s=args.peer_timeout,
        startup_timeout_s=args.startup_timeout,
        speedup=args.speedup,
        answer_wait_s=args.answer_wait_ms * 1e-3,
    )
    truth_log = TruthLog(args.truth_log)
    mode = f"real time ×{args.speedup:g}" if args.realtime else "lockstep"
    print(
        f"dolphin-plant: vehicle {args.sysid} ({scenario.vehicle}), {mode}, "
        f"{scenario.plant_model} model, "
        f"seed {scenario.seed}, "
        f"Zenoh {', '.join(endpoints.listen + endpoints.connect)}",
        flush=True,
    )
    try:
        link = FrameLink(endpoints, [keys.sensors, keys.truth], [keys.servo])
    except Exception as exc:  # zenoh.ZError; the message names the cause
        in_use = "Address already in use" in str(exc)
        print(f"dolphin-plant: error: {exc}", file=sys.stderr, flush=True)
        return EXIT_ADDRESS_IN_USE if in_use else 1
    print(f"{LISTENING_BANNER} ({', '.join(endpoints.listen) or 'client'})", flush=True)
    with link:
        runner = PlantRunner(
            plant, link, keys.sensors, keys.truth, HilEncoder(args.sysid, home), options,
            truth_log=truth_log, stop=stop.is_set, paused=paused,
        )  # fmt: skip
        try:
            report = runner.run_realtime() if args.realtime else runner.run_lockstep()
        finally:
            truth_log.close()
    if args.stats_json is not None:
        args.stats_json.write_text(report.to_json())
    c = report.counters
    print(
        f"dolphin-plant: {report.elapsed_s:.2f} s simulated in {report.wall_s:.2f} s "
        f"(×{report.rtf:.1f}); frames {c.frames_sent}, answers {c.answers}, "
        f"dropped {c.dropped}, late {c.answers_late}",
        flush=True,
    )
    if not report.kept_up and not report.error:
        print(
            f"dolphin-plant: warning: real time ×{args.speedup:g} not kept: ×{report.pace:.2f} "
            f"reached, {report.overruns} of {report.steps} steps started late, "
            f"{report.answer_waits} waited {report.answer_wait_s:.2f} s for the firmware's "
            "answers — the machine "
            "is too busy for this speed-up (lower --speedup, or run in lockstep)",
            file=sys.stderr,
            flush=True,
        )
    if report.error:
        print(f"dolphin-plant: error: {report.error}", file=sys.stderr, flush=True)
        return EXIT_PEER_TIMEOUT
    return 0
