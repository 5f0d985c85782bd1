"""MAVLink commands (COMMAND_LONG and COMMAND_INT → COMMAND_ACK) and the custom_mode table.

| command                          | what the vehicle does                               |
|----------------------------------|-----------------------------------------------------|
| COMPONENT_ARM_DISARM (400)       | p1 = 1 arm (arming checks apply, "force" ignored), 0 disarm |
| MISSION_START (300)              | AUTO from item p1 to item p2 (0, 0: the whole mission) |
| DO_SET_MODE (176)                | our custom modes, ArduSub aliases, PX4 auto/mission |
| DO_SET_STANDARD_MODE (262)       | p1 = MAV_STANDARD_MODE: MISSION → AUTO, POSITION_HOLD → HOLD |
| DO_SET_MISSION_CURRENT (224)     | p1 = mission seq to head for                        |
| SET_MESSAGE_INTERVAL (511)       | p1 = message id, p2 = interval µs (0 default, −1 off) |
| GET_MESSAGE_INTERVAL (510)       | MESSAGE_INTERVAL                                    |
| REQUEST_MESSAGE (512)            | AUTOPILOT_VERSION, HOME_POSITION, MESSAGE_INTERVAL, |
|                                  | AVAILABLE_MODES (p2 = index 1…n, 0 all), CURRENT_MODE, |
|                                  | AVAILABLE_MODES_MONITOR, PROTOCOL_VERSION (300;     |
|                                  | defined in ``codec``: pymavlink 2.4.50 lacks it)    |
|                                  | or what ``extra_message`` builds (HEARTBEAT, …)     |
| REQUEST_AUTOPILOT_CAPABILITIES (520) | AUTOPILOT_VERSION (legacy)                      |
| REQUEST_PROTOCOL_VERSION (519)   | PROTOCOL_VERSION (legacy)                           |
| GET_HOME_POSITION (410)          | HOME_POSITION (MAVProxy asks every 2 s until it has one) |
| anything else                    | MAV_RESULT_UNSUPPORTED                              |

Results: ACCEPTED; DENIED when a parameter value is invalid (the MAVLink meaning); FAILED
when the vehicle refuses in its current state (arming checks, mode transitions) — the
controller queues the reason as STATUSTEXT itself, comms-level refusals send their own.
Commands for another system or component are ignored.

The legacy SET_MODE message (QGroundControl's mode change for a generic autopilot: the
custom_mode of the AVAILABLE_MODES entry the user picked) is a mode request like
DO_SET_MODE; it has no acknowledgement (the next HEARTBEAT and CURRENT_MODE show the mode),
a refusal is said by STATUSTEXT.

Repeated commands are harmless: a COMMAND_LONG sent again with a higher ``confirmation``
(MAVSDK, QGC and dolphin-gcs do so when an ACK is lost) that equals the last command from
that sender, within ``REPEAT_WINDOW_S``, gets the same ACK (and reply) again and is not
executed a second time. COMMAND_INT has no ``confirmation`` and is always executed.

custom_mode (HEARTBEAT and DO_SET_MODE param2) is the ``ModeId`` value: STANDBY 0,
DEPTH_HOLD 2, AUTO 3, FAILSAFE 9 (never requestable), HOLD 16. DO_SET_MODE also
understands, because stock ground stations send them to a generic-autopilot submarine:

* PX4's encoding (MAVSDK sends it for any autopilot that is not ArduPilot):
  param2 = PX4_CUSTOM_MAIN_MODE_AUTO (4) with param3 = PX4_CUSTOM_SUB_MODE_AUTO_MISSION (4) →
  AUTO (MAVSDK ``start_mission``), with param3 = AUTO_LOITER (3) → HOLD (``pause_mission``);
* ArduSub's mode numbers (pymavlink/MAVProxy map mode names by MAV_TYPE_SUBMARINE):
  3 "AUTO" → AUTO, 16 "POSHOLD" → HOLD and 2 "ALT_HOLD" → DEPTH_HOLD, so that MAVProxy's
  ``mode auto`` and ``mode alt_hold`` work.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from typing import ClassVar, Protocol

from firmware_py.comms.codec import (
    MAVLINK_MSG_ID_PROTOCOL_VERSION,
    MavMessage,
    Peer,
    Say,
    Send,
    addressed_to,
    bounded_put,
    mavlink,
    peer_of,
    protocol_version_message,
)
from firmware_py.comms.geo import Home, to_e7
from firmware_py.comms.mission_server import MissionServer
from firmware_py.comms.standard_modes import (
    MODE_LISTINGS,
    available_modes_message,
    available_modes_monitor_message,
    base_mode_flags,
    mode_of_standard,
)
from firmware_py.comms.streams import StreamRates
from firmware_py.modes import ModeId
from firmware_py.tick_types import Severity

# -- custom_mode ---------------------------------------------------------------------------
CUSTOM_MODE: dict[ModeId, int] = {mode: int(mode) for mode in ModeId}
REQUESTABLE = frozenset({ModeId.STANDBY, ModeId.HOLD, ModeId.AUTO, ModeId.DEPTH_HOLD, ModeId.SYSID})
PX4_MAIN_MODE_AUTO = 4  # px4_custom_mode.h: PX4_CUSTOM_MAIN_MODE_AUTO
PX4_SUB_MODE_AUTO_LOITER = 3  # PX4_CUSTOM_SUB_MODE_AUTO_LOITER
PX4_SUB_MODE_AUTO_MISSION = 4  # PX4_CUSTOM_SUB_MODE_AUTO_MISSION
PX4_AUTO_SUB_MODES: dict[int, ModeId] = {
    PX4_SUB_MODE_AUTO_MISSION: ModeId.AUTO,
    PX4_SUB_MODE_AUTO_LOITER: ModeId.HOLD,
}

CAPABILITIES = (
    mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE  # the pool, served (read only)
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY  # served empty (read only)
    | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
)
REPEAT_WINDOW_S = 5.0  # a resent command this soon after the same one is a repeat [s]


def _whole(value: float, low: int = 0, high: int = 2**24) -> int | None:
    """``value`` as an int if it is integral and within [low, high], else None."""
    if not (math.isfinite(value) and value == int(value) and low <= value <= high):
        return None
    return int(value)


def mode_from_do_set_mode(base_mode: float, custom_mode: float, sub_mode: float) -> ModeId | str:
    """The mode a DO_SET_MODE asks for, or why it cannot be honoured (see module docstring)."""
    base = _whole(base_mode, 0, 255)
    if base is None or not base & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return "only custom modes are supported (param1 needs MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)"
    main, sub = _whole(custom_mode), _whole(sub_mode, 0, 255) if math.isfinite(sub_mode) else 0
    if main is None or sub is None:
        return f"custom mode {custom_mode}/{sub_mode} is not a mode number"
    if main == PX4_MAIN_MODE_AUTO and sub in PX4_AUTO_SUB_MODES:
        return PX4_AUTO_SUB_MODES[sub]
    if sub != 0:
        return f"custom mode {main} with sub mode {sub} is not a mode of this vehicle"
    for mode, number in CUSTOM_MODE.items():
        if number == main:
            return mode if mode in REQUESTABLE else f"mode {mode.name} cannot be requested"
    return f"custom mode {main} is not a mode of this vehicle"


def heartbeat_message(mode: ModeId, armed: bool) -> MavMessage:
    """HEARTBEAT as ground stations must see it: a generic-autopilot submarine.

    ``autopilot`` must stay MAV_AUTOPILOT_GENERIC: MAVSDK switches to ArduPilot's parameter
    encoding and mode numbers for ARDUPILOTMEGA, and pymavlink to PX4's mode names for PX4.
    ``base_mode``: CUSTOM_MODE_ENABLED, the mode's AUTO/GUIDED flags (standard_modes.py),
    SAFETY_ARMED when armed."""
    base_mode = base_mode_flags(mode, armed)
    if mode is ModeId.FAILSAFE:
        status = mavlink.MAV_STATE_CRITICAL
    elif armed:
        status = mavlink.MAV_STATE_ACTIVE
    else:
        status = mavlink.MAV_STATE_STANDBY
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SUBMARINE,
        mavlink.MAV_AUTOPILOT_GENERIC,
        base_mode,
        CUSTOM_MODE[mode],
        status,
        3,  # MAVLink protocol version field, always 3
    )


def _software_version() -> int:
    """flight_sw_version: major.minor.patch of the robodolphin package, type "dev"."""
    try:
        parts = [int(p) for p in metadata.version("robodolphin").split(".")[:3]]
    except (metadata.PackageNotFoundError, ValueError):
        parts = [0, 0, 0]
    major, minor, patch = [*parts, 0, 0, 0][:3]
    return (major & 0xFF) << 24 | (minor & 0xFF) << 16 | (patch & 0xFF) << 8


def autopilot_version_message(sysid: int) -> MavMessage:
    """AUTOPILOT_VERSION with the capability bits of what this firmware implements."""
    return mavlink.MAVLink_autopilot_version_message(
        CAPABILITIES,
        _software_version(),
        0,
        0,
        0,
        [0] * 8,
        [0] * 8,
        [0] * 8,
        0,
        0,
        sysid,  # uid: the system id is unique on our networks
    )


def home_position_message(home: Home) -> MavMessage:
    """HOME_POSITION: home is the origin of the local frame (x = y = z = 0)."""
    return mavlink.MAVLink_home_position_message(
        to_e7(home.lat_deg),
        to_e7(home.lon_deg),
        round(home.alt_m * 1000.0),  # [mm]
        0.0,
        0.0,
        0.0,
        [1.0, 0.0, 0.0, 0.0],
        0.0,
        0.0,
        0.0,
    )


# -- the handler ---------------------------------------------------------------------------
# Each command handler returns (MAV_RESULT, reason to say or "", messages to send after the ACK).
Outcome = tuple[int, str, tuple[MavMessage, ...]]


class Vehicle(Protocol):
    """What commands need from the controller; each returns "" or the refusal's reason."""

    def arm(self) -> str: ...

    def disarm(self) -> str: ...

    def set_mode(self, mode: ModeId) -> str: ...

    def start_mission(self, first_waypoint: int = 0, last_waypoint: int | None = None) -> str: ...

    def command_depth(self, depth_m: float) -> str: ...


