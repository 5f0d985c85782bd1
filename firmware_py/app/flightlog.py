"""The flight log: one CSV row per control tick (what the firmware believed and decided).

The control tick only formats its row and hands it over; a writer thread of the log's own
writes the rows to the file (issue 14, item 10: no file I/O beside the tick, as an
autopilot's logger writes its buffer from a lower-priority thread). The hand-over is a
bounded queue: if the disk falls that far behind, rows are dropped and counted
(``dropped``), never allowed to grow memory or to block the tick. The writer is woken once
per ``BATCH_ROWS`` rows, not for every row: a thread woken 50 times a second competes with
the control loop for the interpreter lock at every tick (in lockstep it showed as 0.2 ms
more per step, docs/performance.md). Columns:

    time_usec, mode, x_m, y_m, psi_rad, valid, xte_m, course_rad, beta_rad, segment,
    depth_target_m (the depth held or a 3-D mission's path depth [m]; NaN: not controlled)
"""

from __future__ import annotations

import math
import threading
from collections import deque
from pathlib import Path
from typing import IO

from firmware_py.tick_types import TickReport

HEADER = "time_usec,mode,x_m,y_m,psi_rad,valid,xte_m,course_rad,beta_rad,segment,depth_target_m\n"
QUEUE_ROWS = 50_000  # 1000 s of rows at 50 Hz waiting for the disk, at most (~5 MB)
BATCH_ROWS = 50  # rows handed to the writer at a time (1 s at 50 Hz)


def format_row(r: TickReport) -> str:
    g = r.guidance
    xte, course, beta, segment = (
        (g.cross_track_m, g.course_rad, g.beta_hat_rad, g.segment)
        if g is not None
        else (math.nan, math.nan, math.nan, -1)
    )
    nav = r.nav
    target = r.depth.target_m if r.depth is not None else math.nan
    return (
        f"{r.time_usec},{int(r.mode)},{nav.x_m!r},{nav.y_m!r},{nav.psi_rad!r},"
        f"{int(nav.valid)},{xte!r},{course!r},{beta!r},{segment},{target!r}\n"
    )


class FlightLog:
    def __init__(self, path: Path, capacity: int = QUEUE_ROWS) -> None:
        self._file: IO[str] = open(path, "w", buffering=1 << 16)  # noqa: SIM115 - close()
        self._file.write(HEADER)
        self._rows: deque[str] = deque()
        self._capacity = capacity
        self._cond = threading.Condition()
        self._closing = False
        self.dropped = 0  # rows the queue had no room for
        self.written = 0
        self.writer_thread = threading.Thread(target=self._run, name="flight-log", daemon=True)
        self.writer_thread.start()

    def write(self, r: TickReport) -> None:
        """Queue the tick's row (never waits for the disk)."""
        row = format_row(r)
        with self._cond:
            if len(self._rows) >= self._capacity:
                self.dropped += 1
                return
            self._rows.append(row)
            if len(self._rows) >= BATCH_ROWS:
                self._cond.notify()

    def _run(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: len(self._rows) >= BATCH_ROWS or self._closing)
                rows = list(self._rows)
                self._rows.clear()
                closing = self._closing
            if rows:
                self._file.write("".join(rows))
                self.written += len(rows)
            if closing and not rows:
                return

    def close(self) -> None:
        """Write every queued row, then close the file."""
        with self._cond:
            self._closing = True
            self._cond.notify()
        self.writer_thread.join(timeout=30.0)
        self._file.close()
