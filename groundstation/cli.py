"""dolphin-gcs — the ground station on the command line.

    dolphin-gcs upload [--wpl FILE | --amplitude A --periods N --length L --points n]
    dolphin-gcs download FILE | clear | arm | disarm | mode NAME | start
    dolphin-gcs param get NAME… | param set NAME VALUE | param list [--filter TEXT]
    dolphin-gcs monitor [--once] | record FILE.tlog [--duration S] [--until-complete]
    dolphin-gcs report LOG [--json] | plot LOG -o FIG.png
    dolphin-gcs keygen FILE [--passphrase TEXT]

Every command that talks to a vehicle takes the connection options (``--connect``,
``--sysid``, ``--compid``, ``--timeout``, ``--tlog``, ``--signing-key``, ``-v``). Exit
codes: 0 done, 1 the vehicle refused or the command failed, 2 usage (bad option, unreadable
file), 3 no vehicle or it stopped answering. Errors are one line on stderr.

New subcommands register through ``build_parser``: add a subparser whose ``func`` takes the
parsed arguments and returns an exit code.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from groundstation.client import (
    REQUESTABLE_MODES,
    CommandError,
    GcsError,
    ParamValue,
    StatusText,
    VehicleClient,
    VehicleTimeout,
)
from groundstation.geo import Home
from groundstation.link import (
    DEFAULT_URL,
    SIGNING_KEY_LEN,
    UdpTransport,
    mavlink,
    read_signing_key,
    write_signing_key,
)
from groundstation.mission import (
    DEFAULT_POINTS,
    PAPER_AMPLITUDE_M,
    PAPER_LENGTH_M,
    PAPER_PERIODS,
    Waypoint,
    WplError,
    read_wpl,
    sine_mission,
    write_wpl,
)
from groundstation.tlog import TlogWriter

if TYPE_CHECKING:
    from groundstation.paramdoc import ParamDoc
    from groundstation.report import RunReport

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_TIMEOUT = 0, 1, 2, 3
PROG = "dolphin-gcs"
NO_MISSION_TOTAL = 65535  # MISSION_CURRENT.total without a mission


class UsageError(Exception):
    """Bad input from the user (exit 2)."""


# -- connection ------------------------------------------------------------------------------
@dataclass
class Session:
    client: VehicleClient
    transport: UdpTransport
    tlog: TlogWriter | None


@contextlib.contextmanager
def connect(args: argparse.Namespace, tlog: TlogWriter | None = None) -> Iterator[Session]:
    """Open the link, wait for the vehicle's heartbeat, close everything afterwards.

    ``tlog``: a log to record into (``record``); otherwise ``--tlog`` appends to one."""
    with contextlib.ExitStack() as stack:
        if tlog is None and args.tlog is not None:
            tlog = stack.enter_context(TlogWriter(args.tlog, append=True))
        key = None
        if args.signing_key is not None:
            try:
                key = read_signing_key(args.signing_key)
            except (ValueError, OSError) as exc:
                raise UsageError(f"--signing-key: {exc}") from None
        try:
            transport = UdpTransport(
                args.connect, hooks=[tlog.hook] if tlog else [], signing_key=key
            )
        except (ValueError, OSError) as exc:
            raise UsageError(f"--connect {args.connect}: {exc}") from None
        stack.callback(transport.close)
        client = VehicleClient(transport, args.sysid, args.compid)
        if args.verbose:
            client.on_statustext = _print_statustext
        try:
            client.wait_heartbeat(args.timeout)
        except VehicleTimeout as exc:
            raise VehicleTimeout(f"{exc} on {args.connect}") from None
        yield Session(client, transport, tlog)


def _print_statustext(status: StatusText) -> None:
    print(f"vehicle: {status.text}", file=sys.stderr)


def _progress(stream: TextIO, what: str) -> Callable[[int, int], None]:
    tty = stream.isatty()

    def show(done: int, total: int) -> None:
        if tty:
            end = "\n" if done >= total else ""
            print(f"\r{what} {done}/{total}", end=end, file=stream, flush=True)
        elif done >= total:
            print(f"{what} {done}/{total}", file=stream)

    return show


def _home_arg(text: str) -> Home:
    try:
        return Home.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _pair(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        if len(parts) == 2:
            x, y = (float(p) for p in parts)
            if math.isfinite(x) and math.isfinite(y):
                return x, y
    except ValueError:
        pass
    raise argparse.ArgumentTypeError(f"{text!r}: expected NORTH,EAST in metres")


def _positive(kind: Callable[[str], float]) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"{text} must be positive")
        return value

    return parse


def _vehicle_home(client: VehicleClient, given: Home | None) -> Home:
    if given is not None:
        return given
    try:
        return client.home_position()
    except CommandError as exc:
        raise GcsError(
            f"the vehicle refused to send its home position ({exc}); pass --home"
        ) from None


# -- commands --------------------------------------------------------------------------------
def cmd_upload(args: argparse.Namespace) -> int:
    items: list[Waypoint] = []
    if args.wpl is not None:  # read before connecting: a bad file is a usage error at once
        try:
            items = read_wpl(args.wpl)
        except (OSError, WplError) as exc:
            raise UsageError(str(exc)) from None
    with connect(args) as s:
        c = s.client
        if args.wpl is not None:
            source = str(args.wpl)
        else:
            home = _vehicle_home(c, args.home)
            if args.origin is None or args.heading is None:
                north, east, heading = c.wait_pose(home, args.timeout)
            if args.origin is not None:
                north, east = args.origin
            if args.heading is not None:
                heading = math.radians(args.heading)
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


def cmd_arm(args: argparse.Namespace) -> int:
    with connect(args) as s:
        s.client.arm()
    print("armed")
    return EXIT_OK


def cmd_disarm(args: argparse.Namespace) -> int:
    with connect(args) as s:
        s.client.disarm()
    print("disarmed")
    return EXIT_OK


def cmd_mode(args: argparse.Namespace) -> int:
    with connect(args) as s:
        try:
            s.client.set_mode(args.name)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    print(f"mode {args.name.upper()}")
    return EXIT_OK


def cmd_start(args: argparse.Namespace) -> int:
    with connect(args) as s:
        s.client.start_mission()
    print("mission started")
    return EXIT_OK


def _param_docs(args: argparse.Namespace) -> dict[str, ParamDoc]:
    from groundstation.paramdoc import load_param_doc

    return load_param_doc(args.param_doc)


def _param_line(pv: ParamValue, docs: dict[str, ParamDoc]) -> str:
    value = str(pv.value) if pv.is_int else f"{pv.value:.7g}"
    doc = docs.get(pv.name)
    if doc is None:
        return f"{pv.name:<16} {value:>12}"
    return f"{pv.name:<16} {value:>12} {doc.unit:<14} {doc.range:<18} {doc.description}"


def cmd_param(args: argparse.Namespace) -> int:
    docs = _param_docs(args)
    with connect(args) as s:
        c = s.client
        if args.action == "get":
            for name in args.names:
                print(_param_line(c.param_get(name.upper()), docs))
        elif args.action == "set":
            print(_param_line(c.param_set(args.name.upper(), args.value), docs))
        else:
            values = c.param_list(progress=None)
            wanted = (args.filter or "").upper()
            shown = [pv for pv in values if wanted in pv.name]
            if docs:
                print(f"{'name':<16} {'value':>12} {'unit':<14} {'range':<18} description")
            for pv in shown:
                print(_param_line(pv, docs))
            print(f"{len(shown)} of {len(values)} parameters", file=sys.stderr)
    return EXIT_OK


def cmd_monitor(args: argparse.Namespace) -> int:
    from groundstation.monitor import format_snapshot, take_snapshot

    with connect(args) as s:
        c = s.client
        home = args.home
        if home is None:
            with contextlib.suppress(GcsError):
                home = c.home_position()
        period = 1.0 / args.rate
        if args.once:
            deadline = c.clock() + max(args.timeout, 1.0)
            while not take_snapshot(c, home, c.clock()).complete and c.clock() < deadline:
                c.pump(0.1)
            print(format_snapshot(take_snapshot(c, home, c.clock())))
            return EXIT_OK
        clear = sys.stdout.isatty()
        shown = 0
        try:
            while args.count == 0 or shown < args.count:
                c.pump(period)
                text = format_snapshot(take_snapshot(c, home, c.clock()))
                print(("\x1b[H\x1b[J" if clear else "\n") + text, flush=True)
                shown += 1
        except KeyboardInterrupt:
            pass
    return EXIT_OK


def cmd_record(args: argparse.Namespace) -> int:
    try:
        tlog = TlogWriter(args.file, append=args.append)
    except OSError as exc:
        raise UsageError(f"{args.file}: {exc}") from None
    reason = "stopped"
    with tlog, connect(args, tlog=tlog) as s:
        c = s.client
        t0 = c.clock()
        total: int | None = None
        if not args.no_mission:
            with contextlib.suppress(GcsError):
                c.home_position()
            try:
                total = len(c.download_mission())
            except GcsError as exc:
                print(f"{PROG}: warning: mission not downloaded: {exc}", file=sys.stderr)
        final_seen = False  # MISSION_ITEM_REACHED of the last item
        seen_active = False  # MISSION_CURRENT ACTIVE, so that a later COMPLETE is this run's
        complete = False
        print(f"recording to {args.file}", file=sys.stderr)
        try:
            while True:
                if args.duration and c.clock() - t0 >= args.duration:
                    reason = f"{args.duration:g} s elapsed"
                    break
                msg = c.wait_message(("MISSION_ITEM_REACHED", "MISSION_CURRENT"), 0.2)
                if msg is not None and msg.get_type() == "MISSION_ITEM_REACHED":
                    final_seen = final_seen or (total is not None and int(msg.seq) == total - 1)
                elif msg is not None:
                    total = int(msg.total) if int(msg.total) != NO_MISSION_TOTAL else total
                    state = int(getattr(msg, "mission_state", 0))
                    complete = seen_active and state == mavlink.MISSION_STATE_COMPLETE
                    seen_active = seen_active or state == mavlink.MISSION_STATE_ACTIVE
                if args.until_complete and (final_seen or complete):
                    reason = "mission complete"
                    c.pump(0.3)  # the packets of the moment the mission ended
                    break
        except KeyboardInterrupt:
            reason = "interrupted"
        elapsed = c.clock() - t0
    print(
        f"recorded {tlog.records} packets ({tlog.received} received, {tlog.sent} sent) in "
        f"{elapsed:.1f} s to {args.file}: {reason}"
    )
    return EXIT_OK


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


def cmd_keygen(args: argparse.Namespace) -> int:
    """A new 32-byte signing key: random, or SHA-256 of a passphrase (what MAVProxy's
    ``signing key PASSPHRASE`` and ``signing setup PASSPHRASE`` derive, so that the same
    passphrase gives the same key there)."""
    import hashlib
    import os

    if args.passphrase is not None:
        key = hashlib.sha256(args.passphrase.encode("ascii")).digest()
    else:
        key = os.urandom(SIGNING_KEY_LEN)
    try:
        write_signing_key(args.file, key)
    except FileExistsError:
        raise UsageError(f"{args.file} exists; a key is never overwritten") from None
    except (OSError, UnicodeError) as exc:
        raise UsageError(str(exc)) from None
    print(f"signing key written to {args.file} (mode 0600)")
    print(f"vehicle: dolphin-fw --signing-key {args.file}; ground station: --signing-key")
    return EXIT_OK


def cmd_plot(args: argparse.Namespace) -> int:
    from groundstation.plot import plot_report

    report = _analyse(args)
    path = plot_report(report, args.output)
    print(f"figure written to {path}")
    return EXIT_OK


# -- the parser ------------------------------------------------------------------------------
def connection_options() -> argparse.ArgumentParser:
    """The options every vehicle command shares (a parent parser)."""
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_argument_group("connection")
    g.add_argument(
        "--connect",
        default=DEFAULT_URL,
        metavar="URL",
        help="MAVLink link: udpin:HOST:PORT (listen), udpout:HOST:PORT, tcp:HOST:PORT "
        "(default %(default)s)",
    )
    g.add_argument(
        "--sysid", type=int, default=None, help="the vehicle's system id (default: the first heard)"
    )
    g.add_argument("--compid", type=int, default=1, help="the autopilot's component id (default 1)")
    g.add_argument(
        "--timeout",
        type=_positive(float),
        default=10.0,
        metavar="S",
        help="seconds to wait for the vehicle's heartbeat (default %(default)s)",
    )
    g.add_argument(
        "--tlog", type=Path, metavar="FILE", help="append every packet of this command to FILE"
    )
    g.add_argument(
        "--signing-key",
        type=Path,
        metavar="FILE",
        help="sign every message with this 32-byte MAVLink 2 key (`dolphin-gcs keygen`) "
        "and accept only messages signed with it",
    )
    g.add_argument("-v", "--verbose", action="store_true", help="print the vehicle's messages")
    return p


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


def build_parser() -> argparse.ArgumentParser:
    conn = connection_options()
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Ground station for robodolphin and any MAVLink vehicle: missions, "
        "commands, parameters, live monitor, telemetry logs and tracking reports.",
        epilog="exit codes: 0 ok, 1 refused/failed, 2 usage, 3 no vehicle/timeout",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def add(
        name: str,
        func: Callable[[argparse.Namespace], int],
        help_: str,
        parents: Sequence[argparse.ArgumentParser] = (),
    ) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_, description=help_, parents=list(parents))
        p.set_defaults(func=func)
        return p

    p = add(
        "upload",
        cmd_upload,
        "Upload a mission: the paper's sinusoidal path (eq. 16) from the vehicle's current "
        "position and heading, or a QGC WPL 110 file. Nothing is half-uploaded: on any "
        "failure the vehicle keeps its previous mission.",
        parents=[conn],
    )
    p.add_argument("--wpl", type=Path, metavar="FILE", help="upload this QGC WPL 110 file")
    sine = p.add_argument_group("sinusoidal path (eq. 16; defaults: the paper's)")
    sine.add_argument(
        "--amplitude",
        type=float,
        default=PAPER_AMPLITUDE_M,
        metavar="A",
        help="amplitude A [m] (default %(default)s)",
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
        default=PAPER_LENGTH_M,
        metavar="L",
        help="path length L [m] (default %(default)s)",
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
    add("arm", cmd_arm, "Arm the vehicle (its arming checks apply).", parents=[conn])
    add("disarm", cmd_disarm, "Disarm the vehicle.", parents=[conn])
    p = add("mode", cmd_mode, "Set the vehicle's mode (DO_SET_MODE, custom mode).", parents=[conn])
    p.add_argument(
        "name", metavar="NAME", help=f"{', '.join(REQUESTABLE_MODES)} or a custom_mode number"
    )
    add(
        "start",
        cmd_start,
        "Start the mission from its first item (MAV_CMD_MISSION_START).",
        parents=[conn],
    )

    doc = argparse.ArgumentParser(add_help=False)
    doc.add_argument(
        "--param-doc",
        type=Path,
        metavar="FILE",
        help="parameter table to show units and ranges from "
        "(default: the checkout's docs/parameters.md; names and values only without it)",
    )
    p = add(
        "param",
        cmd_param,
        "Read, set and list parameters (units and ranges from docs/parameters.md when it "
        "is found). Connection options go after the action: param get NAME --connect URL.",
    )
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    g = actions.add_parser(
        "get", help="print parameters", description="Print parameters.", parents=[conn, doc]
    )
    g.add_argument("names", nargs="+", metavar="NAME")
    st = actions.add_parser(
        "set",
        help="set a parameter (the vehicle may refuse)",
        description="Set a parameter; exit 1 if the vehicle keeps another value.",
        parents=[conn, doc],
    )
    st.add_argument("name", metavar="NAME")
    st.add_argument("value", type=float, metavar="VALUE")
    ls = actions.add_parser(
        "list",
        help="list every parameter",
        description="List every parameter.",
        parents=[conn, doc],
    )
    ls.add_argument("--filter", metavar="TEXT", help="only names containing TEXT")

    p = add(
        "monitor",
        cmd_monitor,
        "Live view: mode, armed, position, heading, speed, "
        "cross-track error, mission progress, link quality, loop statistics.",
        parents=[conn],
    )
    p.add_argument("--once", action="store_true", help="print one snapshot and exit")
    p.add_argument(
        "--rate",
        type=_positive(float),
        default=2.0,
        metavar="HZ",
        help="refresh rate (default %(default)s Hz)",
    )
    p.add_argument(
        "--count",
        type=int,
        default=0,
        metavar="N",
        help="stop after N refreshes (default: until Ctrl-C)",
    )
    p.add_argument(
        "--home",
        type=_home_arg,
        metavar="LAT,LON[,ALT]",
        help="home instead of the vehicle's HOME_POSITION",
    )

    p = add(
        "record",
        cmd_record,
        "Record every packet to a .tlog (readable by pymavlink's "
        "mavlogdump.py). Downloads the mission and home first so the log can be "
        "reported on by itself.",
        parents=[conn],
    )
    p.add_argument("file", type=Path, metavar="FILE.tlog")
    p.add_argument(
        "--duration",
        type=float,
        default=0.0,
        metavar="S",
        help="stop after S seconds (default: until Ctrl-C)",
    )
    p.add_argument(
        "--until-complete",
        action="store_true",
        help="stop when the vehicle reports the mission complete",
    )
    p.add_argument("--append", action="store_true", help="append to FILE instead of replacing it")
    p.add_argument(
        "--no-mission", action="store_true", help="do not download the mission and home first"
    )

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
        "keygen",
        cmd_keygen,
        "Create a MAVLink 2 signing key file (32 bytes, mode 0600) for dolphin-fw "
        "--signing-key and the --signing-key of every vehicle command.",
    )
    p.add_argument("file", type=Path, metavar="FILE", help="the key file to create")
    p.add_argument(
        "--passphrase",
        metavar="TEXT",
        help="derive the key as SHA-256(TEXT), as MAVProxy's `signing key TEXT` does "
        "(default: 32 random bytes)",
    )

    p = add(
        "experiment",
        cmd_experiment,
        "Reproduce the paper's study: look-ahead 1.5/1.75/2.0 L x LOS/ALOS x maximum "
        "amplitude/amplitude control, simulated in parallel; writes Table II (Markdown, CSV), "
        "the Fig. 8 plots and a summary of where the results agree with the paper.",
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
    return parser


def cmd_experiment(args: argparse.Namespace) -> int:
    from sitl_runner.experiment import run_experiment

    if args.seeds < 1:
        raise UsageError("--seeds must be at least 1")
    if args.timeout <= 0:
        raise UsageError("--timeout must be positive")
    results = run_experiment(
        args.out,
        feedback=args.feedback,
        seeds=args.seeds,
        jobs=args.jobs,
        scheduler=args.scheduler,
        timeout_s=args.timeout,
    )
    done = sum(r.completed for r in results)
    print(f"{len(results)} runs, {done} completed; results in {args.out}/:")
    for name in ("table2.md", "table2.csv", "summary.md", "fig8_1.5L.png", "fig8_1.75L.png",
                 "fig8_2.0L.png"):  # fmt: skip
        print(f"  {args.out / name}")
    print((args.out / "table2.md").read_text().split("## The whole grid")[0].strip())
    return 0 if done == len(results) else 1


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "points", DEFAULT_POINTS) < 2:
        parser.error("--points must be at least 2")
    try:
        code: int = args.func(args)
        return code
    except UsageError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except GcsError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
