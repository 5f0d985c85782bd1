"""`dolphin-plant` — the plant's command line.

    dolphin-plant run [--lockstep | --realtime [--speedup X]] [options]

runs the plant as a process against a firmware over Zenoh (sitl_plant/run_command.py,
its loops in sitl_plant/process.py);

    dolphin-plant maneuver straight|turning-circle|zigzag [--vehicle V] [--model full|paper|6dof]

runs a standard maneuvering trial open loop with the vehicle's gait (the paper's for the
dolphin), in open water, and prints the measured characteristics (and writes them as JSON
when asked);

    dolphin-plant validate [--vehicle V] [--model full|paper|6dof] [--json FILE] [--plot DIR]

measures the plant against the swimming literature and the vehicle's own references
(sitl_plant/validate.py, its tables and plots sitl_plant/validate_report.py;
docs/validation.md);

    dolphin-plant identify --vehicle FILE --log LOG --fit NAME[,NAME…] --out F --report DIR
    dolphin-plant identify --plan [--vehicle FILE]

fits named coefficients of a vehicle file to a flight log, or prints the manoeuvres to fly
for one (sitl_plant/identify/; docs/identification.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from sitl_plant.gait import Gait
from sitl_plant.identify.command import add_identify_arguments, identify_from_args
from sitl_plant.maneuver import MANEUVERS, ManeuverResult, ManeuverSettings, run_maneuver
from sitl_plant.plant import PlantConfig
from sitl_plant.rigid_body import PLANT_MODELS, SIX_DOF
from sitl_plant.run_command import add_run_arguments, run_from_args
from sitl_plant.validate import ValidationSettings, validate
from sitl_plant.validate_report import format_report, progress_to_stderr, write_plots
from sitl_plant.validate_six_dof import format_six_dof, validate_six_dof
from vehicles import Vehicle
from vehicles.options import add_vehicle_option, vehicle_from_args


def add_model_arguments(parser: argparse.ArgumentParser) -> None:
    """--model and --coriolis: which rigid-body model (sitl_plant/rigid_body.py)."""
    parser.add_argument(
        "--model",
        choices=PLANT_MODELS,
        default="full",
        help="full: articulated body with recoil, reactive forces and Coriolis terms; "
        "paper: eq. 1-5 as the paper writes them (straight-body inertia, Coriolis ignored); "
        "6dof: the articulated body in six degrees of freedom with weight, buoyancy, the free "
        "surface and the floor (sitl_plant/six_dof.py; validate runs its own rows)",
    )
    parser.add_argument(
        "--coriolis",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="override the model's Coriolis-centripetal terms (default: on for full, off for "
        "paper), to test one assumption at a time",
    )


def config_from_args(args: argparse.Namespace, vehicle: Vehicle | None = None) -> PlantConfig:
    """The vehicle's plant (the dolphin's by default) with --model/--coriolis applied."""
    base = PlantConfig() if vehicle is None else PlantConfig.from_vehicle(vehicle)
    base = replace(base, control_period_s=_period_s(vehicle))
    config = base.with_model(args.model)
    return replace(config, rigid_body=replace(config.rigid_body, coriolis=args.coriolis))


def _period_s(vehicle: Vehicle | None) -> float:
    """The control period of the vehicle's controller, in whole µs (the dolphin's 20 ms)."""
    rate = 50 if vehicle is None else vehicle.control.control_rate_hz
    return (1_000_000 // rate) * 1e-6


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for tests and docs)."""
    parser = argparse.ArgumentParser(
        prog="dolphin-plant",
        description="robodolphin SITL plant: physics of the multi-link robotic dolphin.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser(
        "run",
        help="run the plant as a process against dolphin-fw over Zenoh",
        description=(
            "Publish HIL_SENSOR/HIL_GPS frames, apply the firmware's SERVO_OUTPUT_RAW, publish "
            "ground truth (HIL_STATE_QUATERNION). Lockstep by default: the plant waits for "
            "each answer, so runs are deterministic and as fast as both processes allow."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    add_run_arguments(run)
    man = sub.add_parser(
        "maneuver",
        help="run a standard maneuvering trial open loop, in open water",
        description=(
            "Drive the plant open loop with the paper's gait (0.6 Hz, fluke amplitudes "
            "J5/J6/J7 = 20/40/60 deg) in open water (no pool walls) and report steady "
            "speed, turning circle (advance, transfer, tactical and steady diameter) or "
            "zig-zag overshoot angles. Positive --offset-deg bends J1/J3/J4 to starboard."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    man.add_argument("name", choices=MANEUVERS, help="which trial")
    add_vehicle_option(man)
    man.add_argument("--json", type=Path, metavar="FILE", help="also write the results as JSON")
    man.add_argument(
        "--offset-deg",
        type=float,
        default=30.0,
        help="offset of the steering joints ('rudder'; the dolphin's J1, J3, J4) [deg]",
    )
    man.add_argument(
        "--threshold-deg", type=float, default=20.0, help="zig-zag heading threshold [deg]"
    )
    man.add_argument(
        "--frequency-hz", type=float, default=None, help="gait frequency [Hz] (the vehicle's)"
    )
    man.add_argument(
        "--phase-lag-rad",
        type=float,
        default=None,
        help="gait phase lag per joint [rad] (the vehicle's; see sitl_plant/gait.py)",
    )
    add_model_arguments(man)
    val = sub.add_parser(
        "validate",
        help="measure the plant against the swimming literature (docs/validation.md)",
        description=(
            "Open loop, open water, the paper's gait: a CPG-frequency sweep 0.4-2.0 Hz (speed, "
            "stride length, Strouhal number, power to the water, Froude efficiency), turning "
            "circles at the paper's and the largest yaw offset and zig-zags for both models, "
            "momentum in vacuum, and step-size convergence; each against its literature band. "
            "About a minute on two cores."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    add_vehicle_option(val)
    add_model_arguments(val)
    val.add_argument("--json", type=Path, metavar="FILE", help="write the report as JSON")
    val.add_argument("--plot", type=Path, metavar="DIR", help="write the report's plots here")
    val.add_argument(
        "--frequencies",
        type=_frequency_list,
        default=None,
        metavar="F1,F2,...",
        help="CPG frequencies of the sweep [Hz] (default: the vehicle's, and its references')",
    )
    val.add_argument("--workers", type=int, default=2, help="processes to run the trials in")
    ident = sub.add_parser(
        "identify",
        help="fit a vehicle file's coefficients to a flight log (docs/identification.md)",
        description=(
            "Replay the log's servo pulses open loop through the plant, segment by segment "
            "from the measured state, and fit the named coefficients within the vehicle "
            "file's bounds (scipy least squares); report the fit with its bootstrap "
            "uncertainty, what the log cannot determine and the held-out segments' "
            "prediction against the unfitted model; write the fitted vehicle file with its "
            "provenance. --plan prints what to fly to record such a log."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    add_identify_arguments(ident)
    return parser


def _frequency_list(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from exc
    if len(values) < 2 or not all(0.05 <= f <= 50.0 for f in values):
        raise argparse.ArgumentTypeError("need at least two frequencies in 0.05-50 Hz")
    return values


def _format(r: ManeuverResult) -> str:
    lines = [f"maneuver: {r.maneuver}  ({r.world})"]
    lines.append(f"steady straight speed: {r.speed_mps:.3f} m/s = {r.speed_bl_s:.3f} L/s")
    if r.maneuver == "turning-circle":
        lines.append(f"yaw offset: {r.yaw_offset_deg:+.1f} deg -> turns to {r.turn_direction}")
        for label, value in (
            ("advance (90 deg)", r.advance_m),
            ("transfer (90 deg)", r.transfer_m),
            ("tactical diameter (180 deg)", r.tactical_diameter_m),
            ("steady turning diameter", r.turning_diameter_m),
        ):
            lines.append(f"{label}: " + ("n/a" if value is None else f"{value:.3f} m"))
        if r.steady_yaw_rate_deg_s is not None:
            lines.append(f"steady yaw rate: {r.steady_yaw_rate_deg_s:.1f} deg/s")
        lines.append(
            f"turn steady: {r.turn_steady} after {len(r.diameters_per_turn_m or [])} turns"
        )
    if r.maneuver == "zigzag":
        lines.append(f"zig-zag {r.threshold_deg:.0f}/{r.yaw_offset_deg:.0f} deg")
        lines.append(
            "overshoot angles: " + ", ".join(f"{o:.1f} deg" for o in (r.overshoot_deg or []))
        )
    lines.append(f"simulated: {r.sim_time_s:.1f} s")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `dolphin-plant`."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "run":
        return run_from_args(args, parser)
    if args.command == "identify":
        return identify_from_args(args, parser)
    if args.command == "maneuver":
        vehicle = vehicle_from_args(args, parser)
        gait = Gait.of(vehicle)
        if args.frequency_hz is not None:
            gait = replace(gait, frequency_hz=args.frequency_hz)
        if args.phase_lag_rad is not None:
            gait = replace(gait, phase_lag_rad=args.phase_lag_rad)
        settings = ManeuverSettings(
            gait=gait, yaw_offset_deg=args.offset_deg, zigzag_threshold_deg=args.threshold_deg
        )
        config = config_from_args(args, vehicle)
        result = run_maneuver(args.name, settings, config)
        print(_format(result))
        if args.json is not None:
            args.json.write_text(json.dumps(dataclasses.asdict(result), indent=2) + "\n")
            print(f"wrote {args.json}")
    if args.command == "validate":
        if args.workers < 1:
            parser.error("--workers must be ≥ 1")
        vehicle = vehicle_from_args(args, parser)
        v_settings = ValidationSettings.for_vehicle(vehicle)
        if args.frequencies is not None:
            v_settings = replace(v_settings, frequencies_hz=args.frequencies)
        lo, hi = v_settings.fit_range_hz
        if sum(lo <= f <= hi for f in v_settings.frequencies_hz) < 2:
            parser.error(f"need at least two frequencies in the fit range {lo}-{hi} Hz")
        config = config_from_args(args, vehicle)
        if args.model == SIX_DOF:  # its own rows (validate_six_dof.py)
            report = validate_six_dof(config, Gait.of(vehicle))
            print(format_six_dof(report))
            if args.json is not None:
                args.json.parent.mkdir(parents=True, exist_ok=True)
                args.json.write_text(json.dumps(report, indent=2) + "\n")
                print(f"wrote {args.json}")
            return 0
        report = validate(config, v_settings, args.workers, progress_to_stderr)
        print(format_report(report))
        if args.json is not None:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(report, indent=2) + "\n")
            print(f"wrote {args.json}")
        if args.plot is not None:
            for path in write_plots(report, args.plot):
                print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