@dataclass(frozen=True)
class Command:
    """COMMAND_LONG and COMMAND_INT in one shape (COMMAND_INT's x, y as floats)."""

    peer: Peer
    command: int
    params: tuple[float, float, float, float, float, float, float]
    confirmation: int = 0  # COMMAND_LONG: 0 the first time, +1 for each resend

    def same_as(self, other: Command) -> bool:
        """The same command from the same sender, NaN parameters included."""
        return (
            (self.peer, self.command) == (other.peer, other.command)
            and all(a == b or (math.isnan(a) and math.isnan(b))
                    for a, b in zip(self.params, other.params, strict=True))
        )  # fmt: skip

    @staticmethod
    def from_message(msg: MavMessage) -> Command:
        if msg.get_type() == "COMMAND_INT":
            values = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z)
        else:
            values = (
                msg.param1,
                msg.param2,
                msg.param3,
                msg.param4,
                msg.param5,
                msg.param6,
                msg.param7,
            )
        p = tuple(float(v) for v in values)
        confirmation = int(getattr(msg, "confirmation", 0))
        params = (p[0], p[1], p[2], p[3], p[4], p[5], p[6])
        return Command(peer_of(msg), int(msg.command), params, confirmation)


@dataclass
class CommandCounters:
    accepted: int = 0
    refused: int = 0
    unsupported: int = 0
    ignored: int = 0
    repeats: int = 0  # resent commands acknowledged again, not executed again
    set_mode_messages: int = 0  # SET_MODE messages handled (accepted or refused)


