"""A MAVLink ground-station client for one vehicle: heartbeat, missions, commands, parameters.

``VehicleClient`` talks through any ``MavTransport`` (``send``/``recv`` only) and reads time
from an injected monotonic clock, so it runs unchanged over UDP and in-process. Every wait is
bounded; nothing sleeps. Protocols follow the MAVLink services as a GCS:

* missions (https://mavlink.io/en/services/mission.html): MISSION_COUNT, then each
  MISSION_REQUEST_INT / MISSION_REQUEST answered with MISSION_ITEM_INT; on ``timeout_s`` of
  silence the GCS resends its last message (MISSION_COUNT, or the last item) up to
  ``retries`` times, then cancels (MISSION_ACK OPERATION_CANCELLED). Success is reported
  only for MISSION_ACK ACCEPTED after the last item; any other ACK raises ``MissionError``
  with the vehicle's result name — the vehicle keeps its previous mission;
* commands: COMMAND_LONG resent with an incremented ``confirmation`` until COMMAND_ACK;
* parameters: PARAM_REQUEST_READ / PARAM_SET (always answered by PARAM_VALUE) /
  PARAM_REQUEST_LIST with re-reads of the missing indices. Integer parameters are decoded
  bytewise or C-cast as the vehicle declares in AUTOPILOT_VERSION
  (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE / _C_CAST); without a declaration,
  C-cast for ArduPilot and bytewise otherwise (MAVSDK's rule).

Mode names are the vehicle's documented ``custom_mode`` table (docs/mavlink.md): STANDBY 0,
AUTO 3, FAILSAFE 9 (entered by the vehicle only), HOLD 16; pass ``modes=`` for another
vehicle.
"""

from __future__ import annotations

import math
import struct
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from groundstation.geo import Home, e7_to_ned
from groundstation.link import GCS_COMPONENT, GCS_SYSTEM, MavMessage, MavTransport, mavlink
from groundstation.mission import (
    GLOBAL_FRAMES,
    LOCAL_SCALE,
    Waypoint,
    sine_mission,
)

__all__ = [
    "DOLPHIN_MODES",
    "REQUESTABLE_MODES",
    "CommandError",
    "GcsError",
    "LinkStats",
    "MissionError",
    "ParamError",
    "ParamValue",
    "StatusText",
    "VehicleClient",
    "VehicleTimeout",
    "Waypoint",
    "sine_mission",
]

DOLPHIN_MODES: dict[str, int] = {"STANDBY": 0, "AUTO": 3, "FAILSAFE": 9, "HOLD": 16}
REQUESTABLE_MODES = ("STANDBY", "AUTO", "HOLD")
MISSION = mavlink.MAV_MISSION_TYPE_MISSION
MAV_TYPE_GCS = mavlink.MAV_TYPE_GCS
UINT16_MAX = 65535
STATUSTEXT_LEN = 50
MAX_IN_PROGRESS = 100  # MAV_RESULT_IN_PROGRESS acks waited through per try
REASON_WAIT_S = 0.5  # how long to wait for the STATUSTEXT that explains a refusal
_INT_PARAM_TYPES = {
    mavlink.MAV_PARAM_TYPE_UINT8: (0xFF, False),
    mavlink.MAV_PARAM_TYPE_INT8: (0xFF, True),
    mavlink.MAV_PARAM_TYPE_UINT16: (0xFFFF, False),
    mavlink.MAV_PARAM_TYPE_INT16: (0xFFFF, True),
    mavlink.MAV_PARAM_TYPE_UINT32: (0xFFFFFFFF, False),
    mavlink.MAV_PARAM_TYPE_INT32: (0xFFFFFFFF, True),
}


# -- errors ----------------------------------------------------------------------------------
ATTITUDE_GRACE_S = 2.0  # wait_pose: how long to wait for ATTITUDE once a position is known


class GcsError(Exception):
    """Base of the client's errors; ``exit_code`` is what ``dolphin-gcs`` exits with."""

    exit_code = 1


