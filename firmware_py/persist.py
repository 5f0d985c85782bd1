"""Atomic file replacement for everything the firmware persists (parameters, mission).

A reader sees either the old file or the new one, never a torn mix: the new contents go to a
temporary file in the same directory, are flushed and fsync'd, then renamed over the old
file (rename is atomic on POSIX), and the directory is fsync'd so the rename survives a
power cut.

Those writes (two fsyncs and a rename: milliseconds, more on a busy disk) do not run beside
the control tick: the firmware process gives its protocol servers a ``WriterThread``, and
they acknowledge a change only when its write has finished (issue 14, item 10).
"""

from __future__ import annotations

import contextlib
import os
import socket
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol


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


# -- deferred storage: the writes off the control thread -----------------------------------------
Done = Callable[[str], None]  # called with "" once the data is on disk, else the error
WriteFile = Callable[[Path, bytes], None]


class Storage(Protocol):
    """Where the protocol servers send what they persist. ``submit`` returns at once;
    ``done`` runs later, on the thread that calls ``poll`` (the vehicle's link loop), once
    the data is on disk — so an acknowledgement sent from ``done`` means "saved"."""

    def submit(self, path: Path, data: bytes, done: Done) -> None: ...

    def poll(self) -> None: ...

    def close(self) -> None: ...


class ImmediateStorage:
    """Writes in the caller's thread and calls ``done`` at once (tests, in-process runs)."""

    def __init__(self, write: WriteFile = write_atomic) -> None:
        self._write = write

    def submit(self, path: Path, data: bytes, done: Done) -> None:
        try:
            self._write(path, data)
        except OSError as exc:
            done(str(exc))
            return
        done("")

    def poll(self) -> None:
        pass

    def close(self) -> None:
        pass


@dataclass
class _Pending:
    data: bytes
    done: list[Done] = field(default_factory=list)


class WriterThread:
    """Deferred storage (as ArduPilot's AP_Param saves through a storage thread): one
    thread writes, atomically, what the loop submits; the loop only copies bytes.

    Bounded by construction: at most one pending write per file — a newer submission for
    the same file replaces the older data and collects its ``done`` too, since the newer
    contents include the older change (a flood of PARAM_SETs costs one write at a time).
    Completions wait in a queue until ``poll`` runs them on the loop's thread.
    """

    def __init__(self, write: WriteFile = write_atomic) -> None:
        self._write = write
        self._cond = threading.Condition()
        self._pending: dict[Path, _Pending] = {}
        self._finished: deque[tuple[list[Done], str]] = deque()
        self._closing = False
        self._in_flight = 0  # jobs taken by the thread and not finished yet
        self.writes = 0  # files written
        self.coalesced = 0  # submissions folded into a newer one before their write
        # readable while completions wait: the loop's select wakes for them (no 20 ms delay)
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        self._thread = threading.Thread(target=self._run, name="storage", daemon=True)
        self._thread.start()

    def wakeup_fd(self) -> int:
        """Readable when a write has finished and its completion waits for ``poll``."""
        return self._wake_r.fileno()

    def submit(self, path: Path, data: bytes, done: Done) -> None:
        with self._cond:
            pending = self._pending.get(path)
            if pending is None:
                self._pending[path] = _Pending(data, [done])
            else:
                pending.data = data
                pending.done.append(done)
                self.coalesced += 1
            self._cond.notify()

    def _run(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: bool(self._pending) or self._closing)
                if not self._pending:
                    return  # closing, nothing left
                path = next(iter(self._pending))
                job = self._pending.pop(path)
                self._in_flight += 1
            error = ""
            try:
                self._write(path, job.data)
            except OSError as exc:
                error = str(exc)
            with self._cond:
                self.writes += 1
                self._in_flight -= 1
                self._finished.append((job.done, error))
                self._cond.notify_all()
            with contextlib.suppress(OSError):  # full: the loop is awake anyway
                self._wake_w.send(b"\0")

    def poll(self) -> None:
        """Run the completions of the writes that have finished (on the caller's thread)."""
        with contextlib.suppress(OSError):
            while self._wake_r.recv(64):
                pass
        while True:
            with self._cond:
                if not self._finished:
                    return
                callbacks, error = self._finished.popleft()
            for done in callbacks:
                done(error)

    def flush(self, timeout_s: float = 10.0) -> bool:
        """Wait (bounded) until every submission is written, then run the completions."""
        with self._cond:
            idle = self._cond.wait_for(
                lambda: not self._pending and not self._in_flight, timeout=timeout_s
            )
        self.poll()
        return idle

    def close(self) -> None:
        """Write what is pending, then stop the thread; completions are run."""
        with self._cond:
            self._closing = True
            self._cond.notify_all()
        self._thread.join(timeout=30.0)
        self.poll()
        self._wake_r.close()
        self._wake_w.close()
