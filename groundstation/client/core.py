"""The receive loop of the client: heartbeats both ways, dispatch, bounded waits.

Everything the protocols share: the target vehicle (learnt from its first HEARTBEAT),
the last message of each kind, link quality from the sequence numbers, the vehicle's
STATUSTEXTs (reassembled from chunks) and the waits that read them as the reason for a
refusal, and ``_ask``, the request resent on silence that every protocol is built on.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from groundstation.client.errors import VehicleTimeout
from groundstation.link import GCS_COMPONENT, GCS_SYSTEM, MavMessage, MavTransport, mavlink

DOLPHIN_MODES: dict[str, int] = {"STANDBY": 0, "AUTO": 3, "FAILSAFE": 9, "HOLD": 16, "SYSID": 25}
REQUESTABLE_MODES = ("STANDBY", "AUTO", "HOLD", "SYSID")
MAV_TYPE_GCS = mavlink.MAV_TYPE_GCS
UINT16_MAX = 65535
STATUSTEXT_LEN = 50
REASON_WAIT_S = 0.5  # how long to wait for the STATUSTEXT that explains a refusal


@dataclass(frozen=True)
class StatusText:
    t_s: float  # client clock when it arrived [s]
    severity: int  # MAV_SEVERITY (0 emergency … 7 debug)
    text: str


@dataclass
class LinkStats:
    """Packets from the vehicle's system and the gaps in their sequence numbers.

    A packet with the same sequence number as the one before from that component counts as
    a repeat, not as 255 lost packets (a sender that never advances its sequence shows up
    as ``repeated`` ≈ ``received``)."""

    received: int = 0
    lost: int = 0
    repeated: int = 0
    _last_seq: dict[tuple[int, int], int] = field(default_factory=dict, repr=False)

    def on_packet(self, source: tuple[int, int], seq: int) -> None:
        self.received += 1
        last = self._last_seq.get(source)
        if last is not None:
            gap = (seq - last - 1) % 256
            if gap == 255:
                self.repeated += 1
            else:
                self.lost += gap
        self._last_seq[source] = seq

    @property
    def loss_fraction(self) -> float:
        """Lost / (received + lost); 0 before anything arrived."""
        total = self.received + self.lost
        return self.lost / total if total else 0.0


def _text(raw: object) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", errors="replace")
    return str(raw).split("\x00", 1)[0]


Progress = Callable[[int, int], None]  # (items done, total)
Kinds = str | Sequence[str]


class ClientCore:
    """One vehicle's link, seen from the ground station (the part of ``VehicleClient``
    every protocol uses).

    Parameters
    ----------
    transport : the link (``UdpTransport`` or any ``MavTransport``).
    target_system : the vehicle's system id; None learns it from the first vehicle
        HEARTBEAT (``wait_heartbeat``).
    target_component : the autopilot's component id (1); 0 addresses every component.
    clock : monotonic seconds.
    gcs_system, gcs_component : our ids, as the transport packs them (to recognise replies
        addressed to us).
    modes : custom_mode by name.
    heartbeat_period_s : our GCS HEARTBEAT period while pumping.
    """

    def __init__(
        self,
        transport: MavTransport,
        target_system: int | None = None,
        target_component: int = 1,
        *,
        clock: Callable[[], float] = time.monotonic,
        gcs_system: int = GCS_SYSTEM,
        gcs_component: int = GCS_COMPONENT,
        modes: Mapping[str, int] = DOLPHIN_MODES,
        heartbeat_period_s: float = 1.0,
    ) -> None:
        self.transport = transport
        self.target_system = target_system
        self.target_component = target_component
        self.clock = clock
        self.gcs_system, self.gcs_component = gcs_system, gcs_component
        self.modes = dict(modes)
        self.heartbeat_period_s = heartbeat_period_s
        self.link = LinkStats()
        self.named_values: dict[str, float] = {}
        self.statustexts: deque[StatusText] = deque(maxlen=200)
        self.statustext_count = 0  # texts received so far (the deque keeps the last 200)
        self.on_statustext: Callable[[StatusText], None] | None = None
        self.received = 0  # messages dispatched (any source)
        self._latest: dict[str, MavMessage] = {}
        self._arrival: dict[str, int] = {}  # kind → value of ``received`` when it last came
        self._next_heartbeat = -math.inf
        self._chunks: dict[int, list[str]] = {}
        # what the protocols learn of the vehicle: parameter types and their encoding
        # (params), AUTOPILOT_VERSION capabilities (commands)
        self._param_types: dict[str, int] = {}
        self._bytewise: bool | None = None
        self._capabilities: int | None = None
        self._last_from_vehicle = -math.inf
        self.last_heartbeat_s: float | None = None  # client clock of the last vehicle HEARTBEAT

    # -- the receive loop ------------------------------------------------------------------
    def send(self, msg: MavMessage) -> None:
        self.transport.send(msg)

    def send_heartbeat(self) -> None:
        self.send(
            mavlink.MAVLink_heartbeat_message(
                MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3
            )
        )

    def _heartbeat_if_due(self) -> float:
        """Send our HEARTBEAT when due; the time until the next one [s]."""
        now = self.clock()
        if now >= self._next_heartbeat:
            self.send_heartbeat()
            self._next_heartbeat = now + self.heartbeat_period_s
        return self._next_heartbeat - now

    def _recv_one(self, timeout_s: float) -> MavMessage | None:
        until_heartbeat = self._heartbeat_if_due()
        msg = self.transport.recv(max(0.0, min(timeout_s, until_heartbeat)))
        if msg is not None:
            self._dispatch(msg)
        return msg

    def pump(self, timeout_s: float = 0.0) -> int:
        """Receive and dispatch for ``timeout_s`` (0: what is waiting now), sending GCS
        heartbeats when due; returns the number of messages handled."""
        deadline = self.clock() + max(0.0, timeout_s)
        handled = 0
        late = 0
        while True:
            remaining = deadline - self.clock()
            msg = self._recv_one(max(0.0, remaining))
            if msg is not None:
                handled += 1
            if remaining <= 0.0:
                late += 1
                if msg is None or late >= 256:
                    return handled

    def is_vehicle(self, msg: MavMessage) -> bool:
        """True for messages from the target vehicle (its system, and component if set)."""
        if self.target_system is None or msg.get_srcSystem() != self.target_system:
            return False
        return self.target_component == 0 or msg.get_srcComponent() == self.target_component

    def for_us(self, msg: MavMessage) -> bool:
        """True unless the message names a target that is not us."""
        ts = int(getattr(msg, "target_system", 0) or 0)
        tc = int(getattr(msg, "target_component", 0) or 0)
        return ts in (0, self.gcs_system) and tc in (0, self.gcs_component)

    def _dispatch(self, msg: MavMessage) -> None:
        self.received += 1
        if self.target_system is None or msg.get_srcSystem() != self.target_system:
            return
        self.link.on_packet((msg.get_srcSystem(), msg.get_srcComponent()), msg.get_seq())
        if not self.is_vehicle(msg):
            return
        self._last_from_vehicle = self.clock()
        kind = msg.get_type()
        self._latest[kind] = msg
        self._arrival[kind] = self.received
        if kind == "NAMED_VALUE_FLOAT":
            self.named_values[_text(msg.name)] = float(msg.value)
        elif kind == "STATUSTEXT":
            self._on_statustext(msg)
        elif kind == "HEARTBEAT":
            self.last_heartbeat_s = self._last_from_vehicle

    def feed(self, msg: MavMessage) -> None:
        """Take a message that did not come through the transport — one read from a log
        that is being replayed — as if it had just arrived."""
        self._dispatch(msg)

    def _on_statustext(self, msg: MavMessage) -> None:
        text = _text(msg.text)
        chunk_id = int(getattr(msg, "id", 0) or 0)
        if chunk_id:
            parts = self._chunks.setdefault(chunk_id, [])
            parts.append(text)
            if len(text) >= STATUSTEXT_LEN and len(parts) < 20:
                return  # more chunks follow
            text = "".join(self._chunks.pop(chunk_id))
        status = StatusText(self.clock(), int(msg.severity), text)
        self.statustexts.append(status)
        self.statustext_count += 1
        if self.on_statustext is not None:
            self.on_statustext(status)

    def latest(self, kind: str) -> MavMessage | None:
        """The last message of ``kind`` from the vehicle, or None."""
        return self._latest.get(kind)

    def wait_message(
        self,
        kind: Kinds,
        timeout_s: float,
        cond: Callable[[MavMessage], bool] | None = None,
    ) -> MavMessage | None:
        """The next message of ``kind`` (a type name or several) from the vehicle, addressed
        to us or to everyone, for which ``cond`` holds; None after ``timeout_s``."""
        kinds = (kind,) if isinstance(kind, str) else tuple(kind)
        deadline = self.clock() + timeout_s
        while True:
            remaining = deadline - self.clock()
            msg = self._recv_one(max(0.0, remaining))
            if (
                msg is not None
                and msg.get_type() in kinds
                and self.is_vehicle(msg)
                and self.for_us(msg)
                and (cond is None or cond(msg))
            ):
                return msg
            if remaining <= 0.0:
                return None

    def wait_heartbeat(self, timeout_s: float = 10.0) -> MavMessage:
        """Wait for the vehicle's HEARTBEAT (learning ``target_system`` if unknown), sending
        ours meanwhile. Raises ``VehicleTimeout``."""
        deadline = self.clock() + timeout_s
        while True:
            remaining = deadline - self.clock()
            msg = self._recv_one(max(0.0, remaining))
            if msg is not None and msg.get_type() == "HEARTBEAT" and self._vehicle_heartbeat(msg):
                if self.target_system is None:
                    self.target_system = msg.get_srcSystem()
                    self._dispatch_late(msg)
                return msg
            if remaining <= 0.0:
                who = "a vehicle" if self.target_system is None else f"system {self.target_system}"
                raise VehicleTimeout(f"no heartbeat from {who} within {timeout_s:g} s")

    def _vehicle_heartbeat(self, msg: MavMessage) -> bool:
        if msg.type == MAV_TYPE_GCS or msg.autopilot == mavlink.MAV_AUTOPILOT_INVALID:
            return False
        if self.target_system is not None and msg.get_srcSystem() != self.target_system:
            return False
        return self.target_component == 0 or msg.get_srcComponent() == self.target_component

    def _dispatch_late(self, msg: MavMessage) -> None:
        """Dispatch again a message that arrived before the target was known."""
        self.received -= 1
        self._dispatch(msg)

    def _require_target(self) -> tuple[int, int]:
        if self.target_system is None:
            self.wait_heartbeat()
        assert self.target_system is not None
        return self.target_system, self.target_component

    def _since(self, mark: int, kind: str) -> MavMessage | None:
        """The latest ``kind`` if it arrived after the receive count ``mark``."""
        return self._latest.get(kind) if self._arrival.get(kind, -1) > mark else None

    def _texts_since(self, t0: float) -> str:
        """The vehicle's STATUSTEXTs since ``t0`` (client clock), each once, "; "-joined."""
        texts = [s.text for s in self.statustexts if s.t_s >= t0]
        return "; ".join(dict.fromkeys(texts))

    def _reason_after(self, mark: int) -> str:
        """The vehicle's explanation of a refusal: the STATUSTEXTs that arrive after the
        refusing message (``mark`` = ``statustext_count`` when it came), waiting for them
        briefly. robodolphin, like most autopilots, sends the ACK first and the text just
        after; texts from before are not counted, they may belong to an earlier operation."""
        deadline = self.clock() + REASON_WAIT_S
        while True:
            new = self.statustext_count - mark
            remaining = deadline - self.clock()
            if new > 0 or remaining <= 0.0:
                texts = list(self.statustexts)[-new:] if new > 0 else []
                return "; ".join(dict.fromkeys(s.text for s in texts))
            self.pump(min(remaining, 0.05))

    def _ask(
        self,
        request: MavMessage,
        kinds: Kinds,
        what: str,
        timeout_s: float,
        retries: int,
        cond: Callable[[MavMessage], bool] | None = None,
    ) -> MavMessage:
        """Send ``request`` and wait for a reply, resending on silence."""
        for _attempt in range(retries + 1):
            self.send(request)
            msg = self.wait_message(kinds, timeout_s, cond)
            if msg is not None:
                return msg
        raise VehicleTimeout(f"{what}: no answer after {retries + 1} tries")
