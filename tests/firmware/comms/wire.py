"""Test-side MAVLink plumbing: a ground station written with pymavlink, not the firmware.

Every message between the test GCS and the vehicle code is packed to bytes by the sender's
own MAVLink instance and parsed back by the receiver's, so the wire format (field types,
truncation, float32 rounding, MAVLink 2 framing) is exercised as on a real link.
"""

from __future__ import annotations

import heapq
import math
import random
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from firmware_py.comms.codec import mavlink, new_mavlink
from firmware_py.comms.geo import Home, ned_to_global, to_e7
from firmware_py.comms.mission import MissionItem
from firmware_py.guidance.path import sine_path

VEHICLE = (1, 1)
GCS = (255, 190)
HOME = Home(47.397742, 8.545594, 488.0)


class Wire:
    """Packs and parses in both directions (one codec per sender, one per receiver)."""

    def __init__(self, gcs: tuple[int, int] = GCS, vehicle: tuple[int, int] = VEHICLE) -> None:
        self.gcs_tx = new_mavlink(*gcs)
        self.vehicle_tx = new_mavlink(*vehicle)
        self.vehicle_rx = new_mavlink(*vehicle)
        self.gcs_rx = new_mavlink(*gcs)

    @staticmethod
    def _one(parser: Any, data: bytes) -> Any:
        parsed = parser.parse_buffer(data)
        assert parsed is not None and len(parsed) == 1, parsed
        return parsed[0]

    def up(self, msg: Any) -> Any:
        """``msg`` as the vehicle receives it from the GCS."""
        return self._one(self.vehicle_rx, msg.pack(self.gcs_tx))

    def down(self, msg: Any) -> Any:
        """``msg`` as the GCS receives it from the vehicle."""
        return self._one(self.gcs_rx, msg.pack(self.vehicle_tx))


# -- messages a GCS sends ------------------------------------------------------------------
def count(n: int, target: tuple[int, int] = VEHICLE, mission_type: int = 0) -> Any:
    return mavlink.MAVLink_mission_count_message(*target, n, mission_type)


def item_int(
    seq: int,
    x: int,
    y: int,
    *,
    frame: int = mavlink.MAV_FRAME_GLOBAL_INT,
    command: int = mavlink.MAV_CMD_NAV_WAYPOINT,
    radius: float = 0.0,
    z: float = 0.0,
    current: int | None = None,
    target: tuple[int, int] = VEHICLE,
    mission_type: int = 0,
) -> Any:
    current = int(seq == 0) if current is None else current
    return mavlink.MAVLink_mission_item_int_message(
        *target, seq, frame, command, current, 1, 0.0, radius, 0.0, math.nan, x, y, z, mission_type
    )


def item_float(
    seq: int,
    x: float,
    y: float,
    *,
    frame: int = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    radius: float = 0.0,
    target: tuple[int, int] = VEHICLE,
) -> Any:
    return mavlink.MAVLink_mission_item_message(
        *target, seq, frame, 16, int(seq == 0), 1, 0.0, radius, 0.0, 0.0, x, y, 0.0, 0
    )


def request_list(target: tuple[int, int] = VEHICLE, mission_type: int = 0) -> Any:
    return mavlink.MAVLink_mission_request_list_message(*target, mission_type)


def request_int(seq: int, target: tuple[int, int] = VEHICLE, mission_type: int = 0) -> Any:
    return mavlink.MAVLink_mission_request_int_message(*target, seq, mission_type)


def ack(result: int = 0, target: tuple[int, int] = VEHICLE, mission_type: int = 0) -> Any:
    return mavlink.MAVLink_mission_ack_message(*target, result, mission_type)


def clear_all(target: tuple[int, int] = VEHICLE, mission_type: int = 0) -> Any:
    return mavlink.MAVLink_mission_clear_all_message(*target, mission_type)


def command_long(
    command: int, *params: float, target: tuple[int, int] = VEHICLE, confirmation: int = 0
) -> Any:
    p = [*params, *[0.0] * (7 - len(params))]
    return mavlink.MAVLink_command_long_message(*target, command, confirmation, *p)


def gcs_heartbeat() -> Any:
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3
    )


# -- missions ------------------------------------------------------------------------------
def paper_mission(n: int = 20, home: Home = HOME, radius: float = 0.3) -> list[Any]:
    """The paper's sine path (A = 0.5 m, N = 3, 10 m) as MISSION_ITEM_INTs about ``home``."""
    points = sine_path(0.5, 3, 10.0, n, x0_m=1.0, y0_m=1.0)
    items = []
    for seq, (north, east) in enumerate(points):
        lat, lon = ned_to_global(home, float(north), float(east))
        items.append(item_int(seq, to_e7(lat), to_e7(lon), radius=radius))
    return items


