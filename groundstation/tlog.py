"""Telemetry logs (.tlog): what MAVProxy, Mission Planner and QGroundControl write.

Each record is an 8-byte big-endian unsigned count of microseconds since the UNIX epoch,
followed by one raw MAVLink packet — every packet received *and* sent, in the order they
crossed the link. pymavlink's own logging (``setup_logfile``) skips UDP traffic, so the
ground station writes records itself from its transport's packet hook::

    with TlogWriter("run.tlog") as tlog:
        transport = UdpTransport(url, hooks=[tlog.hook])

Reading goes through pymavlink (``mavutil.mavlink_connection(path)``), the same code path
as ``mavlogdump.py``, so a file this module can read is one the stock tools read.
"""

from __future__ import annotations

import os
import struct
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil

from groundstation.link import Direction, MavMessage

__all__ = ["TlogRecord", "TlogWriter", "read_tlog"]

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Appends timestamped packets to a .tlog file.

    Parameters
    ----------
    path : the file; created (or truncated, unless ``append``).
    append : keep what is there and add to it (several ``dolphin-gcs`` commands can share
        one log).
    clock : UNIX time [s] for the stamps (``time.time``; inject a simulated clock for
        in-process runs).
    flush_every : records between flushes (1 = every record reaches the OS at once).
    """

    def __init__(
        self,
        path: Path | str,
        append: bool = False,
        clock: Callable[[], float] = time.time,
        flush_every: int = 1,
    ) -> None:
        self.path = Path(path)
        self._file: IO[bytes] | None = open(self.path, "ab" if append else "wb")  # noqa: SIM115
        self._clock = clock
        self._flush_every = max(1, flush_every)
        self.records = 0
        self.received = 0
        self.sent = 0

    def write(self, packet: bytes, t_unix_s: float | None = None) -> None:
        """One record: the stamp (now, or ``t_unix_s``) and the raw packet."""
        if self._file is None:
            raise ValueError(f"{self.path}: the log is closed")
        t = self._clock() if t_unix_s is None else t_unix_s
        self._file.write(_STAMP.pack(max(0, round(t * 1e6))) + packet)
        self.records += 1
        if self.records % self._flush_every == 0:
            self._file.flush()

    def hook(self, packet: bytes, direction: Direction) -> None:
        """A ``PacketHook`` for ``UdpTransport``: records received and sent packets alike."""
        if self._file is None:
            return  # closed while the transport lives on: stop recording, do not fail
        if direction == "rx":
            self.received += 1
        else:
            self.sent += 1
        self.write(packet)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class TlogRecord:
    t_unix_s: float  # the record's stamp [s since the UNIX epoch]
    msg: MavMessage  # the parsed pymavlink message

    @property
    def kind(self) -> str:
        return str(self.msg.get_type())

    @property
    def src(self) -> tuple[int, int]:
        return int(self.msg.get_srcSystem()), int(self.msg.get_srcComponent())


def read_tlog(path: Path | str, kinds: tuple[str, ...] | None = None) -> Iterator[TlogRecord]:
    """Every valid message of a .tlog (of ``kinds`` if given), in file order, read by
    pymavlink's log reader. Corrupt records are skipped."""
    conn: Any = mavutil.mavlink_connection(str(path), dialect="development", robust_parsing=True)
    try:
        while True:
            msg = conn.recv_match(type=list(kinds) if kinds else None)
            if msg is None:
                return
            if msg.get_type() == "BAD_DATA":
                continue
            yield TlogRecord(float(msg._timestamp), msg)
    finally:
        conn.close()
