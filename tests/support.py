"""Helpers shared by the tests: free loopback ports, bounded waits on conditions, and TLS
certificates made offline."""

from __future__ import annotations

import shutil
import socket
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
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


def make_certificates(directory: Path) -> dict[str, Path] | None:
    """A test certificate authority ("ca"), a certificate it signs for 127.0.0.1 and
    localhost ("cert", "key"), and an unrelated authority ("other-ca"): PEM files made with
    the openssl command line, offline. None when openssl is not installed."""
    if shutil.which("openssl") is None:
        return None

    def openssl(*args: str) -> None:
        subprocess.run(["openssl", *args], cwd=directory, check=True, capture_output=True,
                       timeout=60)  # fmt: skip

    ec = ("-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes")
    for ca in ("ca", "other-ca"):
        openssl("req", "-x509", *ec, "-keyout", f"{ca}.key", "-out", f"{ca}.pem",
                "-days", "2", "-subj", f"/CN=robodolphin test {ca}")  # fmt: skip
    openssl("req", *ec, "-keyout", "key.pem", "-out", "req.csr", "-subj", "/CN=localhost")
    (directory / "ext.cnf").write_text(
        "subjectAltName=IP:127.0.0.1,DNS:localhost\nbasicConstraints=CA:FALSE\n"
        "extendedKeyUsage=serverAuth,clientAuth\n"
    )
    openssl("x509", "-req", "-in", "req.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
            "-CAcreateserial", "-out", "cert.pem", "-days", "2", "-extfile", "ext.cnf")  # fmt: skip
    return {name: directory / f"{name}.pem" for name in ("ca", "other-ca", "cert", "key")}