@dataclass(frozen=True)
class _Answered:
    """The last command from a sender, what it was answered, and when."""

    command: Command
    result: int
    replies: tuple[MavMessage, ...]
    at_s: float


_DEPTH_TARGET_FRAMES = (
    mavlink.MAV_FRAME_GLOBAL_INT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
)


class CommandHandler:
    """Answers every command addressed to us with exactly one COMMAND_ACK.

    extra_message : builds other messages for MAV_CMD_REQUEST_MESSAGE (the telemetry task's
        builders: HEARTBEAT, SYS_STATUS, …); returns None for ids it cannot build.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        *,
        send: Send,
        say: Say,
        rates: StreamRates,
        home: Callable[[], Home],
        mission: MissionServer | None = None,
        sysid: int = 1,
        compid: int = 1,
        extra_message: Callable[[int], MavMessage | None] | None = None,
    ) -> None:
        self._vehicle = vehicle
        self._send = send
        self._say = say
        self.rates = rates
        self._home = home
        self._mission = mission
        self.sysid, self.compid = sysid, compid
        self._extra_message = extra_message
        self.counters = CommandCounters()
        self._answered: dict[Peer, _Answered] = {}  # bounded: MAX_PEERS senders
        # The mode last commanded (CURRENT_MODE.intended_custom_mode); None: none yet.
        self.intended_mode: ModeId | None = None
        self._now_s = 0.0

    def handle(self, msg: MavMessage, now_s: float) -> bool:
        kind = msg.get_type()
        if kind == "SET_MODE":
            self._on_set_mode_message(msg)
            return True
        if kind == "SET_POSITION_TARGET_GLOBAL_INT":
            self._on_position_target(msg)
            return True
        if kind not in ("COMMAND_LONG", "COMMAND_INT"):
            return False
        if not addressed_to(msg, self.sysid, self.compid):
            self.counters.ignored += 1
            return True
        cmd = Command.from_message(msg)
        self._now_s = now_s
        last = self._answered.get(cmd.peer)
        if (
            cmd.confirmation > 0
            and last is not None
            and cmd.same_as(last.command)
            and 0.0 <= now_s - last.at_s <= REPEAT_WINDOW_S
        ):
            # Our ACK was lost and the GCS resent: answer again, do not act again.
            self.counters.repeats += 1
            self._ack(cmd, last.result)
            for reply in last.replies:
                self._send(reply)
            return True
        handler = self._HANDLERS.get(cmd.command)
        if handler is None:
            self.counters.unsupported += 1
            self._ack(cmd, mavlink.MAV_RESULT_UNSUPPORTED)
            return True
        result, reason, replies = handler(self, cmd)
        if result == mavlink.MAV_RESULT_ACCEPTED:
            self.counters.accepted += 1
        else:
            self.counters.refused += 1
        bounded_put(self._answered, cmd.peer, _Answered(cmd, result, replies, now_s))
        self._ack(cmd, result)
        if reason:
            self._say(Severity.WARNING, f"{_command_name(cmd.command)} refused: {reason}")
        for reply in replies:
            self._send(reply)
        return True

    def _on_position_target(self, msg: MavMessage) -> None:
        """A target depth as ArduSub takes one in ALT_HOLD (our DEPTH_HOLD): the ``alt`` of
        SET_POSITION_TARGET_GLOBAL_INT, negative below the surface, in MAV_FRAME_GLOBAL_INT
        (as ArduSub's companion examples send it) or MAV_FRAME_GLOBAL_RELATIVE_ALT_INT; only
        the altitude is used, and a target whose type_mask ignores z changes nothing. The
        message has no acknowledgement: a refusal is a STATUSTEXT."""
        if not addressed_to(msg, self.sysid, self.compid):
            self.counters.ignored += 1
            return
        if int(msg.type_mask) & mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE:
            return
        frame = int(msg.coordinate_frame)
        if frame not in _DEPTH_TARGET_FRAMES:
            self._say(Severity.WARNING, f"depth target refused: frame {frame} not supported")
            return
        reason = self._vehicle.command_depth(-float(msg.alt))
        if reason:
            self._say(Severity.WARNING, f"depth target refused: {reason}")
        else:
            self._say(Severity.INFO, f"holding depth {-float(msg.alt):.2f} m")

    def _on_set_mode_message(self, msg: MavMessage) -> None:
        """SET_MODE (no ACK exists): a DO_SET_MODE without the command protocol."""
        if int(msg.target_system) != self.sysid:
            self.counters.ignored += 1
            return
        self.counters.set_mode_messages += 1
        mode = mode_from_do_set_mode(float(msg.base_mode), float(msg.custom_mode), 0.0)
        if isinstance(mode, str):
            self._say(Severity.WARNING, f"SET_MODE refused: {mode}")
            return
        self._request_mode(mode)  # the controller says why when it refuses

    def _request_mode(self, mode: ModeId) -> str:
        reason = self._vehicle.set_mode(mode)
        if not reason:
            self.intended_mode = mode
        return reason

    def _ack(self, cmd: Command, result: int) -> None:
        ack = mavlink.MAVLink_command_ack_message(
            cmd.command, result, 0, 0, cmd.peer.sysid, cmd.peer.compid
        )
        self._send(ack)

    def _vehicle_result(self, reason: str) -> Outcome:
        # The controller has queued its own STATUSTEXT with the reason.
        return (mavlink.MAV_RESULT_FAILED if reason else mavlink.MAV_RESULT_ACCEPTED), "", ()

    def _arm_disarm(self, cmd: Command) -> Outcome:
        action = _whole(cmd.params[0], 0, 1)
        if action is None:
            return mavlink.MAV_RESULT_DENIED, f"param1 = {cmd.params[0]} (1 arm, 0 disarm)", ()
        reason = self._vehicle.arm() if action else self._vehicle.disarm()
        if not reason:
            self.intended_mode = ModeId.HOLD if action else ModeId.STANDBY
        return self._vehicle_result(reason)

    def _mission_start(self, cmd: Command) -> Outcome:
        """param1 = first item, param2 = last item (mission seqs). Last item 0 means the end
        of the mission, so 0, 0 (what MAVSDK, MAVProxy and QGC send) is the whole mission."""
        first, last = _whole(cmd.params[0], 0, 65535), _whole(cmd.params[1], 0, 65535)
        if first is None or last is None:
            return mavlink.MAV_RESULT_DENIED, f"items {cmd.params[0]}, {cmd.params[1]}", ()
        plan = self._mission.plan if self._mission is not None else None
        first_wp, last_wp = 0, None
        if plan is not None and (first or last):
            first_wp_or_none = plan.waypoint_of_seq(first)
            if first_wp_or_none is None:
                return mavlink.MAV_RESULT_DENIED, f"no mission item {first}", ()
            first_wp = first_wp_or_none
            if last:
                last_wp = plan.waypoint_of_seq(last)
                if last_wp is None or last < first:
                    return mavlink.MAV_RESULT_DENIED, f"last item {last} (first {first})", ()
        reason = self._vehicle.start_mission(first_wp, last_wp)
        if not reason:
            self.intended_mode = ModeId.AUTO
        return self._vehicle_result(reason)

    def _set_mode(self, cmd: Command) -> Outcome:
        mode = mode_from_do_set_mode(*cmd.params[:3])
        if isinstance(mode, str):
            return mavlink.MAV_RESULT_DENIED, mode, ()
        return self._vehicle_result(self._request_mode(mode))

    def _set_standard_mode(self, cmd: Command) -> Outcome:
        standard = _whole(cmd.params[0], 0, 255)
        mode = mode_of_standard(standard) if standard is not None else "not a standard mode"
        if isinstance(mode, str):
            return mavlink.MAV_RESULT_FAILED, mode, ()  # the spec: FAILED when unsupported
        return self._vehicle_result(self._request_mode(mode))

    def _set_mission_current(self, cmd: Command) -> Outcome:
        seq = _whole(cmd.params[0], 0, 65535)
        if self._mission is None:
            return mavlink.MAV_RESULT_UNSUPPORTED, "", ()
        if seq is None:
            return mavlink.MAV_RESULT_DENIED, f"param1 = {cmd.params[0]} is not a mission seq", ()
        result, reason = self._mission.set_current(seq)
        accepted = result == mavlink.MAV_RESULT_ACCEPTED
        return result, reason, (self._mission.current_message(seq),) if accepted else ()

    def _set_interval(self, cmd: Command) -> Outcome:
        msg_id = _whole(cmd.params[0])
        if msg_id is None:
            return mavlink.MAV_RESULT_DENIED, f"param1 = {cmd.params[0]} is not a message id", ()
        if reason := self.rates.set(msg_id, cmd.params[1]):
            return mavlink.MAV_RESULT_DENIED, reason, ()
        return mavlink.MAV_RESULT_ACCEPTED, "", ()

    def _interval_message(self, msg_id: int) -> MavMessage:
        interval = self.rates.interval_us(msg_id)
        return mavlink.MAVLink_message_interval_message(msg_id, 0 if interval is None else interval)

    def _get_interval(self, cmd: Command) -> Outcome:
        msg_id = _whole(cmd.params[0])
        if msg_id is None:
            return mavlink.MAV_RESULT_DENIED, f"param1 = {cmd.params[0]} is not a message id", ()
        return mavlink.MAV_RESULT_ACCEPTED, "", (self._interval_message(msg_id),)

    def _available_modes(self, index_param: float) -> tuple[MavMessage, ...] | str:
        """AVAILABLE_MODES: param2 = 0 every mode (index 1…n, in order), else that index."""
        index = _whole(index_param, 0, 255) if math.isfinite(index_param) else 0
        count = len(MODE_LISTINGS)
        if index is None or index > count:
            return f"mode index {index_param} outside 1…{count} (0: all)"
        indices = range(1, count + 1) if index == 0 else (index,)
        return tuple(available_modes_message(i) for i in indices)

    def _requested(self, msg_id: int | None, cmd: Command) -> tuple[MavMessage, ...] | str:
        """The messages MAV_CMD_REQUEST_MESSAGE asks for, or why they cannot be sent."""
        if msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return (autopilot_version_message(self.sysid),)
        if msg_id == mavlink.MAVLINK_MSG_ID_HOME_POSITION:
            return (home_position_message(self._home()),)
        if msg_id == mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES:
            return self._available_modes(cmd.params[1])
        if msg_id == mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES_MONITOR:
            return (available_modes_monitor_message(),)
        if msg_id == MAVLINK_MSG_ID_PROTOCOL_VERSION:
            return (protocol_version_message(),)
        if msg_id == mavlink.MAVLINK_MSG_ID_MESSAGE_INTERVAL:
            asked = _whole(cmd.params[1])
            if asked is not None:
                return (self._interval_message(asked),)
        elif msg_id is not None and self._extra_message is not None:
            reply = self._extra_message(msg_id)
            if reply is not None:
                return (reply,)
        return f"message {cmd.params[0]} cannot be sent"

    def _request_message(self, cmd: Command) -> Outcome:
        replies = self._requested(_whole(cmd.params[0]), cmd)
        if isinstance(replies, str):
            return mavlink.MAV_RESULT_DENIED, replies, ()
        return mavlink.MAV_RESULT_ACCEPTED, "", replies

    def _capabilities(self, cmd: Command) -> Outcome:
        if cmd.params[0] != 1.0:
            return mavlink.MAV_RESULT_DENIED, "param1 must be 1", ()
        return mavlink.MAV_RESULT_ACCEPTED, "", (autopilot_version_message(self.sysid),)

    def _protocol_version(self, cmd: Command) -> Outcome:
        if cmd.params[0] != 1.0:
            return mavlink.MAV_RESULT_DENIED, "param1 must be 1", ()
        return mavlink.MAV_RESULT_ACCEPTED, "", (protocol_version_message(),)

    def _home_position(self, cmd: Command) -> Outcome:
        return mavlink.MAV_RESULT_ACCEPTED, "", (home_position_message(self._home()),)

    _HANDLERS: ClassVar[dict[int, Callable[[CommandHandler, Command], Outcome]]] = {
        mavlink.MAV_CMD_COMPONENT_ARM_DISARM: _arm_disarm,
        mavlink.MAV_CMD_MISSION_START: _mission_start,
        mavlink.MAV_CMD_DO_SET_MODE: _set_mode,
        mavlink.MAV_CMD_DO_SET_STANDARD_MODE: _set_standard_mode,
        mavlink.MAV_CMD_DO_SET_MISSION_CURRENT: _set_mission_current,
        mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: _set_interval,
        mavlink.MAV_CMD_GET_MESSAGE_INTERVAL: _get_interval,
        mavlink.MAV_CMD_REQUEST_MESSAGE: _request_message,
        mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: _capabilities,
        mavlink.MAV_CMD_REQUEST_PROTOCOL_VERSION: _protocol_version,
        mavlink.MAV_CMD_GET_HOME_POSITION: _home_position,
    }


def _command_name(command: int) -> str:
    entry = mavlink.enums["MAV_CMD"].get(command)
    return entry.name.removeprefix("MAV_CMD_") if entry is not None else f"command {command}"
