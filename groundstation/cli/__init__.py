"""dolphin-gcs — the ground station on the command line.

    dolphin-gcs upload [--mission FILE | --amplitude A --periods N --length L --points n]
    dolphin-gcs download FILE | clear | arm | disarm | mode NAME | start
    dolphin-gcs param get NAME… | param set NAME VALUE | param list [--filter TEXT]
    dolphin-gcs monitor [--once] | record FILE.tlog [--duration S] [--until-complete]
    dolphin-gcs web [--port 8080] [--tlog FILE.tlog] | animate LOG|RUN_DIR -o run.mp4
    dolphin-gcs report LOG [--json] | plot LOG -o FIG.png
    dolphin-gcs keygen FILE [--passphrase TEXT]

Every command that talks to a vehicle takes the connection options (``--connect``,
``--sysid``, ``--compid``, ``--timeout``, ``--tlog``, ``--signing-key``, ``-v``). Exit
codes: 0 done, 1 the vehicle refused or the command failed, 2 usage (bad option, unreadable
file), 3 no vehicle or it stopped answering. Errors are one line on stderr.

One module per command group, each with a ``register(add, conn)`` that adds its
subcommands: ``missions`` (upload, download, clear), ``commands`` (arm, disarm, mode,
start), ``params``, ``live`` (monitor, record), ``web`` (the browser page), ``logs``
(report, plot, animate), ``keys`` (keygen),
``experiment``; ``common`` holds the connection and the option types they share. A new
group is a module with a ``register`` listed in ``GROUPS``; its subcommands' ``func`` takes
the parsed arguments and returns an exit code.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from firmware_py.guidance.path import DEFAULT_POINTS
from groundstation.cli import commands, experiment, keys, live, logs, missions, params, web
from groundstation.cli.common import (
    EXIT_USAGE,
    PROG,
    UsageError,
    command_adder,
    connection_options,
)
from groundstation.client import GcsError

GROUPS = (missions, commands, params, live, web, logs, keys, experiment)  # in --help's order


def build_parser() -> argparse.ArgumentParser:
    conn = connection_options()
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Ground station for robodolphin and any MAVLink vehicle: missions, "
        "commands, parameters, live monitor, telemetry logs and tracking reports.",
        epilog="exit codes: 0 ok, 1 refused/failed, 2 usage, 3 no vehicle/timeout",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    add = command_adder(sub)
    for group in GROUPS:
        group.register(add, conn)
    return parser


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