def stored(messages: Iterable[Any]) -> tuple[MissionItem, ...]:
    """What the vehicle should store for these MISSION_ITEM_INTs (after the wire)."""
    wire = Wire()
    out = []
    for m in messages:
        m = wire.up(m)
        out.append(
            MissionItem(
                m.seq,
                m.frame,
                m.command,
                m.current,
                m.autocontinue,
                m.param1,
                m.param2,
                m.param3,
                m.param4,
                m.x,
                m.y,
                m.z,
            )
        )
    return tuple(out)


def same_items(a: Iterable[MissionItem], b: Iterable[MissionItem]) -> bool:
    """Equality that treats NaN == NaN (unused params are NaN)."""

    def key(item: MissionItem) -> tuple[Any, ...]:
        values = vars(item).values()
        return tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in values)

    return [key(i) for i in a] == [key(i) for i in b]


# -- a lossy link on simulated time --------------------------------------------------------
@dataclass(order=True)
class _Packet:
    due_s: float
    order: int
    data: bytes = field(compare=False)


class LossyPipe:
    """One direction: each packet is dropped with ``drop``, duplicated with ``dup``, and
    delivered after ``delay_s`` plus a uniform jitter (which reorders close packets)."""

    def __init__(
        self,
        rng: random.Random,
        drop: float = 0.0,
        dup: float = 0.0,
        delay_s: float = 0.005,
        jitter_s: float = 0.0,
    ) -> None:
        self.rng, self.drop, self.dup = rng, drop, dup
        self.delay_s, self.jitter_s = delay_s, jitter_s
        self._queue: list[_Packet] = []
        self._order = 0
        self.sent = self.dropped = self.duplicated = 0

    def push(self, data: bytes, now_s: float) -> None:
        self.sent += 1
        copies = 2 if self.rng.random() < self.dup else 1
        self.duplicated += copies - 1
        for _ in range(copies):
            if self.rng.random() < self.drop:
                self.dropped += 1
                continue
            self._order += 1
            due = now_s + self.delay_s + self.rng.uniform(0.0, self.jitter_s)
            heapq.heappush(self._queue, _Packet(due, self._order, data))

    def pop_due(self, now_s: float) -> list[bytes]:
        out = []
        while self._queue and self._queue[0].due_s <= now_s:
            out.append(heapq.heappop(self._queue).data)
        return out


class UploadClient:
    """The GCS side of a mission upload as the spec (and MAVSDK) does it: MISSION_COUNT, each
    requested item, re-send after ``timeout_s`` of silence up to ``retries`` times, finished
    at the vehicle's MISSION_ACK. ``answers`` lists the request kinds it serves;
    ``nack_legacy`` makes it answer a legacy MISSION_REQUEST with MISSION_ACK UNSUPPORTED, as
    MAVSDK does."""

    def __init__(
        self,
        items: list[Any],
        send: Callable[[Any], None],
        *,
        timeout_s: float = 1.5,
        retries: int = 5,
        answers: tuple[str, ...] = ("MISSION_REQUEST_INT", "MISSION_REQUEST"),
        nack_legacy: bool = False,
    ) -> None:
        self.items, self.send = items, send
        self.timeout_s, self.retries = timeout_s, retries
        self.answers, self.nack_legacy = answers, nack_legacy
        self.result: int | None = None  # MAV_MISSION_RESULT of the final ACK
        self.failed = False  # gave up (timeout)
        self._last_sent: Any = None
        self._last_activity_s = 0.0
        self._retries_left = retries

    @property
    def done(self) -> bool:
        return self.result is not None or self.failed

    def start(self, now_s: float) -> None:
        self._transmit(count(len(self.items)), now_s)

    def _transmit(self, msg: Any, now_s: float) -> None:
        self._last_sent = msg
        self._last_activity_s = now_s
        self.send(msg)

    def on_message(self, msg: Any, now_s: float) -> None:
        if self.done:
            return
        kind = msg.get_type()
        if kind in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
            if kind == "MISSION_REQUEST" and self.nack_legacy:
                self._last_activity_s = now_s
                self.send(ack(mavlink.MAV_MISSION_UNSUPPORTED))
                return
            if kind not in self.answers or not 0 <= msg.seq < len(self.items):
                return
            self._retries_left = self.retries
            self._transmit(self.items[msg.seq], now_s)
        elif kind == "MISSION_ACK":
            self.result = int(msg.type)

    def poll(self, now_s: float) -> None:
        if self.done or now_s - self._last_activity_s < self.timeout_s:
            return
        if self._retries_left == 0:
            self.failed = True
            return
        self._retries_left -= 1
        self._transmit(self._last_sent, now_s)
