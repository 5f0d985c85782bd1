"""The options that `dolphin-sitl`'s commands share — the scenario, the steering, a run —
and their parsers: argparse declarations and value types, and the RunSpec they describe.
Used by `cli` (launch, run, sweep) and `cli_studies` (experiment, tune)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import vehicles
from firmware_py.frame import Frame
from firmware_py.learned.mlp import PolicyFileError, load_policy
from groundstation.cli.common import add_mission_file_option
from sitl_plant.rigid_body import PLANT_MODELS
from sitl_plant.scenario import parse_pair, parse_window
from sitl_runner.run import AMP_MODES, FEEDBACKS, RunSpec, paper_steering
from vehicles.options import add_vehicle_option, vehicle_from_args


def scenario_args(p: argparse.ArgumentParser) -> None:
    add_vehicle_option(p)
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


def steering_args(p: argparse.ArgumentParser) -> None:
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


def choice_list(choices: Sequence[str]) -> Any:
    def parse(text: str) -> tuple[str, ...]:
        values = tuple(v.strip() for v in text.split(",") if v.strip())
        bad = [v for v in values if v not in choices]
        if not values or bad:
            raise argparse.ArgumentTypeError(f"expected some of {', '.join(choices)}, got {text!r}")
        return values

    return parse


def float_list(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from exc
    if not values or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return values


def run_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--guidance", choices=("los", "alos"), default="alos", help="guidance law")
    p.add_argument(
        "--lookahead",
        type=float,
        default=None,
        help="look-ahead Δ in body lengths (default: the vehicle's, 1.75 for the shipped ones)",
    )
    p.add_argument(
        "--amp-control",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="fluke amplitude by eq. 15 (--no-amp-control: maximum amplitude)",
    )
    p.add_argument(
        "--feedback",
        choices=FEEDBACKS,
        default="ekf",
        help="ekf: steer on the EKF over noisy sensors; truth: on ideal sensors (exact fix, "
        "velocity, compass, gyro) with no filter; ideal: the EKF over those ideal sensors",
    )
    scenario_args(p)
    steering_args(p)
    add_mission_file_option(p, "fly this QGC WPL 110 mission instead of the paper's")
    p.add_argument("--timeout", type=float, default=200.0, help="simulated seconds allowed")
    p.add_argument(
        "--inprocess", action="store_true", help="step firmware and plant in one process"
    )
    p.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE",
        help="further firmware parameter for the run (repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--policy", type=Path, metavar="FILE.npz",
        help="fly this learned look-ahead (an MLP weight file; LOS_DELTA_MODE = 2 unless "
        "--param sets it): checked before the run, refused with the reason",
    )  # fmt: skip


def int_list(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers, got {text!r}"
        ) from exc


def name_list(text: str) -> tuple[str, ...]:
    return tuple(v.strip().upper() for v in text.split(",") if v.strip())


def steering_choice(
    args: argparse.Namespace, vehicle: vehicles.Vehicle | None = None
) -> tuple[str, str, tuple[tuple[str, float], ...]]:
    """(steer on, amplitude mode, firmware parameters) from the steering options: the tuned
    defaults, or with --paper-settings the paper's (on the vehicle's own steering joints),
    each overridden by what is given."""
    params = tuple(parse_param(item) for item in args.param)
    if not args.paper_settings:
        return args.steer_on or "course", args.amp_mode or "preview", params
    frame = Frame.from_vehicle(vehicle if vehicle is not None else vehicles.default())
    steer_on, amp_mode, paper = paper_steering(frame)
    return args.steer_on or steer_on, args.amp_mode or amp_mode, (*paper, *params)


def spec_from_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> RunSpec:
    vehicle = vehicle_from_args(args, parser)  # a bad file: every problem, exit 2
    lookahead = args.lookahead
    if lookahead is None:
        lookahead = vehicle.control.lookahead_body_lengths
    policy = getattr(args, "policy", None)
    if policy is not None:
        try:
            load_policy(policy)  # refused here, with the reason, before anything starts
        except PolicyFileError as exc:
            parser.error(f"--policy {exc}")
    try:
        steer_on, amp_mode, params = steering_choice(args, vehicle)
        return RunSpec(
            guidance=args.guidance,
            lookahead_L=lookahead,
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
            vehicle=args.vehicle,
            policy_file=policy,
        )
    except ValueError as exc:
        parser.error(str(exc))


def parse_param(item: str) -> tuple[str, float]:
    name, sep, value = item.partition("=")
    if not sep:
        raise ValueError(f"--param {item!r}: expected NAME=VALUE")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"--param {item!r}: not a finite number")
    return name.strip().upper(), number
