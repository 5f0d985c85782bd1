"""A Zenoh session that publishes on one key and receives from others without blocking.

Zenoh's default subscriber queue is bounded and, when nobody drains it, blocks the session's
receive thread — stalling every other subscription. Here every subscriber is a callback that
only appends the payload to a bounded ring (``RingQueue``) and returns; the owner drains the
ring from its own thread. When the ring is full the oldest payload is dropped and counted.

A consumer that waits on more than Zenoh (the firmware also waits for its ground station's
UDP datagrams) asks for ``wakeup_fd()``: a socket that becomes readable when a payload
arrives, to ``select`` on beside its other sockets; ``clear_wakeup()`` before draining.
"""

from __future__ import annotations

import contextlib
import socket
import threading
from collections import deque
from collections.abc import Sequence
from typing import Any

from mavzenoh.config import ZenohEndpoints, session_config


class RingQueue:
    """Bounded FIFO shared between Zenoh's callback thread and one consumer."""

    def __init__(self, capacity: int) -> None:
        self._items: deque[tuple[str, bytes]] = deque(maxlen=capacity)
        self._cond = threading.Condition()
        self.received = 0
        self.overflowed = 0  # payloads dropped because the consumer fell behind
        self._wake_r: socket.socket | None = None
        self._wake_w: socket.socket | None = None
        self._wake_pending = False  # a byte is in the wake-up socket, not yet cleared

    def put(self, key: str, payload: bytes) -> None:
        with self._cond:
            if len(self._items) == self._items.maxlen:
                self.overflowed += 1
            self._items.append((key, payload))
            self.received += 1
            self._cond.notify()
            if self._wake_w is not None and not self._wake_pending:
                self._wake_pending = True  # one byte per wake-up, not one per payload
                # full or closed: the consumer is awake or gone anyway
                with contextlib.suppress(OSError):
                    self._wake_w.send(b"\0")

    def wakeup_fd(self) -> int:
        """A file descriptor that is readable while payloads may be waiting (created on
        first use). Call ``clear_wakeup()`` before draining the queue."""
        with self._cond:
            if self._wake_r is None:
                self._wake_r, self._wake_w = socket.socketpair()
                self._wake_r.setblocking(False)
                self._wake_w.setblocking(False)
                self._wake_pending = bool(self._items)
                if self._wake_pending:
                    self._wake_w.send(b"\0")
            return self._wake_r.fileno()

    def clear_wakeup(self) -> None:
        """Consume the wake-up: the next payload makes ``wakeup_fd()`` readable again."""
        with self._cond:
            if self._wake_r is None or not self._wake_pending:
                return
            self._wake_pending = False
            # One recv: at most one byte is ever pending (put and wakeup_fd send one only
            # while _wake_pending was False, under the same lock) — a second recv would
            # only raise BlockingIOError, a syscall and an exception at every wake-up
            with contextlib.suppress(OSError):  # BlockingIOError: nothing there
                self._wake_r.recv(64)

    def close(self) -> None:
        for sock in (self._wake_r, self._wake_w):
            if sock is not None:
                sock.close()

    def get(self, timeout_s: float) -> tuple[str, bytes] | None:
        """The oldest payload, waiting at most ``timeout_s`` (wall clock) for one."""
        with self._cond:
            if not self._items:
                self._cond.wait_for(lambda: bool(self._items), max(timeout_s, 0.0))
            return self._items.popleft() if self._items else None

    def get_nowait(self) -> tuple[str, bytes] | None:
        with self._cond:
            return self._items.popleft() if self._items else None

    def __len__(self) -> int:
        return len(self._items)


class FrameLink:
    """One Zenoh session: ``send`` publishes on ``publish_key`` (or any key given),
    ``recv`` returns (key, payload) from the subscribed keys."""

    def __init__(
        self,
        endpoints: ZenohEndpoints,
        publish_keys: Sequence[str],
        subscribe_keys: Sequence[str],
        capacity: int = 256,
    ) -> None:
        import zenoh

        self.queue = RingQueue(capacity)
        self.sent = 0
        # Always the project's one config: multicast and gossip scouting off, explicit
        # loopback endpoints (mavzenoh/config.py).
        self._session: Any = zenoh.open(session_config(endpoints))
        self._publishers: dict[str, Any] = {
            key: self._session.declare_publisher(key) for key in publish_keys
        }
        self._subscribers: list[Any] = [
            self._session.declare_subscriber(key, self._on_sample) for key in subscribe_keys
        ]

    def _on_sample(self, sample: Any) -> None:
        self.queue.put(str(sample.key_expr), sample.payload.to_bytes())

    def send(self, key: str, payload: bytes) -> None:
        self._publishers[key].put(payload)
        self.sent += 1

    def recv(self, timeout_s: float) -> tuple[str, bytes] | None:
        return self.queue.get(timeout_s)

    def recv_nowait(self) -> tuple[str, bytes] | None:
        return self.queue.get_nowait()

    @property
    def overflowed(self) -> int:
        """Payloads the receive queue dropped because its consumer fell behind."""
        return self.queue.overflowed

    def counters(self) -> dict[str, int]:
        """Sent, received and dropped payloads, for a process's stats."""
        return {"sent": self.sent, "received": self.queue.received, "overflowed": self.overflowed}

    def wakeup_fd(self) -> int:
        """Readable when a payload has arrived (``RingQueue.wakeup_fd``)."""
        return self.queue.wakeup_fd()

    def clear_wakeup(self) -> None:
        self.queue.clear_wakeup()

    def peers(self) -> int:
        """How many Zenoh peers or routers this session is connected to."""
        info = self._session.info
        return len(list(info.peers_zid())) + len(list(info.routers_zid()))

    def close(self) -> None:
        for sub in self._subscribers:
            sub.undeclare()
        for pub in self._publishers.values():
            pub.undeclare()
        self._session.close()
        self.queue.close()

    def __enter__(self) -> FrameLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
