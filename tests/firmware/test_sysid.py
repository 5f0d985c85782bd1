"""Mode SYSID's scripted programme (firmware_py/sysid.py): each manoeuvre's gait in turn,
the zig-zag flipping on the heading, HOLD asked for at the end. (The programme flown with
the plant and identified: tests/plant/test_identify.py.)"""

from __future__ import annotations

import math

from firmware_py.config import controller_config, new_param_store
from firmware_py.frame import DOLPHIN
from firmware_py.modes import ModeId
from firmware_py.sysid import Programme, ScriptState, script_step
from firmware_py.tick_types import Severity
from vehicles.maneuvers import ManeuverStep

CFG = controller_config(new_param_store(DOLPHIN).values(), DOLPHIN)
MAPPING = CFG.mapping
STEPS = (
    ManeuverStep("straight", 2.0, 0.6, 1.0, 0.0),
    ManeuverStep("turn", 2.0, 0.8, 1.0, -1.0),
    ManeuverStep("zigzag", 10.0, 0.6, 1.0, 1.0, zigzag_deg=20.0),
    ManeuverStep("glide", 1.0, 0.6, 0.0, 0.0),
)
US = 1_000_000


def test_each_manoeuvre_sets_frequency_amplitudes_and_offsets_in_turn() -> None:
    state = ScriptState()
    state, out = script_step(STEPS, state, 5 * US, 0.0, MAPPING)  # the first tick: t = 0
    assert out.step == 0 and out.frequency_hz == 0.6
    assert out.command.amp_target_rad == MAPPING.amp_max_rad
    assert not any(out.command.offset_target_rad)
    state, out = script_step(STEPS, state, 7 * US + 1, 0.0, MAPPING)  # 2 s on: the turn
    assert out.step == 1 and out.frequency_hz == 0.8
    for i, x in zip(MAPPING.steering, MAPPING.yaw_max_rad, strict=True):
        assert out.command.offset_target_rad[i] == -x  # to port: every steering joint
    state, out = script_step(STEPS, state, 19 * US + 1, 0.0, MAPPING)  # the glide
    assert out.step == 3 and not any(out.command.amp_target_rad)
    state, out = script_step(STEPS, state, 20 * US + 1, 0.0, MAPPING)  # 15 s: the end
    assert out.step is None and not any(out.command.amp_target_rad)


def test_the_zigzag_flips_when_the_heading_has_moved_its_angle() -> None:
    steer = MAPPING.steering[0]
    state, out = script_step(STEPS, ScriptState(), 0, 0.0, MAPPING)
    t = 4 * US + 1  # the zig-zag begins, heading 10°: to starboard first
    state, out = script_step(STEPS, state, t, math.radians(10.0), MAPPING)
    assert out.step == 2 and out.command.offset_target_rad[steer] > 0
    sides = []
    for heading_deg in (25.0, 29.0, 31.0, 20.0, 0.0, -9.0, -11.0, 0.0, 31.0):
        t += US // 10
        state, out = script_step(STEPS, state, t, math.radians(heading_deg), MAPPING)
        sides.append(math.copysign(1.0, out.command.offset_target_rad[steer]))
    # 20° from the 10° it began at: port at 30° and on, starboard again at −10°
    assert sides == [1, 1, -1, -1, -1, -1, 1, 1, -1]


def test_the_programme_announces_each_manoeuvre_and_asks_for_hold_at_its_end() -> None:
    said: list[str] = []
    asked: list[ModeId] = []

    def say(severity: Severity, text: str) -> None:
        said.append(text)

    def request(mode: ModeId) -> str:
        asked.append(mode)
        return ""

    programme = Programme(STEPS)
    for k in range(0, 16 * 50):  # 16 s at 50 Hz
        steering = programme.steer(k * 20_000, 0.0, CFG, say, request)
        if programme.cpg is not None:
            assert programme.cpg.freq_hz == STEPS[programme.state.step].frequency_hz
        assert math.isnan(steering.heading_error_rad)
    assert said[:4] == ["sysid 1/4: straight", "sysid 2/4: turn", "sysid 3/4: zigzag",
                        "sysid 4/4: glide"]  # fmt: skip
    assert said[4] == "identification programme complete" and asked[0] == ModeId.HOLD
    assert programme.cpg is None
    programme.restart()
    programme.steer(99 * US, 0.0, CFG, say, request)
    assert said[-1] == "sysid 1/4: straight"  # entered again: from the beginning
