"""QGroundControl's connect sequence, replayed: there is no headless QGC, so this is its
order, timings and retries as read in its source, driven by messages and an explicit clock.

Read from mavlink/qgroundcontrol: ``src/Vehicle/InitialConnectStateMachine`` (the states in
order: AUTOPILOT_VERSION, PROTOCOL_VERSION, standard modes, component information,
parameters, mission, geofence, rally), ``StandardModes.cc`` (AVAILABLE_MODES one index at a
time from 1, names of standard modes replaced by QGC's own: POSITION_HOLD "Position",
MISSION "Mission", …), ``MissionManager/PlanManager.h`` (1500 ms ack timeout, 5 retries),
``ParameterManager`` (PARAM_REQUEST_LIST, then missing indices re-requested by
PARAM_REQUEST_READ in batches of 10 after 3000 ms without a value, 5 tries each),
``GeoFenceManager::supported`` / ``RallyPointManager::supported`` (the capability bit *and*
a maximum protocol version ≥ 200, which comes from PROTOCOL_VERSION; a failed request sets
it to 100), ``Vehicle::setFlightMode`` (for a firmware plugin without DO_SET_MODE support,
the generic one: the legacy SET_MODE message with the mode's custom_mode and the current
base_mode with CUSTOM_MODE_ENABLED), and the command queue (3 tries, ``confirmation``
incremented on each resend).

``QgcReplay`` is transport-free: ``feed(msg, now_s)`` for every message from the vehicle,
``poll(now_s)`` regularly, ``send`` is injected. The sequence is a generator that yields
what it waits for (a message predicate and a deadline).
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from dataclasses import dataclass, field
from typing import Any

from firmware_py.comms.codec import mavlink, text_field

C = mavlink
ACK_TIMEOUT_S = 1.5  # PlanManager::_ackTimeoutMilliseconds
PLAN_RETRIES = 5  # PlanManager::_maxRetryCount
COMMAND_TIMEOUT_S = 3.0  # Vehicle::_mavCommandAckTimeoutMSecs (3000 in the versions read)
COMMAND_TRIES = 3  # Vehicle::_mavCommandMaxRetryCount
MESSAGE_TIMEOUT_S = 3.0  # waiting for the requested message after its ACK
PARAM_WAIT_S = 3.0  # ParameterManager::_waitingParamTimeoutTimer
PARAM_LIST_RETRIES = 4  # _maxInitialRequestListRetry
PARAM_INDEX_RETRIES = 5  # _maxInitialLoadRetrySingleParam
PARAM_BATCH = 10  # re-requests by index per timeout
QGC_NAMES = {  # StandardModes::gotMessage: QGC's own names for standard modes
    C.MAV_STANDARD_MODE_POSITION_HOLD: "Position",
    C.MAV_STANDARD_MODE_ORBIT: "Orbit",
    C.MAV_STANDARD_MODE_CRUISE: "Cruise",
    C.MAV_STANDARD_MODE_ALTITUDE_HOLD: "Altitude",
    C.MAV_STANDARD_MODE_SAFE_RECOVERY: "Safe Recovery",
    C.MAV_STANDARD_MODE_MISSION: "Mission",
    C.MAV_STANDARD_MODE_LAND: "Land",
    C.MAV_STANDARD_MODE_TAKEOFF: "Takeoff",
}
MAV_COMP_ID_ALL = 0
COMPONENT_METADATA = 397  # ComponentInformationManager asks for it (not in pymavlink 2.4.50)


@dataclass
class Wait:
    """What the sequence waits for: a message ``match`` accepts, until ``deadline_s``."""

    match: Callable[[Any], bool]
    deadline_s: float


@dataclass
class FlightMode:
    name: str  # as QGC shows it
    standard_mode: int
    custom_mode: int
    selectable: bool  # in QGC's mode menu


@dataclass
class Seen:
    """What QGC knows at the end of the connect sequence."""

    capabilities: int | None = None
    max_proto_version: int = 0
    protocol_version_result: str = ""
    modes: list[FlightMode] = field(default_factory=list)
    comp_info_result: str = ""
    params: dict[str, float] = field(default_factory=dict)
    param_count: int | None = None
    params_re_requested: int = 0
    mission: list[Any] = field(default_factory=list)
    mission_complete: bool = False
    fence: list[Any] | None = None  # None: skipped (QGC's supported() was false)
    rally: list[Any] | None = None
    skipped: list[str] = field(default_factory=list)
    modes_monitor_seq: int = -1  # StandardModes::_lastSeq
    modes_requests: int = 0  # re-requests of the list a monitor started
    log: list[str] = field(default_factory=list)  # the steps, for docs/mavlink.md

    def mode_name(self, custom_mode: int) -> str:
        """StandardModes::flightMode: the name of the mode the HEARTBEAT reports."""
        for mode in self.modes:
            if mode.custom_mode == custom_mode:
                return mode.name
        return f"Unknown {custom_mode}"

    @property
    def menu(self) -> list[str]:
        """StandardModes::flightModes: the selectable modes."""
        return [m.name for m in self.modes if m.selectable]


Sequence = Generator[Wait, Any, None]


class QgcReplay:
    def __init__(self, send: Callable[[Any], None], sysid: int = 1, compid: int = 1) -> None:
        self._send = send
        self.target = (sysid, compid)
        self.seen = Seen()
        self.now_s = 0.0
        self.heartbeat: Any = None
        self.finished = False
        self._wait: Wait | None = None
        self._gen: Sequence | None = None
        self._confirmation = 0

    # -- the driver's calls --------------------------------------------------------------
    def run(self, sequence: Sequence, now_s: float) -> None:
        """Start a sequence (``connect()``, ``load_plan(type)``, ``set_flight_mode(name)``)."""
        self.now_s = now_s
        self.finished = False
        self._gen = sequence
        self._resume(None)

    def feed(self, msg: Any, now_s: float) -> None:
        self.now_s = now_s
        if msg.get_srcSystem() != self.target[0]:
            return
        if msg.get_type() == "HEARTBEAT":
            self.heartbeat = msg
        if self._wait is not None and self._wait.match(msg):
            self._resume(msg)

    def poll(self, now_s: float) -> None:
        self.now_s = now_s
        if self._wait is not None and now_s >= self._wait.deadline_s:
            self._resume(None)

    def _resume(self, value: Any) -> None:
        assert self._gen is not None
        try:
            self._wait = self._gen.send(value)
        except StopIteration:
            self._wait = None
            self.finished = True

    def _wait_for(self, match: Callable[[Any], bool], timeout_s: float) -> Wait:
        return Wait(match, self.now_s + timeout_s)

    def note(self, text: str) -> None:
        self.seen.log.append(f"{self.now_s:7.3f} s  {text}")

    # -- building blocks -----------------------------------------------------------------
    def command(self, command: int, *params: float) -> Generator[Wait, Any, int | None]:
        """The command queue: COMMAND_LONG, resent with confirmation + 1 on silence."""
        p = [float(v) for v in params] + [0.0] * (7 - len(params))
        for confirmation in range(COMMAND_TRIES):
            self._send(C.MAVLink_command_long_message(*self.target, command, confirmation, *p))
            ack = yield self._wait_for(
                lambda m: m.get_type() == "COMMAND_ACK" and m.command == command,
                COMMAND_TIMEOUT_S,
            )
            if ack is not None:
                return int(ack.result)
        return None

    def request_message(self, msg_id: int, param2: float = 0.0) -> Generator[Wait, Any, Any]:
        """Vehicle::requestMessage: the command, then the message; None on any failure."""
        kind = C.mavlink_map[msg_id].msgname if msg_id in C.mavlink_map else ""
        result = yield from self.command(C.MAV_CMD_REQUEST_MESSAGE, msg_id, param2)
        if result != C.MAV_RESULT_ACCEPTED:
            return ("no ACK" if result is None else C.enums["MAV_RESULT"][result].name), None
        msg = yield self._wait_for(lambda m: m.get_type() == kind, MESSAGE_TIMEOUT_S)
        return ("no message" if msg is None else "ok"), msg

    # -- the connect sequence ------------------------------------------------------------
    def connect(self) -> Sequence:
        seen = self.seen
        hb = yield self._wait_for(lambda m: m.get_type() == "HEARTBEAT", 10.0)
        if hb is None:
            self.note("no HEARTBEAT")
            return
        self.note(f"HEARTBEAT base_mode {hb.base_mode:#04x} custom_mode {hb.custom_mode}")
        outcome, version = yield from self.request_message(C.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
        seen.capabilities = int(version.capabilities) if version is not None else 0
        self.note(f"AUTOPILOT_VERSION: {outcome}, capabilities {seen.capabilities:#x}")
        outcome, protocol = yield from self.request_message(300)  # PROTOCOL_VERSION
        seen.protocol_version_result = outcome
        mavlink2 = seen.capabilities & C.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        # Vehicle::_setMaxProtoVersion from the answer's max_version; without one, MAVLink 1
        answered = protocol is not None and mavlink2
        seen.max_proto_version = int(protocol.max_version) if answered else 100
        self.note(f"PROTOCOL_VERSION: {outcome} → max protocol {seen.max_proto_version}")
        yield from self._standard_modes()
        outcome, _ = yield from self.request_message(COMPONENT_METADATA)
        seen.comp_info_result = outcome
        self.note(f"COMPONENT_METADATA: {outcome}")
        yield from self._parameters()
        seen.mission = (yield from self.load_plan(C.MAV_MISSION_TYPE_MISSION)) or []
        for mission_type, bit, name in (
            (C.MAV_MISSION_TYPE_FENCE, C.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE, "fence"),
            (C.MAV_MISSION_TYPE_RALLY, C.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY, "rally"),
        ):
            if seen.capabilities & bit and seen.max_proto_version >= 200:
                items = yield from self.load_plan(mission_type)
            else:
                items = None
                seen.skipped.append(name)
                self.note(f"{name}: skipped (capability {bool(seen.capabilities & bit)}, "
                          f"max protocol {seen.max_proto_version})")  # fmt: skip
            if name == "fence":
                seen.fence = items
            else:
                seen.rally = items
        self.note("initial connect complete")

    def _standard_modes(self) -> Sequence:
        """StandardModes::request: index 1, then mode_index + 1 until number_modes; the
        list is kept only when complete (a failed request leaves QGC without modes)."""
        index = 1
        modes: list[FlightMode] = []
        while True:
            outcome, msg = yield from self.request_message(C.MAVLINK_MSG_ID_AVAILABLE_MODES, index)
            if msg is None:
                self.note(f"AVAILABLE_MODES {index}: {outcome}")
                return
            standard = int(msg.standard_mode)
            name = QGC_NAMES.get(standard, text_field(msg.mode_name))
            cannot_be_set = bool(msg.properties & C.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE)
            if name in ("Takeoff", "VTOL Takeoff", "Orbit", "Land", "Return"):
                cannot_be_set = True  # QGC shows these as buttons
            modes.append(FlightMode(name, standard, int(msg.custom_mode), not cannot_be_set))
            self.note(f"AVAILABLE_MODES {msg.mode_index}/{msg.number_modes}: {name!r} "
                      f"custom {msg.custom_mode} standard {standard}")  # fmt: skip
            if msg.mode_index >= msg.number_modes:
                self.seen.modes = modes
                return
            index = int(msg.mode_index) + 1

    def _parameters(self) -> Sequence:
        seen = self.seen
        received: dict[int, str] = {}
        tries: dict[int, int] = {}
        for attempt in range(PARAM_LIST_RETRIES + 1):
            self._send(C.MAVLink_param_request_list_message(self.target[0], MAV_COMP_ID_ALL))
            msg = yield self._wait_for(lambda m: m.get_type() == "PARAM_VALUE", PARAM_WAIT_S)
            if msg is not None:
                break
            self.note(f"PARAM_REQUEST_LIST: nothing (try {attempt + 1})")
        else:
            return
        while True:
            if msg is not None:
                seen.param_count = int(msg.param_count)
                received[int(msg.param_index)] = text_field(msg.param_id)
                seen.params[text_field(msg.param_id)] = float(msg.param_value)
                if len(received) >= seen.param_count:
                    break
            else:  # the waiting timer: re-request what is missing, by index
                assert seen.param_count is not None
                missing = [i for i in range(seen.param_count) if i not in received]
                batch = [i for i in missing if tries.get(i, 0) < PARAM_INDEX_RETRIES]
                if not batch:
                    self.note(f"parameters: gave up on {len(missing)}")
                    break
                for index in batch[:PARAM_BATCH]:
                    tries[index] = tries.get(index, 0) + 1
                    seen.params_re_requested += 1
                    self._send(C.MAVLink_param_request_read_message(*self.target, b"", index))
            msg = yield self._wait_for(lambda m: m.get_type() == "PARAM_VALUE", PARAM_WAIT_S)
        self.note(f"parameters: {len(received)}/{seen.param_count}, "
                  f"{seen.params_re_requested} re-requested by index")  # fmt: skip

    def load_plan(self, mission_type: int) -> Generator[Wait, Any, list[Any] | None]:
        """PlanManager::loadFromVehicle for ``mission_type``; the items, None on failure."""
        name = C.enums["MAV_MISSION_TYPE"][mission_type].name.removeprefix("MAV_MISSION_TYPE_")

        def of_type(kind: str) -> Callable[[Any], bool]:
            return lambda m: (
                m.get_type() in (kind, "MISSION_ACK") and int(m.mission_type) == mission_type
            )

        count = None
        for _ in range(PLAN_RETRIES + 1):
            self._send(C.MAVLink_mission_request_list_message(*self.target, mission_type))
            reply = yield self._wait_for(of_type("MISSION_COUNT"), ACK_TIMEOUT_S)
            if reply is not None:
                break
        if reply is None or reply.get_type() == "MISSION_ACK":
            self.note(f"{name}: {'timeout' if reply is None else 'error ACK'}")
            return None
        count = int(reply.count)
        items: list[Any] = []
        retries = 0
        while len(items) < count:
            seq = len(items)
            self._send(C.MAVLink_mission_request_int_message(*self.target, seq, mission_type))
            item = yield self._wait_for(
                lambda m, s=seq: (
                    of_type("MISSION_ITEM_INT")(m) and (m.get_type() == "MISSION_ACK" or m.seq == s)
                ),
                ACK_TIMEOUT_S,
            )
            if item is None:
                retries += 1
                if retries > PLAN_RETRIES:
                    self.note(f"{name}: item {seq} never came")
                    return None
                continue
            if item.get_type() == "MISSION_ACK":
                self.note(f"{name}: error ACK {item.type}")
                return None
            retries = 0
            items.append(item)
        self._send(C.MAVLink_mission_ack_message(*self.target, C.MAV_MISSION_ACCEPTED,
                                                 mission_type))  # fmt: skip
        self.note(f"{name}: {count} items")
        if mission_type == C.MAV_MISSION_TYPE_MISSION:
            self.seen.mission_complete = True
        return items

    # -- after connecting ----------------------------------------------------------------
    def monitor_modes(self, listen_s: float) -> Sequence:
        """What mainline QGC does with AVAILABLE_MODES_MONITOR once the initial connect is
        over (``Vehicle.cc`` passes it on only then): ``StandardModes::
        availableModesMonitorReceived`` re-requests the whole list when ``seq`` differs from
        the last one seen — and ``_lastSeq`` starts at −1, so the first monitor does too. A
        failed re-request keeps the list QGC had (``gotMessage`` commits only a complete
        one). Listens for ``listen_s``."""
        deadline = self.now_s + listen_s
        while self.now_s < deadline:
            monitor = yield self._wait_for(
                lambda m: m.get_type() == "AVAILABLE_MODES_MONITOR", deadline - self.now_s
            )
            if monitor is None:
                return
            if int(monitor.seq) != self.seen.modes_monitor_seq:
                self.seen.modes_monitor_seq = int(monitor.seq)
                self.seen.modes_requests += 1
                self.note(f"AVAILABLE_MODES_MONITOR seq {monitor.seq}: re-requesting the modes")
                yield from self._standard_modes()

    def set_flight_mode(self, name: str) -> Sequence:
        """Vehicle::setFlightMode for the generic plugin: SET_MODE, no acknowledgement;
        QGC then sees the mode in the HEARTBEATs."""
        mode = next(m for m in self.seen.modes if m.name == name)
        base = int(self.heartbeat.base_mode) if self.heartbeat is not None else 0
        base_mode = (base & ~1) | C.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        self._send(C.MAVLink_set_mode_message(self.target[0], base_mode, mode.custom_mode))
        self.note(f"SET_MODE {name!r}: custom_mode {mode.custom_mode}, base {base_mode:#04x}")
        hb = yield self._wait_for(
            lambda m: m.get_type() == "HEARTBEAT" and int(m.custom_mode) == mode.custom_mode,
            5.0,
        )
        self.note(f"HEARTBEAT shows {self.seen.mode_name(int(hb.custom_mode))!r}"
                  if hb is not None else "mode not changed within 5 s")  # fmt: skip

    def arm(self) -> Sequence:
        result = yield from self.command(C.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        self.note(f"arm: {result}")
