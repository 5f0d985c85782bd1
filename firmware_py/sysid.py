"""The identification programme flown as a scripted gait (mode SYSID, after ArduCopter's
SystemId mode): the manoeuvres of `vehicles.maneuvers.identification_programme`, one after
the other, with no guidance — so that the flight a user records is the one the plan
describes (``dolphin-plant identify --plan``; docs/identification.md).

    state, out = script_step(steps, state, time_usec, psi_rad, mapping)

or, in the control tick, ``Programme`` (its state, its announcements, HOLD at its end).

Each manoeuvre sets the CPG's frequency, its amplitudes (× CPG_AMPn) and the steering
joints' offsets (× MAP_Xn, + to starboard); a zig-zag flips its offsets each time the
heading has moved its angle from where the zig-zag began (the Kempf zig-zag, on the
estimated heading). ``out.step`` is None once the programme has ended.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from firmware_py.angles import wrap_pi
from firmware_py.config import ControllerConfig
from firmware_py.cpg import CpgCommand, CpgConfig
from firmware_py.mapping import MappingConfig
from firmware_py.modes import ModeId
from firmware_py.tick_types import Severity, Steering
from vehicles.maneuvers import ManeuverStep, step_at


@dataclass(frozen=True)
class ScriptState:
    start_usec: int | None = None  # when the programme began (its first tick) [µs]
    step: int = -1  # the manoeuvre flown last tick
    side: float = 0.0  # a zig-zag's current side (+1 starboard, −1 port)
    base_heading_rad: float = math.nan  # heading when the zig-zag began [rad]


@dataclass(frozen=True)
class ScriptOutput:
    step: int | None  # the manoeuvre being flown; None: the programme has ended
    command: CpgCommand  # the CPG's targets, gait joints [rad]
    frequency_hz: float  # the CPG's frequency [Hz]


def script_step(
    steps: tuple[ManeuverStep, ...],
    state: ScriptState,
    time_usec: int,
    psi_rad: float,
    mapping: MappingConfig,
) -> tuple[ScriptState, ScriptOutput]:
    """The programme's targets at ``time_usec`` [µs] with the heading estimate ``psi_rad``."""
    start = state.start_usec if state.start_usec is not None else time_usec
    index = step_at(steps, (time_usec - start) * 1e-6)
    n = len(mapping.amp_max_rad)
    if index is None:
        still = (0.0,) * n
        return ScriptState(start, len(steps)), ScriptOutput(None, CpgCommand(still, still), 0.0)
    m = steps[index]
    side, base = state.side, state.base_heading_rad
    if index != state.step:  # a new manoeuvre
        side, base = m.steer, psi_rad
    if m.kind == "zigzag" and math.isfinite(psi_rad) and math.isfinite(base):
        turned = wrap_pi(psi_rad - base)
        threshold = math.radians(m.zigzag_deg)
        if side > 0 and turned >= threshold:
            side = -abs(m.steer)
        elif side < 0 and turned <= -threshold:
            side = abs(m.steer)
    amplitude = tuple(m.amplitude * a for a in mapping.amp_max_rad)
    offset = [0.0] * n
    for i, x in zip(mapping.steering, mapping.yaw_max_rad, strict=True):
        offset[i] = side * x
    out = ScriptOutput(index, CpgCommand(amplitude, tuple(offset)), m.frequency_hz)
    return ScriptState(start, index, side, base), out


class Programme:
    """Mode SYSID's side of the control tick: the programme flown from its beginning each
    time the mode is entered (``restart``), each manoeuvre announced, HOLD asked for at its
    end; ``cpg`` is the CPG's configuration at the manoeuvre's frequency while it flies
    (None otherwise: the configured one)."""

    def __init__(self, steps: tuple[ManeuverStep, ...]) -> None:
        self.steps = steps
        self.restart()

    def restart(self) -> None:
        self.state = ScriptState()
        self.cpg: CpgConfig | None = None

    def steer(
        self,
        time_usec: int,
        psi_rad: float,
        cfg: ControllerConfig,
        say: Callable[[Severity, str], None],
        request: Callable[[ModeId], str],
    ) -> Steering:
        last = self.state.step
        self.state, out = script_step(self.steps, self.state, time_usec, psi_rad, cfg.mapping)
        self.cpg = None
        if out.step is None:
            say(Severity.INFO, "identification programme complete")
            request(ModeId.HOLD)
        else:
            if out.step != last:
                kind = self.steps[out.step].kind
                say(Severity.INFO, f"sysid {out.step + 1}/{len(self.steps)}: {kind}")
            self.cpg = replace(cfg.cpg, freq_hz=out.frequency_hz)
        return Steering(None, math.nan, out.command)
