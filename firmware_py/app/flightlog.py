"""The flight log: one CSV row per control tick (what the firmware believed and decided).

Like an autopilot's onboard log, it is written through a buffered file, so the control
loop only copies a line into memory; the operating system writes it out. Columns:

    time_usec, mode, x_m, y_m, psi_rad, valid, xte_m, course_rad, beta_rad, segment
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import IO

from firmware_py.controller import TickReport

HEADER = "time_usec,mode,x_m,y_m,psi_rad,valid,xte_m,course_rad,beta_rad,segment\n"


class FlightLog:
    def __init__(self, path: Path) -> None:
        self._file: IO[str] = open(path, "w", buffering=1 << 16)  # noqa: SIM115 - close()
        self._file.write(HEADER)

    def write(self, r: TickReport) -> None:
        g = r.guidance
        xte, course, beta, segment = (
            (g.cross_track_m, g.course_rad, g.beta_hat_rad, g.segment)
            if g is not None
            else (math.nan, math.nan, math.nan, -1)
        )
        nav = r.nav
        self._file.write(
            f"{r.time_usec},{int(r.mode)},{nav.x_m!r},{nav.y_m!r},{nav.psi_rad!r},"
            f"{int(nav.valid)},{xte!r},{course!r},{beta!r},{segment}\n"
        )

    def close(self) -> None:
        self._file.close()
