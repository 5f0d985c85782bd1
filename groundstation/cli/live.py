"""Live commands: monitor (a refreshing view of the vehicle) and record (a .tlog)."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from groundstation.cli.common import (
    EXIT_OK,
    PROG,
    Adder,
    UsageError,
    _home_arg,
    _positive,
    connect,
    connection_options,
)
from groundstation.client import GcsError
from groundstation.link import DEFAULT_URL, mavlink
from groundstation.tlog import TlogWriter

NO_MISSION_TOTAL = 65535  # MISSION_CURRENT.total without a mission
# what `record --stream-hz` asks for: the servo outputs and the pose, at the rate a system
# identification needs (dolphin-plant identify replays the pulses; docs/identification.md)
IDENTIFICATION_STREAMS = (
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
    mavlink.MAVLINK_MSG_ID_ATTITUDE,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
)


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
    if args.stream_hz is not None and not 0.0 < args.stream_hz <= 1000.0:
        raise UsageError(f"--stream-hz must be in (0, 1000] Hz, got {args.stream_hz:g}")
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
            try:  # the body's geometry and servo mapping, for replay and animate
                c.param_list()
            except GcsError as exc:
                print(f"{PROG}: warning: parameters not read: {exc}", file=sys.stderr)
        if args.stream_hz is not None:
            interval_us = round(1e6 / args.stream_hz)
            for msg_id in IDENTIFICATION_STREAMS:
                try:
                    result = c.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval_us)
                except GcsError as exc:
                    result = -1
                    print(f"{PROG}: warning: stream {msg_id} not set: {exc}", file=sys.stderr)
                if result > 0:
                    print(f"{PROG}: warning: stream {msg_id} refused ({result})", file=sys.stderr)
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


def register(add: Adder, conn: argparse.ArgumentParser) -> None:
    """Add monitor and record to ``dolphin-gcs`` (``conn``: the connection options of the
    commands; these live views listen on their own default port, ``DEFAULT_URL``)."""
    conn = connection_options(url=DEFAULT_URL)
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
        "mavlogdump.py). Reads home, the mission and every parameter first so the log can "
        "be reported on, replayed and animated by itself.",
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
        "--stream-hz",
        type=float,
        default=None,
        metavar="HZ",
        help="ask the vehicle to stream SERVO_OUTPUT_RAW, ATTITUDE and GLOBAL_POSITION_INT at "
        "HZ (MAV_CMD_SET_MESSAGE_INTERVAL): a log for dolphin-plant identify wants the pulses "
        "at the control rate (default: the vehicle's rates)",
    )
    p.add_argument(
        "--no-mission",
        action="store_true",
        help="do not read home, the mission and the parameters first",
    )
