"""Helpers shared by the tests: free loopback ports and bounded waits on conditions."""

from __future__ import annotations

import socket
import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def free_port(kind: int = socket.SOCK_STREAM) -> int:
    """A port nothing listens on right now, on 127.0.0.1 (TCP by default, UDP on request)."""
    with socket.socket(socket.AF_INET, kind) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def wait_for(
    condition: Callable[[], T | None],
    timeout_s: float,
    what: str,
    poll: Callable[[], None] | None = None,
) -> T:
    """Return the first truthy value of ``condition()`` within ``timeout_s`` of wall clock,
    or fail with ``what``. ``poll`` (e.g. draining a queue, or checking that a process is
    alive) runs between checks, which are 1 ms apart so that the wait does not spin."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        if poll is not None:
            poll()
        time.sleep(0.001)  # the interval between checks of this bounded wait
