"""Atomic file replacement for everything the firmware persists (parameters, mission).

A reader sees either the old file or the new one, never a torn mix: the new contents go to a
temporary file in the same directory, are flushed and fsync'd, then renamed over the old
file (rename is atomic on POSIX), and the directory is fsync'd so the rename survives a
power cut.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path


def temporary_of(path: Path) -> Path:
    """The temporary file ``write_atomic`` writes before the rename (one per process)."""
    return path.with_name(f".{path.name}.tmp-{os.getpid()}")


def remove_stale_temporaries(path: Path) -> list[str]:
    """Delete what a write cut short (``kill -9``, power loss) left beside ``path``: its
    temporary files, which the rename never made visible. Returns their names."""
    path = Path(path)
    removed = []
    for stale in path.parent.glob(f".{path.name}.tmp-*"):
        with contextlib.suppress(FileNotFoundError):
            stale.unlink()
            removed.append(stale.name)
    return removed


def write_atomic(path: Path, data: bytes) -> None:
    """Replace ``path`` with ``data`` atomically (see module docstring)."""
    path = Path(path)
    tmp = temporary_of(path)
    try:
        with open(tmp, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)
