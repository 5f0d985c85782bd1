"""Log commands: report (tracking RMSE/MAE of a .tlog) and plot."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from groundstation.cli.common import EXIT_FAILED, EXIT_OK, PROG, Adder, UsageError, _home_arg
from groundstation.mission import Waypoint, WplError, read_wpl

if TYPE_CHECKING:
    from groundstation.report import RunReport


def _given_mission(args: argparse.Namespace) -> list[Waypoint] | None:
    if args.wpl is None:
        return None
    try:
        return read_wpl(args.wpl)
    except (OSError, WplError) as exc:
        raise UsageError(str(exc)) from None


def _analyse(args: argparse.Namespace) -> RunReport:
    from groundstation.report import analyse_tlog

    if not Path(args.log).is_file():
        raise UsageError(f"{args.log}: no such file")
    return analyse_tlog(args.log, mission=_given_mission(args), home=args.home)


def cmd_report(args: argparse.Namespace) -> int:
    from groundstation.report import format_report

    report = _analyse(args)
    if args.json:
        print(json.dumps(report.to_dict(), indent=1))
    else:
        print(format_report(report))
    if report.samples == 0:
        print(f"{PROG}: error: no tracking figures: {report.notes[-1]}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def cmd_plot(args: argparse.Namespace) -> int:
    from groundstation.plot import plot_report

    report = _analyse(args)
    path = plot_report(report, args.output)
    print(f"figure written to {path}")
    return EXIT_OK


def _log_options() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("log", type=Path, metavar="LOG", help="a .tlog file")
    p.add_argument(
        "--wpl", type=Path, metavar="FILE", help="compare with this mission instead of the log's"
    )
    p.add_argument(
        "--home",
        type=_home_arg,
        metavar="LAT,LON[,ALT]",
        help="NED origin instead of the log's HOME_POSITION",
    )
    return p


def register(add: Adder, conn: argparse.ArgumentParser) -> None:
    """Add report and plot to ``dolphin-gcs`` (``conn``: the connection options)."""
    p = add(
        "report",
        cmd_report,
        "Tracking RMSE/MAE of the mission run in a .tlog (from the vehicle's reported positions).",
        parents=[_log_options()],
    )
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p = add(
        "plot",
        cmd_plot,
        "Plot a .tlog's trajectory over the path inside the pool, and "
        "the tracking error over time.",
        parents=[_log_options()],
    )
    p.add_argument("-o", "--output", type=Path, required=True, metavar="FIG.png")