class VehicleTimeout(GcsError):
    """No vehicle, or it stopped answering within the protocol's retries."""

    exit_code = 3


class MissionError(GcsError):
    """The vehicle refused a mission transfer (``result`` is the MAV_MISSION_RESULT)."""

    def __init__(self, message: str, result: int, reason: str = "") -> None:
        super().__init__(message)
        self.result = result
        self.result_name = enum_name("MAV_MISSION_RESULT", result)
        self.reason = reason


class CommandError(GcsError):
    """A command answered with something other than MAV_RESULT_ACCEPTED."""

    def __init__(self, message: str, command: int, result: int, reason: str = "") -> None:
        super().__init__(message)
        self.command = command
        self.result = result
        self.result_name = enum_name("MAV_RESULT", result)
        self.reason = reason


class ParamError(GcsError):
    """A parameter that does not exist, or a value the vehicle refused (``kept`` is the
    value it answered with)."""

    def __init__(self, message: str, name: str, kept: float | int | None = None) -> None:
        super().__init__(message)
        self.name = name
        self.kept = kept


def enum_name(enum: str, value: int) -> str:
    """``MAV_MISSION_INVALID_PARAM5_X`` for (``"MAV_MISSION_RESULT"``, 13); the number if the
    dialect does not know it."""
    entry = mavlink.enums.get(enum, {}).get(value)
    return entry.name if entry is not None else f"{enum}({value})"


def command_name(command: int) -> str:
    return enum_name("MAV_CMD", command).removeprefix("MAV_CMD_")


# -- value types -----------------------------------------------------------------------------
@dataclass(frozen=True)
class ParamValue:
    name: str
    value: float | int  # decoded: int for integer types, float otherwise
    param_type: int  # MAV_PARAM_TYPE
    index: int  # position in the vehicle's table (65535 / -1: not given)
    count: int  # how many parameters the vehicle has

    @property
    def is_int(self) -> bool:
        return self.param_type in _INT_PARAM_TYPES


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


def _float_bits(value: float) -> int:
    return int(struct.unpack("<I", struct.pack("<f", value))[0])


def _bits_float(bits: int) -> float:
    return float(struct.unpack("<f", struct.pack("<I", bits & 0xFFFFFFFF))[0])


def _f32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def decode_param(raw: float, param_type: int, bytewise: bool) -> float | int:
    """The number a PARAM_VALUE's float field means."""
    spec = _INT_PARAM_TYPES.get(param_type)
    if spec is None:
        return float(raw)
    if not bytewise:
        return int(raw) if math.isfinite(raw) else 0
    mask, signed = spec
    bits = _float_bits(raw) & mask
    if signed and bits > mask >> 1:
        bits -= mask + 1
    return bits


def encode_param(value: float | int, param_type: int, bytewise: bool) -> float:
    """The float field that carries ``value`` for ``param_type``."""
    if param_type not in _INT_PARAM_TYPES:
        return float(value)
    return _bits_float(int(value)) if bytewise else float(int(value))


def item_from_message(msg: MavMessage) -> Waypoint:
    """A downloaded MISSION_ITEM_INT (or legacy float MISSION_ITEM) as a ``Waypoint``."""
    frame = int(msg.frame)
    if msg.get_type() == "MISSION_ITEM_INT":
        x, y = int(msg.x), int(msg.y)
    else:
        scale = 1e7 if frame in GLOBAL_FRAMES else LOCAL_SCALE
        x, y = round(float(msg.x) * scale), round(float(msg.y) * scale)
    return Waypoint(
        lat_e7=x,
        lon_e7=y,
        alt_m=float(msg.z),
        radius_m=float(msg.param2),
        hold_s=float(msg.param1),
        pass_radius_m=float(msg.param3),
        yaw_deg=float(msg.param4),
        frame=frame,
        command=int(msg.command),
        autocontinue=int(msg.autocontinue),
    )


Progress = Callable[[int, int], None]  # (items done, total)
Kinds = str | Sequence[str]


