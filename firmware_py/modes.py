"""Flight modes as small classes, with transitions as data (ArduPilot's mode.h is the model).

Each mode says what the control tick does in it (its ``Behaviour``), what must hold to
enter it (``check``), and what happens on ``enter`` / ``exit``. ``TRANSITIONS`` lists which
mode may follow which; everything else is refused with a reason. ``custom_mode`` in the
HEARTBEAT is the ``ModeId`` value.

    STANDBY (disarmed) ──arm──▶ HOLD ──▶ AUTO ──mission done──▶ HOLD
         ▲                        ▲ ◀──────┘
         │                        ├──▶ DEPTH_HOLD ◀──▶ AUTO
         │                        ├──▶ SYSID ──programme done──▶ HOLD
         └──── disarm (always) ───┴──── FAILSAFE ◀── any failsafe while armed

A failsafe whose action is "hold" (fence, ground station lost with FS_GCS_ACT = 1) takes
AUTO, DEPTH_HOLD or SYSID to HOLD instead; while any failsafe is active, AUTO, DEPTH_HOLD,
SYSID and HOLD refuse to be entered.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum, IntEnum
from typing import Protocol


class ModeId(IntEnum):
    """Numbered as ArduSub's modes of the same meaning, because pymavlink and MAVProxy name
    a submarine's custom modes by ArduSub's table: they show STANDBY as STABILIZE, AUTO as
    AUTO, FAILSAFE as SURFACE and HOLD as POSHOLD, and ``mode auto`` just works."""

    STANDBY = 0  # disarmed: servos at trim, nothing moves
    DEPTH_HOLD = 2  # armed, holding the commanded depth while the mission goes on (or,
    # without one, the heading it had on entry): ArduSub's ALT_HOLD, its number and meaning
    AUTO = 3  # armed, following the mission with LOS / ALOS guidance
    FAILSAFE = 9  # armed, something failed: servos at trim until the operator acts
    HOLD = 16  # armed, not swimming: the gait winds down and the robot glides to rest
    # (unless the fence stopped it: then it circles there, turning away from the edge)
    SYSID = 25  # armed, flying the identification programme as a scripted gait, no
    # guidance (firmware_py/sysid.py; numbered as ArduCopter's SystemId mode, ArduSub has
    # none; docs/identification.md)


class Behaviour(Enum):
    NEUTRAL = "neutral"  # CPG reset, every channel at its trim pulse
    GLIDE = "glide"  # CPG targets zero: amplitudes and offsets decay smoothly
    FOLLOW = "follow"  # guidance → mapping → CPG
    CIRCLE = "circle"  # mapping → CPG at full yaw offset: HOLD circles where a fence breach
    # stopped it (this body glides for metres: circling is how it stays put)
    SCRIPT = "script"  # the identification programme → CPG (frequency, amplitudes, offsets)
    HEADING = "heading"  # mapping → CPG on the error to a kept heading (DEPTH_HOLD, no mission)


@dataclass(frozen=True)
class VehicleStatus:
    """What the mode checks look at, assembled by the controller each time it asks."""

    nav_valid: bool  # a usable position and heading estimate exists
    mission_valid: bool  # a mission of at least two waypoints is loaded
    failsafe: str  # the active failsafe's reason, "" when none
    depth_fault: str = ""  # why there is no usable depth estimate, "" when there is one
    mission_depth: bool = False  # the mission loaded is a 3-D one (some waypoint has depth)


class ModeContext(Protocol):
    def on_mode_enter(self, mode: ModeId) -> None: ...


class Mode:
    id: ModeId
    armed: bool
    behaviour: Behaviour

    def check(self, status: VehicleStatus) -> str:
        """ "" when the mode may be entered, else the reason it may not."""
        return ""

    def enter(self, ctx: ModeContext) -> None:
        ctx.on_mode_enter(self.id)

    def update(self, status: VehicleStatus) -> Behaviour:
        return self.behaviour

    def exit(self, ctx: ModeContext) -> None:
        return None


class Standby(Mode):
    id, armed, behaviour = ModeId.STANDBY, False, Behaviour.NEUTRAL


class Hold(Mode):
    id, armed, behaviour = ModeId.HOLD, True, Behaviour.GLIDE

    def check(self, status: VehicleStatus) -> str:
        # Arming checks (HOLD is the mode arming enters) and leaving FAILSAFE both need these.
        if status.failsafe:
            return f"failsafe active: {status.failsafe}"
        if not status.nav_valid:
            return "no valid position and heading estimate"
        return ""


class Auto(Mode):
    id, armed, behaviour = ModeId.AUTO, True, Behaviour.FOLLOW

    def check(self, status: VehicleStatus) -> str:
        if status.failsafe:
            return f"failsafe active: {status.failsafe}"
        if not status.mission_valid:
            return "no mission loaded"
        if not status.nav_valid:
            return "no valid position and heading estimate"
        if status.mission_depth and status.depth_fault:
            return f"a 3-D mission needs the depth sensor: {status.depth_fault}"
        return ""


class DepthHold(Mode):
    """ArduSub's ALT_HOLD: the depth held (the one it was at on entry, until commanded),
    the horizontal motion as before — the mission if one is loaded, else the heading."""

    id, armed, behaviour = ModeId.DEPTH_HOLD, True, Behaviour.FOLLOW

    def check(self, status: VehicleStatus) -> str:
        if status.failsafe:
            return f"failsafe active: {status.failsafe}"
        if not status.nav_valid:
            return "no valid position and heading estimate"
        if status.depth_fault:  # ArduSub: "Depth hold requires external pressure sensor"
            return f"depth hold needs the depth sensor: {status.depth_fault}"
        return ""

    def update(self, status: VehicleStatus) -> Behaviour:
        return Behaviour.FOLLOW if status.mission_valid else Behaviour.HEADING


class Failsafe(Mode):
    id, armed, behaviour = ModeId.FAILSAFE, True, Behaviour.NEUTRAL


class SystemId(Mode):
    id, armed, behaviour = ModeId.SYSID, True, Behaviour.SCRIPT

    def check(self, status: VehicleStatus) -> str:
        # the zig-zag steers on the heading estimate; no mission is needed
        if status.failsafe:
            return f"failsafe active: {status.failsafe}"
        if not status.nav_valid:
            return "no valid position and heading estimate"
        return ""


MODES: dict[ModeId, Mode] = {
    m.id: m for m in (Standby(), Hold(), Auto(), DepthHold(), Failsafe(), SystemId())
}

# Which requested transitions are allowed at all (the target's check() still applies).
# FAILSAFE is entered only by the vehicle itself (``ModeMachine.failsafe``), never requested.
TRANSITIONS: frozenset[tuple[ModeId, ModeId]] = frozenset(
    {
        (ModeId.STANDBY, ModeId.HOLD),  # arm
        (ModeId.HOLD, ModeId.AUTO),
        (ModeId.AUTO, ModeId.HOLD),
        (ModeId.FAILSAFE, ModeId.HOLD),  # operator recovers once the cause has cleared
        (ModeId.HOLD, ModeId.STANDBY),  # disarm
        (ModeId.AUTO, ModeId.STANDBY),
        (ModeId.FAILSAFE, ModeId.STANDBY),
        (ModeId.HOLD, ModeId.SYSID),
        (ModeId.SYSID, ModeId.HOLD),
        (ModeId.SYSID, ModeId.STANDBY),
        (ModeId.HOLD, ModeId.DEPTH_HOLD),
        (ModeId.DEPTH_HOLD, ModeId.HOLD),
        (ModeId.AUTO, ModeId.DEPTH_HOLD),
        (ModeId.DEPTH_HOLD, ModeId.AUTO),
        (ModeId.DEPTH_HOLD, ModeId.STANDBY),
    }
)

REFUSAL_HINTS: dict[tuple[ModeId, ModeId], str] = {
    (ModeId.STANDBY, ModeId.AUTO): "disarmed: arm first",
    (ModeId.FAILSAFE, ModeId.AUTO): "in failsafe: recover to HOLD first",
    (ModeId.STANDBY, ModeId.SYSID): "disarmed: arm first",
    (ModeId.FAILSAFE, ModeId.SYSID): "in failsafe: recover to HOLD first",
    (ModeId.AUTO, ModeId.SYSID): "following a mission: HOLD first",
    (ModeId.SYSID, ModeId.AUTO): "flying the identification programme: HOLD first",
    (ModeId.STANDBY, ModeId.DEPTH_HOLD): "disarmed: arm first",
    (ModeId.FAILSAFE, ModeId.DEPTH_HOLD): "in failsafe: recover to HOLD first",
}


class ModeMachine:
    def __init__(self, ctx: ModeContext) -> None:
        self._ctx = ctx
        self.mode: Mode = MODES[ModeId.STANDBY]
        self.refusals = 0

    @property
    def id(self) -> ModeId:
        return self.mode.id

    @property
    def armed(self) -> bool:
        return self.mode.armed

    def request(self, target: ModeId, status: VehicleStatus) -> str:
        """Change mode if allowed; "" on success (or when already there), else the reason."""
        if target == self.mode.id:
            return ""
        key = (self.mode.id, target)
        if key not in TRANSITIONS:
            self.refusals += 1
            hint = REFUSAL_HINTS.get(key, "not allowed")
            return f"{self.mode.id.name} → {target.name} refused: {hint}"
        if reason := MODES[target].check(status):
            self.refusals += 1
            return f"{target.name} refused: {reason}"
        self._switch(target)
        return ""

    def failsafe(self) -> bool:
        """Enter FAILSAFE because of the vehicle's own checks; True if the mode changed.
        A disarmed vehicle stays in STANDBY (the active failsafe blocks arming instead)."""
        if not self.mode.armed or self.mode.id == ModeId.FAILSAFE:
            return False
        self._switch(ModeId.FAILSAFE)
        return True

    def hold(self) -> bool:
        """Stop swimming because of the vehicle's own checks (fence, ground station lost):
        AUTO, DEPTH_HOLD or SYSID → HOLD without HOLD's entry checks; True if the mode
        changed. Any other mode stays (FAILSAFE is already stopped, STANDBY is disarmed)."""
        if self.mode.id not in (ModeId.AUTO, ModeId.DEPTH_HOLD, ModeId.SYSID):
            return False
        self._switch(ModeId.HOLD)
        return True

    def _switch(self, target: ModeId) -> None:
        self.mode.exit(self._ctx)
        self.mode = MODES[target]
        self.mode.enter(self._ctx)
