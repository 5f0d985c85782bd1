"""The Zenoh options both processes take, and the endpoints they mean.

The plant listens and the firmware connects by default, on ``DEFAULT_ENDPOINT``; either can
take explicit ``--zenoh-listen`` / ``--zenoh-connect`` endpoints, and ``--zenoh-mode client``
when they meet at a Zenoh router (several vehicles on one network).
"""

from __future__ import annotations

import argparse
from typing import Literal

from mavzenoh.config import ZenohEndpoints

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7450"
Role = Literal["listen", "connect"]


def add_zenoh_arguments(parser: argparse.ArgumentParser, default_role: Role) -> None:
    for role in ("listen", "connect"):
        default = f"; default {DEFAULT_ENDPOINT}" if role == default_role else ""
        parser.add_argument(
            f"--zenoh-{role}",
            action="append",
            metavar="ENDPOINT",
            help=f"Zenoh endpoint to {role} {'on' if role == 'listen' else 'to'} "
            f"(repeatable){default}",
        )
    parser.add_argument(
        "--zenoh-mode",
        choices=("peer", "client"),
        default="peer",
        help="client when connecting to a Zenoh router (several vehicles on one network)",
    )


def endpoints_from_args(
    args: argparse.Namespace, default_role: Role, allow_remote: bool = False
) -> ZenohEndpoints:
    """The endpoints given, or the default one in ``default_role`` when none is given.
    Raises ``ValueError`` for an endpoint off loopback unless ``allow_remote``."""
    listen = tuple(args.zenoh_listen or ())
    connect = tuple(args.zenoh_connect or ())
    if not (listen or connect):
        listen, connect = (
            ((DEFAULT_ENDPOINT,), ()) if default_role == "listen" else ((), (DEFAULT_ENDPOINT,))
        )
    return ZenohEndpoints(
        mode=args.zenoh_mode, listen=listen, connect=connect, allow_remote=allow_remote
    )