class VehicleClient:
    """One vehicle, seen from the ground station.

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

    # -- vehicle state ---------------------------------------------------------------------
    def mode_name(self, custom_mode: int) -> str:
        for name, number in self.modes.items():
            if number == custom_mode:
                return name
        return f"MODE({custom_mode})"

    @property
    def mode(self) -> str | None:
        hb = self.latest("HEARTBEAT")
        return self.mode_name(int(hb.custom_mode)) if hb is not None else None

    @property
    def armed(self) -> bool | None:
        hb = self.latest("HEARTBEAT")
        if hb is None:
            return None
        return bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    def position_ned(self, home: Home | None) -> tuple[float, float] | None:
        """The vehicle's reported position, NED about ``home`` [m]: from GLOBAL_POSITION_INT
        when home is known, else LOCAL_POSITION_NED (whose origin must then be home)."""
        gpi = self.latest("GLOBAL_POSITION_INT")
        if home is not None and gpi is not None:
            return e7_to_ned(home, int(gpi.lat), int(gpi.lon))
        lpn = self.latest("LOCAL_POSITION_NED")
        return (float(lpn.x), float(lpn.y)) if lpn is not None else None

    def heading_rad(self) -> float | None:
        """Heading from north, clockwise [rad]: ATTITUDE.yaw, else GLOBAL_POSITION_INT.hdg."""
        att = self.latest("ATTITUDE")
        if att is not None and math.isfinite(att.yaw):
            return float(att.yaw)
        gpi = self.latest("GLOBAL_POSITION_INT")
        if gpi is not None and gpi.hdg != UINT16_MAX:
            return math.radians(gpi.hdg / 100.0)
        return None

    def wait_pose(self, home: Home | None, timeout_s: float = 5.0) -> tuple[float, float, float]:
        """(north [m], east [m], heading [rad]) once the vehicle reports them.

        The heading is ATTITUDE's yaw; GLOBAL_POSITION_INT's hdg (0.01° steps) only for a
        vehicle that sends no ATTITUDE within ``ATTITUDE_GRACE_S`` of its position. Taking
        whichever came first made a mission generated here depend on the link's timing
        (issue 14, item 11: the same seed flew two different missions)."""
        deadline = self.clock() + timeout_s
        position_since: float | None = None
        while True:
            pos, att = self.position_ned(home), self.latest("ATTITUDE")
            now = self.clock()
            if pos is not None and position_since is None:
                position_since = now
            if pos is not None and att is not None and math.isfinite(att.yaw):
                return pos[0], pos[1], float(att.yaw)
            hdg = self.heading_rad()
            waited = position_since is not None and now - position_since >= ATTITUDE_GRACE_S
            if pos is not None and hdg is not None and (waited or now >= deadline):
                return pos[0], pos[1], hdg
            remaining = deadline - now
            if remaining <= 0.0:
                raise VehicleTimeout(f"no position and heading from the vehicle in {timeout_s:g} s")
            self.pump(min(remaining, 0.2))

    # -- commands --------------------------------------------------------------------------
    def command(
        self, command: int, *params: float, timeout_s: float = 1.0, retries: int = 3
    ) -> int:
        """COMMAND_LONG ``command`` with up to 7 params; returns COMMAND_ACK's MAV_RESULT.
        Resent (confirmation + 1) on silence; IN_PROGRESS acks extend the wait. Raises
        ``VehicleTimeout`` when no ACK comes."""
        ts, tc = self._require_target()
        if len(params) > 7:
            raise ValueError("COMMAND_LONG has 7 parameters")
        p = [float(v) for v in params] + [0.0] * (7 - len(params))
        self.pump(0.0)  # a late ACK of an earlier command waiting here is not this one's

        def ours(m: MavMessage) -> bool:
            return int(m.command) == command

        for attempt in range(retries + 1):
            self.send(mavlink.MAVLink_command_long_message(ts, tc, command, attempt % 256, *p))
            for _progress in range(MAX_IN_PROGRESS):
                ack = self.wait_message("COMMAND_ACK", timeout_s, ours)
                if ack is None or int(ack.result) != mavlink.MAV_RESULT_IN_PROGRESS:
                    break
            if ack is not None:
                return int(ack.result)
        raise VehicleTimeout(f"{command_name(command)}: no COMMAND_ACK after {retries + 1} tries")

    def command_checked(self, command: int, *params: float, timeout_s: float = 1.0) -> None:
        """``command`` that must be ACCEPTED; raises ``CommandError`` with the vehicle's
        result and its STATUSTEXT reason otherwise."""
        result = self.command(command, *params, timeout_s=timeout_s)
        if result == mavlink.MAV_RESULT_ACCEPTED:
            return
        reason = self._reason_after(self.statustext_count)
        name = enum_name("MAV_RESULT", result).removeprefix("MAV_RESULT_")
        text = f"{command_name(command)} refused ({name})" + (f": {reason}" if reason else "")
        raise CommandError(text, command, result, reason)

    def arm(self) -> None:
        self.command_checked(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)

    def disarm(self) -> None:
        self.command_checked(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0)

    def set_mode(self, name: str) -> None:
        """DO_SET_MODE with MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and the named custom_mode (a
        name of ``modes`` or a number)."""
        key = name.strip().upper()
        if key in self.modes:
            custom = self.modes[key]
        elif key.isdigit():
            custom = int(key)
        else:
            raise ValueError(f"unknown mode {name!r}; modes: {', '.join(self.modes)}")
        self.command_checked(
            mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom, 0
        )

    def start_mission(self) -> None:
        """MAV_CMD_MISSION_START: the mission from its first item."""
        self.command_checked(mavlink.MAV_CMD_MISSION_START, 0, 0)

    def request_message(self, msg_id: int, kind: str, timeout_s: float = 1.0) -> MavMessage:
        """MAV_CMD_REQUEST_MESSAGE ``msg_id`` and the ``kind`` message it brings."""
        mark = self.received
        self.command_checked(mavlink.MAV_CMD_REQUEST_MESSAGE, msg_id, timeout_s=timeout_s)
        msg = self._since(mark, kind) or self.wait_message(kind, timeout_s)
        if msg is None:
            raise VehicleTimeout(f"{kind} was acknowledged but did not arrive")
        return msg

    def home_position(self, timeout_s: float = 1.0) -> Home:
        """Home from HOME_POSITION (MAV_CMD_REQUEST_MESSAGE 242; GET_HOME_POSITION for
        vehicles that do not support it)."""
        try:
            msg = self.request_message(
                mavlink.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION", timeout_s
            )
        except CommandError:
            mark = self.received
            self.command_checked(mavlink.MAV_CMD_GET_HOME_POSITION, timeout_s=timeout_s)
            msg = self._since(mark, "HOME_POSITION") or self.wait_message(
                "HOME_POSITION", timeout_s
            )
            if msg is None:
                raise VehicleTimeout("HOME_POSITION did not arrive") from None
        return Home.from_e7(int(msg.latitude), int(msg.longitude), int(msg.altitude))

    def capabilities(self, timeout_s: float = 1.0) -> int | None:
        """AUTOPILOT_VERSION.capabilities (MAV_PROTOCOL_CAPABILITY bits); None if the vehicle
        does not answer the request."""
        if self._capabilities is None:
            try:
                msg = self.request_message(
                    mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION", timeout_s
                )
            except GcsError:
                return None
            self._capabilities = int(msg.capabilities)
        return self._capabilities

    # -- missions --------------------------------------------------------------------------
    def _mission_reply(self, msg: MavMessage) -> bool:
        return bool(int(getattr(msg, "mission_type", MISSION) or 0) == MISSION)

    def _download_reply(self, msg: MavMessage) -> bool:
        """A reply to a download request: an ACCEPTED MISSION_ACK never is one (the vehicle
        answers with MISSION_COUNT / MISSION_ITEM_INT, or an error ACK) — it is a late or
        repeated answer to an earlier upload, which a lossy link delivers."""
        if not self._mission_reply(msg):
            return False
        return not (
            msg.get_type() == "MISSION_ACK" and int(msg.type) == mavlink.MAV_MISSION_ACCEPTED
        )

    def _mission_ack(self, result: int) -> None:
        ts, tc = self._require_target()
        self.send(mavlink.MAVLink_mission_ack_message(ts, tc, result, MISSION))

    def _mission_refused(self, what: str, ack: MavMessage) -> MissionError:
        result = int(ack.type)
        reason = self._reason_after(self.statustext_count)
        name = enum_name("MAV_MISSION_RESULT", result)
        text = f"{what} refused by the vehicle: {name}" + (f" ({reason})" if reason else "")
        return MissionError(text, result, reason)

    def upload_mission(
        self,
        items: Sequence[Waypoint],
        progress: Progress | None = None,
        timeout_s: float = 1.5,
        retries: int = 5,
    ) -> None:
        """Upload ``items`` as the vehicle's mission (seq = position; item 0 current).

        Returns once the vehicle has answered MISSION_ACK ACCEPTED after the last item.
        Raises ``MissionError`` (the vehicle refused: its result name, and its STATUSTEXT
        reason when it gives one) or ``VehicleTimeout`` (no answer within ``retries``
        resends ``timeout_s`` apart; the transfer is then cancelled). In both cases the
        vehicle keeps its previous mission, as the protocol guarantees.
        """
        ts, tc = self._require_target()
        count = len(items)
        if count > UINT16_MAX:
            raise ValueError(f"{count} items: MISSION_COUNT holds at most {UINT16_MAX}")
        count_msg = mavlink.MAVLink_mission_count_message(ts, tc, count, MISSION)
        self.send(count_msg)
        silent = 0
        last_sent: int | None = None
        sent_last_item = count == 0
        answered = 0
        max_answers = (count + 1) * (retries + 2)
        kinds = ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK")
        while True:
            msg = self.wait_message(kinds, timeout_s, self._mission_reply)
            if msg is None:
                silent += 1
                if silent > retries:
                    self._mission_ack(mavlink.MAV_MISSION_OPERATION_CANCELLED)
                    done = 0 if last_sent is None else last_sent
                    raise VehicleTimeout(
                        f"mission upload timed out at item {done}/{count} after {retries} "
                        "retries; the vehicle keeps its previous mission"
                    )
                if last_sent is None:
                    self.send(count_msg)
                else:
                    self.send(self._item_message(items, last_sent))
                continue
            silent = 0
            if msg.get_type() == "MISSION_ACK":
                if int(msg.type) == mavlink.MAV_MISSION_ACCEPTED:
                    if sent_last_item:
                        if progress is not None:
                            progress(count, count)
                        return
                    continue  # an ACCEPTED from an earlier transfer: not ours
                raise self._mission_refused("mission upload", msg)
            seq = int(msg.seq)
            if not 0 <= seq < count:
                continue  # a request we cannot answer; the vehicle will time out or re-ask
            answered += 1
            if answered > max_answers:
                self._mission_ack(mavlink.MAV_MISSION_OPERATION_CANCELLED)
                raise MissionError(
                    "mission upload cancelled: the vehicle kept re-requesting items",
                    mavlink.MAV_MISSION_OPERATION_CANCELLED,
                )
            if progress is not None:
                progress(seq, count)
            self.send(self._item_message(items, seq))
            last_sent = seq
            sent_last_item = sent_last_item or seq == count - 1

    def _item_message(self, items: Sequence[Waypoint], seq: int) -> MavMessage:
        ts, tc = self._require_target()
        it = items[seq]
        return mavlink.MAVLink_mission_item_int_message(
            ts,
            tc,
            seq,
            it.frame,
            it.command,
            1 if seq == 0 else 0,
            it.autocontinue,
            it.hold_s,
            it.radius_m,
            it.pass_radius_m,
            it.yaw_deg,
            it.lat_e7,
            it.lon_e7,
            it.alt_m,
            MISSION,
        )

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

    def download_mission(self, timeout_s: float = 1.5, retries: int = 5) -> list[Waypoint]:
        """The vehicle's mission (MISSION_REQUEST_LIST, MISSION_REQUEST_INT per item,
        MISSION_ACK). Raises ``MissionError`` / ``VehicleTimeout``."""
        ts, tc = self._require_target()
        reply = self._ask(
            mavlink.MAVLink_mission_request_list_message(ts, tc, MISSION),
            ("MISSION_COUNT", "MISSION_ACK"),
            "mission download",
            timeout_s,
            retries,
            self._download_reply,
        )
        if reply.get_type() == "MISSION_ACK":
            raise self._mission_refused("mission download", reply)
        items: list[Waypoint] = []
        for seq in range(int(reply.count)):

            def wanted(m: MavMessage, seq: int = seq) -> bool:
                if not self._download_reply(m):
                    return False
                return m.get_type() == "MISSION_ACK" or int(m.seq) == seq

            msg = self._ask(
                mavlink.MAVLink_mission_request_int_message(ts, tc, seq, MISSION),
                ("MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"),
                f"mission download (item {seq})",
                timeout_s,
                retries,
                wanted,
            )
            if msg.get_type() == "MISSION_ACK":
                raise self._mission_refused("mission download", msg)
            items.append(item_from_message(msg))
        self._mission_ack(mavlink.MAV_MISSION_ACCEPTED)
        return items

    def clear_mission(self, timeout_s: float = 1.5, retries: int = 5) -> None:
        """MISSION_CLEAR_ALL; raises ``MissionError`` unless ACCEPTED."""
        ts, tc = self._require_target()
        ack = self._ask(
            mavlink.MAVLink_mission_clear_all_message(ts, tc, MISSION),
            "MISSION_ACK",
            "mission clear",
            timeout_s,
            retries,
            self._mission_reply,
        )
        if int(ack.type) != mavlink.MAV_MISSION_ACCEPTED:
            raise self._mission_refused("mission clear", ack)

    # -- parameters ------------------------------------------------------------------------
    def param_bytewise(self) -> bool:
        """True when integer parameters travel bytewise (see the module docstring)."""
        if self._bytewise is None:
            caps = self.capabilities()
            if caps is not None and caps & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE:
                self._bytewise = True
            elif caps is not None and caps & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST:
                self._bytewise = False
            else:
                hb = self.latest("HEARTBEAT")
                ardupilot = hb is not None and hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
                self._bytewise = not ardupilot
        return self._bytewise

    def _param_value(self, msg: MavMessage) -> ParamValue:
        name = _text(msg.param_id)
        ptype = int(msg.param_type)
        self._param_types[name] = ptype
        value = decode_param(float(msg.param_value), ptype, self.param_bytewise())
        return ParamValue(name, value, ptype, int(msg.param_index), int(msg.param_count))

    def _param_missing(self, name: str, t0: float) -> GcsError:
        if self._last_from_vehicle <= t0:
            return VehicleTimeout(f"parameter {name}: the vehicle does not answer")
        reason = self._texts_since(t0)
        return ParamError(
            f"parameter {name}: no value from the vehicle" + (f" ({reason})" if reason else ""),
            name,
        )

    def param_get(self, name: str, timeout_s: float = 1.0, retries: int = 2) -> ParamValue:
        """PARAM_REQUEST_READ by name. Raises ``ParamError`` when the vehicle is alive but
        sends no value (unknown name), ``VehicleTimeout`` when it is silent."""
        ts, tc = self._require_target()
        self.param_bytewise()
        t0 = self.clock()
        request = mavlink.MAVLink_param_request_read_message(ts, tc, name.encode(), -1)

        def named(m: MavMessage) -> bool:
            return _text(m.param_id) == name

        try:
            msg = self._ask(request, "PARAM_VALUE", f"parameter {name}", timeout_s, retries, named)
        except VehicleTimeout:
            raise self._param_missing(name, t0) from None
        return self._param_value(msg)

    def param_set(
        self, name: str, value: float, timeout_s: float = 1.0, retries: int = 2
    ) -> ParamValue:
        """PARAM_SET and the PARAM_VALUE that answers it. Raises ``ParamError`` when the
        vehicle keeps another value (with its STATUSTEXT reason) or has no such parameter."""
        ts, tc = self._require_target()
        ptype = self._param_types.get(name)
        if ptype is None:
            ptype = self.param_get(name, timeout_s, retries).param_type
        is_int = ptype in _INT_PARAM_TYPES
        if is_int and not (math.isfinite(value) and float(value).is_integer()):
            raise ParamError(f"{name} is an integer parameter, {value} is not an integer", name)
        bytewise = self.param_bytewise()
        raw = encode_param(int(value) if is_int else float(value), ptype, bytewise)
        t0 = self.clock()
        request = mavlink.MAVLink_param_set_message(ts, tc, name.encode(), raw, ptype)

        def named(m: MavMessage) -> bool:
            return _text(m.param_id) == name

        try:
            msg = self._ask(request, "PARAM_VALUE", f"setting {name}", timeout_s, retries, named)
        except VehicleTimeout:
            raise self._param_missing(name, t0) from None
        mark = self.statustext_count
        answer = self._param_value(msg)
        wanted: float | int = int(value) if is_int else _f32(float(value))
        if answer.value != wanted and not (
            isinstance(answer.value, float) and math.isnan(answer.value) and math.isnan(wanted)
        ):
            reason = self._reason_after(mark)
            raise ParamError(
                f"{name} = {value:g} refused, it stays {answer.value:g}"
                + (f": {reason}" if reason else ""),
                name,
                answer.value,
            )
        return answer

    def param_list(
        self, timeout_s: float = 1.5, retries: int = 3, progress: Progress | None = None
    ) -> list[ParamValue]:
        """Every parameter, in the vehicle's index order (PARAM_REQUEST_LIST, then
        PARAM_REQUEST_READ by index for the ones that got lost)."""
        ts, tc = self._require_target()
        self.param_bytewise()
        by_index: dict[int, ParamValue] = {}
        count: int | None = None
        self.send(mavlink.MAVLink_param_request_list_message(ts, tc))
        silent = 0
        while count is None or len(by_index) < count:
            msg = self.wait_message("PARAM_VALUE", timeout_s)
            if msg is not None:
                silent = 0
                pv = self._param_value(msg)
                count = pv.count
                if 0 <= pv.index < UINT16_MAX:
                    by_index[pv.index] = pv
                    if progress is not None:
                        progress(len(by_index), count)
                continue
            silent += 1
            if silent > retries:
                if count is None:
                    raise VehicleTimeout(f"parameter list: no answer after {retries + 1} tries")
                raise ParamError(f"parameter list incomplete: {len(by_index)}/{count}", "")
            if count is None:
                self.send(mavlink.MAVLink_param_request_list_message(ts, tc))
            else:
                for index in sorted(set(range(count)) - set(by_index)):
                    self.send(mavlink.MAVLink_param_request_read_message(ts, tc, b"", index))
        return [by_index[i] for i in sorted(by_index)]

    # -- conveniences ----------------------------------------------------------------------
    def sine_mission_here(
        self,
        home: Home,
        *,
        amplitude_m: float = 0.5,
        periods: float = 3,
        length_m: float = 10.0,
        n_points: int = 31,
        radius_m: float = 0.0,
        timeout_s: float = 5.0,
    ) -> list[Waypoint]:
        """The paper's mission from the vehicle's reported position and heading."""
        x0, y0, heading = self.wait_pose(home, timeout_s)
        return sine_mission(
            x0,
            y0,
            heading,
            home,
            amplitude_m=amplitude_m,
            periods=periods,
            length_m=length_m,
            n_points=n_points,
            radius_m=radius_m,
        )
