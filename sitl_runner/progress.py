"""A one-line progress bar on stderr for long work (runs of a sweep or the experiment)."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    def __init__(self, total: int, what: str, stream: TextIO = sys.stderr) -> None:
        self.total = max(total, 1)
        self.done = 0
        self.what = what
        self.stream = stream
        self.t0 = time.monotonic()
        self._draw()

    def advance(self, n: int = 1) -> None:
        self.done = min(self.done + n, self.total)
        self._draw()
        if self.done == self.total:
            self.stream.write("\n")
            self.stream.flush()

    def _draw(self) -> None:
        width = 30
        filled = round(width * self.done / self.total)
        elapsed = time.monotonic() - self.t0
        eta = elapsed / self.done * (self.total - self.done) if self.done else float("nan")
        eta_text = f"{eta:4.0f} s left" if self.done else "        "
        self.stream.write(
            f"\r{self.what}: [{'#' * filled}{'.' * (width - filled)}] "
            f"{self.done}/{self.total}  {elapsed:5.0f} s  {eta_text}"
        )
        self.stream.flush()
