"""Mission commands: upload (the paper's sine path or a QGC WPL file), download, clear."""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from firmware_py.guidance.path import (
    DEFAULT_POINTS,
    PAPER_AMPLITUDE_M,
    PAPER_BODY_LENGTH_M,
    PAPER_LENGTH_M,
    PAPER_PERIODS,
    paper_path_for,
)
from groundstation.cli.common import (
    EXIT_OK,
    Adder,
    UsageError,
    _home_arg,
    _pair,
    _positive,
    _progress,
    _vehicle_home,
    add_mission_file_option,
    connect,
)
from groundstation.client.errors import GcsError
from groundstation.mission import (
    Waypoint,
    WplError,
    read_wpl,
    sine_mission,
    write_wpl,
)


def cmd_upload(args: argparse.Namespace) -> int:
    items: list[Waypoint] = []
    if args.mission is not None:  # read before connecting: a bad file is a usage error at once
        try:
            items = read_wpl(args.mission)
        except (OSError, WplError) as exc:
            raise UsageError(str(exc)) from None
    with connect(args) as s:
        c = s.client
        if args.mission is not None:
            source = str(args.mission)
        else:
            home = _vehicle_home(c, args.home)
            if args.origin is None or args.heading is None:
                north, east, heading = c.wait_pose(home, args.timeout)
            if args.origin is not None:
                north, east = args.origin
            if args.heading is not None:
                heading = math.radians(args.heading)
            if args.amplitude is None or args.length is None:  # the paper's in its body lengths
                try:
                    body = float(c.param_get("VEH_LENGTH").value)
                except GcsError:  # a vehicle that does not say: the paper's metres
                    body = PAPER_BODY_LENGTH_M
                amplitude, length = paper_path_for(body)
                args.amplitude = amplitude if args.amplitude is None else args.amplitude
                args.length = length if args.length is None else args.length
            items = sine_mission(
                north,
                east,
                heading,
                home,
                amplitude_m=args.amplitude,
                periods=args.periods,
                length_m=args.length,
                n_points=args.points,
                radius_m=args.radius,
            )
            source = (
                f"sine path A={args.amplitude:g} m, N={args.periods:g}, L={args.length:g} m, "
                f"n={args.points} from north {north:.2f} m, east {east:.2f} m, "
                f"heading {math.degrees(heading) % 360:.1f}°"
            )
        if args.save is not None:
            write_wpl(args.save, items)
        print(f"uploading {len(items)} items: {source}", file=sys.stderr)
        t0 = time.monotonic()
        progress = _progress(sys.stderr, "items")
        c.upload_mission(items, progress, timeout_s=args.item_timeout, retries=args.retries)
        print(f"mission uploaded: {len(items)} items in {time.monotonic() - t0:.2f} s")
    return EXIT_OK


def cmd_download(args: argparse.Namespace) -> int:
    with connect(args) as s:
        items = s.client.download_mission()
    if str(args.file) == "-":
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "mission.waypoints"
            write_wpl(path, items)
            sys.stdout.write(path.read_text())
    else:
        write_wpl(args.file, items)
        print(f"{len(items)} items written to {args.file}")
    return EXIT_OK


def cmd_clear(args: argparse.Namespace) -> int:
    with connect(args) as s:
        s.client.clear_mission()
    print("mission cleared")
    return EXIT_OK


def register(add: Adder, conn: argparse.ArgumentParser) -> None:
    """Add upload, download and clear to ``dolphin-gcs`` (``conn``: the connection options)."""
    p = add(
        "upload",
        cmd_upload,
        "Upload a mission: the paper's sinusoidal path (eq. 16) from the vehicle's current "
        "position and heading, or a QGC WPL 110 file. Nothing is half-uploaded: on any "
        "failure the vehicle keeps its previous mission.",
        parents=[conn],
    )
    add_mission_file_option(p, "upload this QGC WPL 110 file")
    sine = p.add_argument_group(
        "sinusoidal path (eq. 16; defaults: the paper's, in the vehicle's body lengths — "
        "its VEH_LENGTH: 0.5 m and 10 m for the paper's 0.758 m dolphin)"
    )
    sine.add_argument(
        "--amplitude",
        type=float,
        default=None,
        metavar="A",
        help=f"amplitude A [m] (default {PAPER_AMPLITUDE_M:g} m × L / 0.758 m)",
    )
    sine.add_argument(
        "--periods",
        type=float,
        default=PAPER_PERIODS,
        metavar="N",
        help="number of periods N (default %(default)s)",
    )
    sine.add_argument(
        "--length",
        type=_positive(float),
        default=None,
        metavar="L",
        help=f"path length L [m] (default {PAPER_LENGTH_M:g} m × L / 0.758 m)",
    )
    sine.add_argument(
        "--points",
        type=int,
        default=DEFAULT_POINTS,
        metavar="n",
        help="number of waypoints n ≥ 2 (default %(default)s; the paper gives no n)",
    )
    sine.add_argument(
        "--radius",
        type=float,
        default=0.0,
        metavar="R",
        help="acceptance radius [m] per waypoint; 0 = the vehicle's default "
        "(WP_RADIUS on robodolphin)",
    )
    sine.add_argument(
        "--origin",
        type=_pair,
        metavar="NORTH,EAST",
        help="path origin [m, NED about home] instead of the vehicle's",
    )
    sine.add_argument(
        "--heading",
        type=float,
        metavar="DEG",
        help="base heading [deg from north] instead of the vehicle's",
    )
    sine.add_argument(
        "--home",
        type=_home_arg,
        metavar="LAT,LON[,ALT]",
        help="home instead of the vehicle's HOME_POSITION",
    )
    p.add_argument("--save", type=Path, metavar="FILE", help="also write the mission as WPL")
    p.add_argument(
        "--item-timeout",
        type=_positive(float),
        default=1.5,
        metavar="S",
        help="mission protocol timeout (default %(default)s s)",
    )
    p.add_argument(
        "--retries", type=int, default=5, help="resends before giving up (default %(default)s)"
    )

    p = add(
        "download",
        cmd_download,
        "Download the vehicle's mission to a QGC WPL 110 file.",
        parents=[conn],
    )
    p.add_argument("file", type=Path, metavar="FILE", help="output file ('-' for stdout)")
    add("clear", cmd_clear, "Clear the vehicle's mission.", parents=[conn])
