"""A MAVLink ground-station client for one vehicle: heartbeat, missions, commands, parameters.

``VehicleClient`` talks through any ``MavTransport`` (``send``/``recv`` only) and reads time
from an injected monotonic clock, so it runs unchanged over UDP and in-process. Every wait is
bounded; nothing sleeps. One module per MAVLink service, each a part of ``VehicleClient``:

* ``core`` — the receive loop: heartbeats both ways, dispatch, bounded waits, link quality,
  STATUSTEXT (the vehicle's reasons for a refusal);
* ``telemetry`` — the vehicle's state from its stream: mode, armed, position, heading;
* ``commands`` — COMMAND_LONG and what rides on it: arm, mode, mission start, home,
  capabilities;
* ``params`` — the parameter protocol and the encoding of integer parameters;
* ``missions`` — the mission protocol: upload, download, clear;
* ``vehicle`` — ``VehicleClient``, all of them together.

``errors`` holds what they raise (``GcsError`` and its kinds). Mode names are the vehicle's
documented ``custom_mode`` table (docs/mavlink.md): STANDBY 0, AUTO 3, FAILSAFE 9 (entered
by the vehicle only), HOLD 16; pass ``modes=`` for another vehicle.
"""

from groundstation.client.core import DOLPHIN_MODES, REQUESTABLE_MODES, LinkStats, StatusText
from groundstation.client.errors import (
    CommandError,
    GcsError,
    MissionError,
    ParamError,
    VehicleTimeout,
    command_name,
    enum_name,
)
from groundstation.client.missions import item_from_message
from groundstation.client.params import ParamValue, decode_param, encode_param
from groundstation.client.vehicle import VehicleClient
from groundstation.mission import Waypoint, sine_mission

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
    "command_name",
    "decode_param",
    "encode_param",
    "enum_name",
    "item_from_message",
    "sine_mission",
]
