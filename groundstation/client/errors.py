"""What the client raises: ``GcsError`` and its kinds, each with the exit code of
``dolphin-gcs`` and the vehicle's result and reason where it gave them."""

from __future__ import annotations

from groundstation.link import mavlink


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
