"""A Zenoh router on loopback, for several vehicles (or processes) on one Zenoh network.

    python -m mavzenoh.router --listen tcp/127.0.0.1:7447

Runs until SIGINT or SIGTERM.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from typing import Any

from mavzenoh.config import ZenohEndpoints, is_loopback, session_config


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m mavzenoh.router",
        description="Run a Zenoh router with multicast and gossip scouting off.",
    )
    parser.add_argument(
        "--listen",
        action="append",
        default=None,
        help="endpoint to listen on (repeatable); default tcp/127.0.0.1:7447",
    )
    args = parser.parse_args(argv)
    listen = tuple(args.listen or ["tcp/127.0.0.1:7447"])
    try:
        endpoints = ZenohEndpoints(
            mode="router", listen=listen, allow_remote=not all(map(is_loopback, listen))
        )
    except ValueError as exc:
        parser.error(str(exc))
    import zenoh

    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    session: Any = zenoh.open(session_config(endpoints))
    print(f"zenoh router listening on {', '.join(listen)}", flush=True)
    stop.wait()
    session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
