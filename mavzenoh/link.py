"""A Zenoh session that publishes on one key and receives from others without blocking.

Zenoh's default subscriber queue is bounded and, when nobody drains it, blocks the session's
receive thread — stalling every other subscription. Here every subscriber is a callback that
only appends the payload to a bounded ring (``RingQueue``) and returns; the owner drains the
ring from its own thread. When the ring is full the oldest payload is dropped and counted.
"""

from __future__ import annotations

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

    def put(self, key: str, payload: bytes) -> None:
        with self._cond:
            if len(self._items) == self._items.maxlen:
                self.overflowed += 1
            self._items.append((key, payload))
            self.received += 1
            self._cond.notify()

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

    def __enter__(self) -> FrameLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
