"""Our modes as the MAVLink standard-modes protocol lists them (AVAILABLE_MODES, CURRENT_MODE,
MAV_CMD_DO_SET_STANDARD_MODE; https://mavlink.io/en/services/standard_modes.html).

A ground station that knows no robodolphin (QGroundControl with a generic autopilot) builds
its mode menu from this table: one AVAILABLE_MODES per row, ``mode_index`` 1…6 in this order,
standard modes first (the spec: a mode that is both standard and custom is listed as
standard). A mode is mapped to a standard one only where it means the same:

| mode     | standard mode   | why                                                     |
|----------|-----------------|---------------------------------------------------------|
| AUTO     | MISSION         | follows the uploaded mission                            |
| HOLD     | POSITION_HOLD   | stays where it is (glides to rest; circles after a fence |
|          |                 | breach)                                                  |
| DEPTH_HOLD | ALTITUDE_HOLD | holds the depth (altitude) and lets the horizontal     |
|          |                 | motion go on: the spec's "altitude hold" (ArduSub's      |
|          |                 | ALT_HOLD is listed the same)                             |
| STANDBY  | — (custom)      | disarmed; entered by disarming, so not in a mode menu    |
| FAILSAFE | — (custom)      | servos at trim: it returns nowhere, so not SAFE_RECOVERY; |
|          |                 | entered by the vehicle only                              |
| SYSID    | — (custom)      | flies the identification programme (a scripted gait);   |
|          |                 | no standard mode means that                              |

The HEARTBEAT's ``base_mode`` carries, beside CUSTOM_MODE_ENABLED (and SAFETY_ARMED when
armed), the MAV_MODE_FLAG bits the spec gives each kind of mode: AUTO_ENABLED ("the
system finds its own goal positions") in AUTO, HOLD and DEPTH_HOLD, GUIDED_ENABLED ("the
system flies waypoints / mission items") in AUTO, and STABILIZE_ENABLED in DEPTH_HOLD (as
ArduSub's ALT_HOLD). STANDBY and FAILSAFE set neither.

This is a plain table: no I/O, bounded (one row per ``ModeId``).
"""

from __future__ import annotations

from dataclasses import dataclass

from firmware_py.comms.codec import MavMessage, mavlink
from firmware_py.modes import ModeId

MODE_NAME_LEN = 35  # AVAILABLE_MODES.mode_name is char[35] (with its NUL: ≤ 34 shown)
NON_STANDARD = mavlink.MAV_STANDARD_MODE_NON_STANDARD
_AUTO = mavlink.MAV_MODE_FLAG_AUTO_ENABLED
_GUIDED = mavlink.MAV_MODE_FLAG_GUIDED_ENABLED


@dataclass(frozen=True)
class ModeListing:
    """One mode as AVAILABLE_MODES describes it."""

    mode: ModeId  # our mode; its value is the custom_mode
    standard_mode: int  # MAV_STANDARD_MODE; NON_STANDARD (0) for a mode of ours only
    name: str  # mode_name: what a ground station without metadata shows (≤ 34 characters)
    selectable: bool  # False → MAV_MODE_PROPERTY_NOT_USER_SELECTABLE
    base_flags: int  # HEARTBEAT base_mode bits of this mode (beside CUSTOM_MODE_ENABLED)

    @property
    def properties(self) -> int:
        """MAV_MODE_PROPERTY bits."""
        return 0 if self.selectable else mavlink.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE


MODE_LISTINGS: tuple[ModeListing, ...] = (
    ModeListing(ModeId.AUTO, mavlink.MAV_STANDARD_MODE_MISSION, "Auto", True, _AUTO | _GUIDED),
    ModeListing(ModeId.HOLD, mavlink.MAV_STANDARD_MODE_POSITION_HOLD, "Hold", True, _AUTO),
    ModeListing(
        ModeId.DEPTH_HOLD,
        mavlink.MAV_STANDARD_MODE_ALTITUDE_HOLD,
        "Depth hold",
        True,
        _AUTO | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED,
    ),
    ModeListing(ModeId.STANDBY, NON_STANDARD, "Standby", False, 0),
    ModeListing(ModeId.FAILSAFE, NON_STANDARD, "Failsafe", False, 0),
    ModeListing(ModeId.SYSID, NON_STANDARD, "System identification", True, 0),
)
_BY_MODE: dict[ModeId, ModeListing] = {listing.mode: listing for listing in MODE_LISTINGS}
assert set(_BY_MODE) == set(ModeId), "every mode is listed once"
assert all(len(listing.name) < MODE_NAME_LEN for listing in MODE_LISTINGS)


def listing_of(mode: ModeId) -> ModeListing:
    return _BY_MODE[mode]


def mode_of_standard(standard_mode: int) -> ModeId | str:
    """The mode MAV_CMD_DO_SET_STANDARD_MODE asks for, or why there is none (the spec's
    MAV_RESULT_FAILED: "the mode is not supported by the vehicle")."""
    for listing in MODE_LISTINGS:
        if listing.standard_mode == standard_mode and standard_mode != NON_STANDARD:
            if not listing.selectable:
                return f"standard mode {standard_mode} cannot be requested"
            return listing.mode
    entry = mavlink.enums["MAV_STANDARD_MODE"].get(standard_mode)
    name = entry.name.removeprefix("MAV_STANDARD_MODE_") if entry is not None else standard_mode
    return f"standard mode {name} is not a mode of this vehicle"


def base_mode_flags(mode: ModeId, armed: bool) -> int:
    """HEARTBEAT.base_mode for ``mode``: CUSTOM_MODE_ENABLED, the mode's AUTO/GUIDED bits
    and SAFETY_ARMED when armed."""
    flags = int(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) | _BY_MODE[mode].base_flags
    return (flags | int(mavlink.MAV_MODE_FLAG_SAFETY_ARMED)) if armed else flags


def available_modes_message(index: int) -> MavMessage:
    """AVAILABLE_MODES for ``mode_index`` ``index`` (1…len(MODE_LISTINGS))."""
    listing = MODE_LISTINGS[index - 1]
    return mavlink.MAVLink_available_modes_message(
        len(MODE_LISTINGS),
        index,
        listing.standard_mode,
        int(listing.mode),
        listing.properties,
        listing.name.encode("ascii"),
    )


def current_mode_message(mode: ModeId, intended: ModeId | None) -> MavMessage:
    """CURRENT_MODE: the mode now and the one last commanded (``intended_custom_mode``;
    0 = unknown, which is also STANDBY's number — the spec's "invalid" value)."""
    return mavlink.MAVLink_current_mode_message(
        listing_of(mode).standard_mode, int(mode), int(intended) if intended is not None else 0
    )


def available_modes_monitor_message() -> MavMessage:
    """AVAILABLE_MODES_MONITOR: the set of modes never changes while the vehicle runs, so
    its sequence number is always 0 (and, as the spec asks, it is not streamed)."""
    return mavlink.MAVLink_available_modes_monitor_message(0)
