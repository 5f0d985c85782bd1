"""Vehicle commands: arm, disarm, mode, start (COMMAND_LONG)."""

from __future__ import annotations

import argparse

from groundstation.cli.common import EXIT_OK, Adder, UsageError, connect
from groundstation.client import REQUESTABLE_MODES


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


def register(add: Adder, conn: argparse.ArgumentParser) -> None:
    """Add arm, disarm, mode and start to ``dolphin-gcs`` (``conn``: the connection options)."""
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
