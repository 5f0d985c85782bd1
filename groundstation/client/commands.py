"""COMMAND_LONG and what rides on it: arm, disarm, mode, mission start, message requests
(home position, capabilities). A command is resent with an incremented ``confirmation``
until COMMAND_ACK; MAV_RESULT_IN_PROGRESS acks extend the wait."""

from __future__ import annotations

from firmware_py.comms.geo import Home
from groundstation.client.core import ClientCore
from groundstation.client.errors import (
    CommandError,
    GcsError,
    VehicleTimeout,
    command_name,
    enum_name,
)
from groundstation.link import MavMessage, mavlink

MAX_IN_PROGRESS = 100  # MAV_RESULT_IN_PROGRESS acks waited through per try


class CommandProtocol(ClientCore):
    """COMMAND_LONG with retries, and the commands built on it."""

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

    def set_standard_mode(self, standard_mode: int) -> None:
        """MAV_CMD_DO_SET_STANDARD_MODE (MAV_STANDARD_MODE: MISSION 6, POSITION_HOLD 1, …),
        the vehicle-independent way to change mode; raises ``CommandError`` when refused."""
        self.command_checked(mavlink.MAV_CMD_DO_SET_STANDARD_MODE, standard_mode)

    def available_modes(self, timeout_s: float = 1.0, retries: int = 3) -> list[MavMessage]:
        """Every AVAILABLE_MODES of the vehicle, by mode_index: all at once (REQUEST_MESSAGE
        435, param2 = 0), then each missing index on its own (the spec's sequence)."""
        modes: dict[int, MavMessage] = {}
        total: int | None = None
        for _attempt in range(retries + 1):
            missing = [0] if total is None else [i for i in range(1, total + 1) if i not in modes]
            if not missing:
                break
            for index in missing:
                mark = self.received
                self.command_checked(mavlink.MAV_CMD_REQUEST_MESSAGE,
                                     mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES, index)  # fmt: skip
                latest = self._since(mark, "AVAILABLE_MODES")
                if latest is not None:
                    modes[int(latest.mode_index)] = latest
                    total = int(latest.number_modes)
                while True:
                    if total is not None and (index == 0 and len(modes) >= total):
                        break
                    if index != 0 and index in modes:
                        break
                    msg = self.wait_message("AVAILABLE_MODES", timeout_s)
                    if msg is None:
                        break
                    modes[int(msg.mode_index)] = msg
                    total = int(msg.number_modes)
        if total is None or len(modes) < total:
            raise VehicleTimeout(f"AVAILABLE_MODES: {len(modes)} of {total} received")
        return [modes[i] for i in sorted(modes)]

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
