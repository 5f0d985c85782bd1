"""``dolphin-plant identify``: its options and what it does with them.

    dolphin-plant identify --vehicle FILE --log LOG --fit NAME[,NAME…] --out fitted.toml
                           --report DIR
    dolphin-plant identify --plan [--vehicle FILE]

Every bad input — a log that is missing, unreadable, of another vehicle or shorter than one
segment, a ``--fit`` name the file does not have or has no bounds for, bounds with lower ≥
upper — ends the command with the reason and exit code 2, before anything is written.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import tomllib
from pathlib import Path

import vehicles
from sitl_plant.identify.fit import FitInputError, Replayer, coefficients_for, default_workers, fit
from sitl_plant.identify.logs import LogError, read_log
from sitl_plant.identify.report import (
    fitted_file_text,
    held_out,
    provenance_of,
    report_data,
    write_fitted,
    write_report,
)
from sitl_plant.identify.segments import SegmentSettings, cut
from vehicles.maneuvers import identification_programme, programme_duration_s
from vehicles.options import add_vehicle_option, vehicle_from_args

EXIT_BAD_INPUT = 2


def add_identify_arguments(p: argparse.ArgumentParser) -> None:
    add_vehicle_option(p)
    p.add_argument(
        "--plan",
        action="store_true",
        help="print the manoeuvre programme to fly and record (the firmware flies it in its "
        "SYSID mode), then exit",
    )
    p.add_argument("--log", type=Path, metavar="LOG", help="the flight log: a .tlog or a .csv")
    p.add_argument(
        "--fit",
        metavar="NAME[,NAME…]",
        help="the coefficients to fit, by name (hull.cross_flow_cn, hull.form_factor, "
        "foils.fluke.lift_slope_per_rad, joints.*.servo.bandwidth_radps, …); their bounds "
        "come from the vehicle file's [identification]",
    )
    p.add_argument("--out", type=Path, metavar="FILE", help="write the fitted vehicle file here")
    p.add_argument("--report", type=Path, metavar="DIR", help="write the report and plots here")
    p.add_argument("--sysid", type=int, default=None, help="the vehicle's system id in the log")
    p.add_argument("--segment-s", type=float, default=3.0, help="length of a segment [s]")
    p.add_argument("--lead-s", type=float, default=2.0, help="each segment's lead-in [s]")
    p.add_argument(
        "--holdout-every", type=int, default=4, help="hold out every n-th segment to judge the fit"
    )
    p.add_argument(
        "--workers", type=int, default=default_workers(), help="processes to replay segments in"
    )
    p.add_argument("--bootstrap", type=int, default=200, help="bootstrap replicates")
    p.add_argument("--max-replays", type=int, default=60, help="the optimiser's budget")
    p.add_argument("--seed", type=int, default=0, help="the bootstrap's seed")


def _fail(message: str) -> int:
    print(f"dolphin-plant identify: error: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


def print_plan(vehicle: vehicles.Vehicle) -> None:
    steps = identification_programme(vehicle)
    print(f"Identification programme for {vehicle.name} ({vehicle.key}):")
    t = 0.0
    for i, s in enumerate(steps, 1):
        print(f"  {i}. t = {t:5.0f} s  {s.describe()}")
        t += s.duration_s
    rate = vehicle.control.control_rate_hz
    print(
        f"Total {programme_duration_s(steps):.0f} s, in open water (its straight runs are "
        "longer than a pool). The firmware flies it in mode SYSID (dolphin-gcs arm; "
        "dolphin-gcs mode SYSID); record it with the pulses and the pose at the control "
        f"rate: dolphin-gcs record --stream-hz {2 * rate} FILE.tlog (twice the rate: the "
        "vehicle's link loop then sends them every loop; docs/identification.md)."
    )


def identify_from_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    vehicle = vehicle_from_args(args, parser)  # a bad file: every problem, exit 2
    if args.plan:
        print_plan(vehicle)
        return 0
    missing = [o for o, v in (("--log", args.log), ("--fit", args.fit)) if v is None]
    if missing:
        return _fail(f"{' and '.join(missing)} needed (or --plan)")
    if args.out is None and args.report is None:
        return _fail("nothing to write: give --out FILE, --report DIR or both")
    if args.segment_s <= 0 or args.lead_s < 0 or args.workers < 1 or args.bootstrap < 0:
        return _fail("--segment-s must be > 0, --lead-s ≥ 0, --workers ≥ 1, --bootstrap ≥ 0")
    base = vehicles.resolve(args.vehicle)
    base_text = base.read_text(encoding="utf-8")
    doc = tomllib.loads(base_text)
    names = [n.strip() for n in args.fit.split(",") if n.strip()]
    if not names:
        return _fail("--fit names no coefficient")
    try:
        coefs = coefficients_for(doc, vehicle, names)
        log = read_log(args.log, vehicle, args.sysid)
        period = (1_000_000 // vehicle.control.control_rate_hz) * 1e-6
        settings = SegmentSettings(
            length_s=args.segment_s, lead_s=args.lead_s, holdout_every=max(args.holdout_every, 0)
        )
        segments = cut(log, period, settings)
    except (FitInputError, LogError) as exc:
        return _fail(str(exc))
    which = [s.index for s in segments if not s.held_out]
    if not which:
        return _fail(f"{log.source}: every segment is held out: lower --holdout-every")
    print(
        f"{log.source}: {log.duration_s:.1f} s, pulses at {log.pulse_rate_hz:.1f} Hz; "
        f"{len(which)} segments to fit, {len(segments) - len(which)} held out; "
        f"the log's faults: {log.counts.describe()}",
        file=sys.stderr,
    )
    with Replayer(doc, coefs, segments, args.workers) as replayer:
        result = fit(
            replayer,
            which,
            replicates=args.bootstrap,
            seed=args.seed,
            max_nfev=args.max_replays,
            progress=lambda text: print(f"  {text}", file=sys.stderr),
        )
    judged = held_out(doc, coefs, result, segments)
    data = report_data(log, coefs, result, judged, segments)
    for c, value, free, std in zip(coefs, result.values, result.free, result.std, strict=True):
        status = "fitted" if free else f"kept (not identifiable: {result.reasons[c.name]})"
        print(f"{c.name}: {c.prior:.4g} → {value:.4g} ± {std:.2g}  {status}")
    if judged.prior:
        h = data["held_out"]
        print(
            f"held out: drift {h['file']['drift_m_per_10s']:.3f} → "
            f"{h['fitted']['drift_m_per_10s']:.3f} m per 10 s (ratio {h['drift_ratio']:.2f}), "
            f"speed error {h['file']['speed_error_pct']:.1f} → "
            f"{h['fitted']['speed_error_pct']:.1f} %"
        )
    if args.report is not None:
        for path in write_report(args.report, data, judged, segments):
            print(f"wrote {path}")
    if args.out is not None:
        command = "dolphin-plant identify " + " ".join(shlex.quote(a) for a in sys.argv[2:])
        provenance = provenance_of(
            log, args.log, base, command, len(which), len(segments) - len(which)
        )
        text = fitted_file_text(base_text, coefs, result, provenance)
        try:
            write_fitted(args.out, text)
        except vehicles.VehicleFileError as exc:  # pragma: no cover - a bug, not bad input
            return _fail(f"the fitted file would not load: {exc}")
        print(f"wrote {args.out}")
    return 0
