"""Log commands: report (tracking RMSE/MAE of a .tlog), plot, and animate (a video)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from groundstation.cli.common import (
    EXIT_FAILED,
    EXIT_OK,
    PROG,
    Adder,
    UsageError,
    _home_arg,
    _positive,
    add_mission_file_option,
)
from groundstation.mission import Waypoint, WplError, read_wpl

if TYPE_CHECKING:
    from groundstation.report import RunReport


def _given_mission(args: argparse.Namespace) -> list[Waypoint] | None:
    if args.mission is None:
        return None
    try:
        return read_wpl(args.mission)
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


def _progress_bar(stream: TextIO, what: str) -> Callable[[int, int], None]:
    """A one-line bar that redraws in place (one line per tenth on a pipe)."""
    tty = stream.isatty()
    shown = [-1]

    def show(done: int, total: int) -> None:
        tenth = 10 * done // max(total, 1)
        if not tty and tenth == shown[0]:
            return
        shown[0] = tenth
        filled = 30 * done // max(total, 1)
        end = "\n" if done >= total or not tty else ""
        bar = f"{what}: [{'#' * filled}{'.' * (30 - filled)}] {done}/{total} frames"
        print(("\r" if tty else "") + bar, end=end, file=stream, flush=True)

    return show


def cmd_animate(args: argparse.Namespace) -> int:
    from groundstation.animate import FORMATS, render, run_source

    if args.output.suffix.lower() not in FORMATS:
        raise UsageError(f"-o {args.output}: the video must end in {' or '.join(FORMATS)}")
    try:
        source = run_source(args.run)
        frames = render(
            source,
            args.output,
            fps=args.fps,
            speed=args.speed,
            whole=args.whole,
            progress=_progress_bar(sys.stderr, f"rendering {args.output.name}"),
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    truth = " with the true track" if source.truth_csv else ""
    print(f"video written to {args.output}: {frames} frames at {args.fps:g} fps{truth}")
    return EXIT_OK


def _log_options() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("log", type=Path, metavar="LOG", help="a .tlog file")
    add_mission_file_option(p, "compare with this QGC WPL 110 mission instead of the log's")
    p.add_argument(
        "--home",
        type=_home_arg,
        metavar="LAT,LON[,ALT]",
        help="NED origin instead of the log's HOME_POSITION",
    )
    return p


def register(add: Adder, conn: argparse.ArgumentParser) -> None:
    """Add report, plot and animate to ``dolphin-gcs`` (``conn``: the connection options)."""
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
    p = add(
        "animate",
        cmd_animate,
        "A video of a run: the body swimming link by link along the path, the track and a "
        "cross-track-error strip, from a .tlog (or a run directory holding one, with the "
        "plant's truth.csv drawn too when it is there).",
    )
    p.add_argument("run", type=Path, metavar="LOG|RUN_DIR", help="a .tlog, or a run directory")
    p.add_argument(
        "-o", "--output", type=Path, required=True, metavar="VIDEO", help="run.mp4 or run.gif"
    )
    p.add_argument("--fps", type=_positive(int), default=20, help="frames per second (default 20)")
    p.add_argument(
        "--speed",
        type=_positive(float),
        default=1.0,
        help="seconds of the run per second of video (default 1: its own pace)",
    )
    p.add_argument("--whole", action="store_true", help="the whole log, not only the mission")
