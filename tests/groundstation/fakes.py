"""Test doubles for the ground station: a simulated clock, and the firmware's own MAVLink
endpoint in memory as the vehicle (tests may import the firmware; the ground station may not).

Every message is packed by its sender's MAVLink instance and parsed by the receiver's, as on
a real link, and either direction can drop chosen messages.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable
from typing import Any

os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import common as mavlink

from firmware_py.comms.codec import statustext_messages
from firmware_py.comms.commands import heartbeat_message
from firmware_py.comms.gcs import GcsEndpoint
from firmware_py.controller import Controller
from firmware_py.messages import PositionFix, SensorFrame

LINK_PERIOD_S = 0.02  # the firmware's link loop

Drop = Callable[[Any], bool]


def never(msg: Any) -> bool:
    return False


class FakeClock:
    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


class Packer:
    """One side's MAVLink instance: packs (advancing the sequence) and parses."""

    def __init__(self, sysid: int, compid: int) -> None:
        self.tx: Any = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.rx: Any = mavlink.MAVLink(None)

    def pack(self, msg: Any) -> bytes:
        data = bytes(msg.pack(self.tx))
        self.tx.seq = (self.tx.seq + 1) % 256
        return data

    def parse(self, data: bytes) -> Any:
        (msg,) = self.rx.parse_buffer(data)
        return msg


class EndpointVehicle:
    """A ``MavTransport`` whose far end is a firmware ``GcsEndpoint`` on ``clock``.

    ``recv`` advances the clock in link-loop steps (polling the endpoint: timeouts, the
    parameter stream) and sends a vehicle HEARTBEAT every second. ``silent`` stops the
    vehicle answering and sending anything (it has vanished)."""

    def __init__(
        self, clock: FakeClock, drop_up: Drop = never, drop_down: Drop = never, sysid: int = 1
    ) -> None:
        self.clock = clock
        self.drop_up, self.drop_down = drop_up, drop_down
        self.controller = Controller()
        self.controller.tick(SensorFrame(0, 0.0, 0.0, PositionFix(0, 1.0, 1.0)))  # nav valid
        self.endpoint = GcsEndpoint.create(self.controller, self._vehicle_send, sysid=sysid)
        self.gcs = Packer(255, 190)
        self.vehicle = Packer(sysid, 1)
        self.inbox: deque[Any] = deque()
        self.sent: list[Any] = []  # what the GCS sent, in order (dropped ones included)
        self.up: list[Any] = []  # what the vehicle received
        self.silent = False
        self._next_heartbeat = 0.0

    def _vehicle_send(self, msg: Any) -> None:
        if self.silent:
            return
        parsed = self.gcs.parse(self.vehicle.pack(msg))
        if not self.drop_down(parsed):
            self.inbox.append(parsed)

    def heartbeat(self) -> None:
        modes = self.controller.modes
        self._vehicle_send(heartbeat_message(modes.id, modes.armed))

    # -- MavTransport ----------------------------------------------------------------------
    def send(self, msg: Any) -> None:
        parsed = self.vehicle.parse(self.gcs.pack(msg))
        self.sent.append(parsed)
        if self.silent or self.drop_up(parsed):
            return
        self.up.append(parsed)
        self.endpoint.handle(parsed, self.clock.t)

    def recv(self, timeout_s: float) -> Any:
        end = self.clock.t + max(0.0, timeout_s)
        while not self.inbox:
            if self.clock.t >= end:
                return None
            self.clock.t = min(end, self.clock.t + LINK_PERIOD_S)
            if self.clock.t >= self._next_heartbeat:
                self._next_heartbeat = self.clock.t + 1.0
                self.heartbeat()
            self.endpoint.poll(self.clock.t)
            while self.controller.statustext:  # the telemetry task's job in the firmware
                severity, text = self.controller.statustext.popleft()
                for out in statustext_messages(int(severity), text, 1):
                    self._vehicle_send(out)
        return self.inbox.popleft()
