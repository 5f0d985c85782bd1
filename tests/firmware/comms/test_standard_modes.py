"""The standard-modes protocol, SET_MODE, repeated commands and MISSION_START's items,
against the real controller through real pymavlink bytes (the Bench of test_commands)."""

from __future__ import annotations

import math

import pytest

from firmware_py.comms.codec import mavlink
from firmware_py.comms.commands import REPEAT_WINDOW_S, heartbeat_message
from firmware_py.comms.standard_modes import MODE_LISTINGS, MODE_NAME_LEN, base_mode_flags
from firmware_py.modes import ModeId
from tests.firmware.comms.test_commands import Bench
from tests.firmware.comms.wire import paper_mission

C = mavlink
AVAILABLE_MODES = C.MAVLINK_MSG_ID_AVAILABLE_MODES


def armed_with_mission(n_items: int = 20) -> Bench:
    """A bench whose vehicle has a position, the paper's mission (uploaded) and is armed."""
    bench = Bench()
    bench.navigate()
    mission = paper_mission(n_items)
    assert bench.mission.handle(bench.wire.up(mission_count(n_items)), 0.0)
    for item in mission:
        bench.mission.handle(bench.wire.up(item), 0.0)
    assert bench.mission.plan is not None and bench.mission.plan.count == n_items
    assert bench.controller.arm() == ""
    bench.out.clear()
    return bench


def mission_count(n: int) -> object:
    return C.MAVLink_mission_count_message(1, 1, n, 0)


def test_all_modes_at_once_and_one_by_index_as_qgc_asks() -> None:
    bench = Bench()
    replies = bench.command(C.MAV_CMD_REQUEST_MESSAGE, AVAILABLE_MODES, 0)
    assert replies[0].get_type() == "COMMAND_ACK" and replies[0].result == C.MAV_RESULT_ACCEPTED
    modes = replies[1:]
    assert [m.get_type() for m in modes] == ["AVAILABLE_MODES"] * 6
    assert [m.mode_index for m in modes] == [1, 2, 3, 4, 5, 6]
    assert {m.number_modes for m in modes} == {6}
    table = {m.custom_mode: (m.standard_mode, m.mode_name, m.properties) for m in modes}
    not_selectable = C.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE
    assert table == {
        3: (C.MAV_STANDARD_MODE_MISSION, "Auto", 0),
        16: (C.MAV_STANDARD_MODE_POSITION_HOLD, "Hold", 0),
        2: (C.MAV_STANDARD_MODE_ALTITUDE_HOLD, "Depth hold", 0),
        0: (C.MAV_STANDARD_MODE_NON_STANDARD, "Standby", not_selectable),
        9: (C.MAV_STANDARD_MODE_NON_STANDARD, "Failsafe", not_selectable),
        25: (C.MAV_STANDARD_MODE_NON_STANDARD, "System identification", 0),
    }
    assert all(len(m.mode_name) < MODE_NAME_LEN for m in modes)
    # QGC's StandardModes asks for index 1, then mode_index + 1 until it has number_modes
    for index in range(1, 7):
        ack, mode = bench.command(C.MAV_CMD_REQUEST_MESSAGE, AVAILABLE_MODES, index)
        assert ack.result == C.MAV_RESULT_ACCEPTED and mode.mode_index == index
        assert mode.custom_mode == modes[index - 1].custom_mode
    for bad in (7, 255, -1, 0.5):
        assert bench.ack(C.MAV_CMD_REQUEST_MESSAGE, AVAILABLE_MODES, bad) == C.MAV_RESULT_DENIED


def test_current_mode_and_the_monitor_on_request() -> None:
    bench = armed_with_mission()
    bench.handler.intended_mode = None
    assert bench.ack(C.MAV_CMD_DO_SET_STANDARD_MODE, C.MAV_STANDARD_MODE_MISSION) == 0
    assert bench.handler.intended_mode is ModeId.AUTO
    ack, monitor = bench.command(
        C.MAV_CMD_REQUEST_MESSAGE, C.MAVLINK_MSG_ID_AVAILABLE_MODES_MONITOR
    )
    assert ack.result == C.MAV_RESULT_ACCEPTED and monitor.get_type() == "AVAILABLE_MODES_MONITOR"
    assert monitor.seq == 0


@pytest.mark.parametrize(
    ("standard", "mode"),
    [(C.MAV_STANDARD_MODE_MISSION, ModeId.AUTO), (C.MAV_STANDARD_MODE_POSITION_HOLD, ModeId.HOLD)],
)
def test_do_set_standard_mode(standard: int, mode: ModeId) -> None:
    bench = armed_with_mission()
    if mode is ModeId.HOLD:
        bench.controller.set_mode(ModeId.AUTO)
    assert bench.ack(C.MAV_CMD_DO_SET_STANDARD_MODE, standard) == C.MAV_RESULT_ACCEPTED
    assert bench.controller.modes.id is mode


@pytest.mark.parametrize(
    "standard",
    [
        C.MAV_STANDARD_MODE_NON_STANDARD,
        C.MAV_STANDARD_MODE_SAFE_RECOVERY,  # FAILSAFE is a custom mode: it returns nowhere
        C.MAV_STANDARD_MODE_TAKEOFF,
        C.MAV_STANDARD_MODE_LAND,
        99,
        math.nan,
    ],
)
def test_standard_modes_we_do_not_have_fail_as_the_spec_says(standard: float) -> None:
    bench = armed_with_mission()
    assert bench.ack(C.MAV_CMD_DO_SET_STANDARD_MODE, standard) == C.MAV_RESULT_FAILED
    assert bench.controller.modes.id is ModeId.HOLD
    assert "standard mode" in bench.said[-1][1]


def test_a_refused_standard_mode_is_failed_with_the_controllers_reason() -> None:
    bench = Bench()  # disarmed, no mission
    assert bench.ack(C.MAV_CMD_DO_SET_STANDARD_MODE, C.MAV_STANDARD_MODE_MISSION) == (
        C.MAV_RESULT_FAILED
    )
    assert bench.controller.modes.id is ModeId.STANDBY
    assert "AUTO refused" in bench.controller.statustext[-1][1]


def test_set_mode_message_is_how_qgc_changes_a_generic_vehicles_mode() -> None:
    """QGC (no DO_SET_MODE for a generic autopilot) sends SET_MODE with the custom_mode of
    the AVAILABLE_MODES entry and its current base_mode with CUSTOM_MODE_ENABLED."""
    bench = armed_with_mission()
    base = base_mode_flags(ModeId.HOLD, True)
    set_mode = C.MAVLink_set_mode_message(1, base, int(ModeId.AUTO))
    assert bench.handler.handle(bench.wire.up(set_mode), 0.0)
    assert bench.controller.modes.id is ModeId.AUTO
    assert bench.out == []  # SET_MODE has no acknowledgement
    assert bench.handler.intended_mode is ModeId.AUTO
    for wrong in (
        C.MAVLink_set_mode_message(2, base, 16),  # another vehicle
        C.MAVLink_set_mode_message(1, 0, 16),  # no CUSTOM_MODE_ENABLED
        C.MAVLink_set_mode_message(1, base, 9),  # FAILSAFE cannot be requested
    ):
        bench.handler.handle(bench.wire.up(wrong), 0.0)
        assert bench.controller.modes.id is ModeId.AUTO
    assert [text for _, text in bench.said][-2:] == [
        "SET_MODE refused: only custom modes are supported (param1 needs "
        "MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)",
        "SET_MODE refused: mode FAILSAFE cannot be requested",
    ]


@pytest.mark.parametrize(
    ("mode", "armed", "flags"),
    [
        (ModeId.STANDBY, False, C.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED),
        (ModeId.HOLD, True, 1 | C.MAV_MODE_FLAG_AUTO_ENABLED | C.MAV_MODE_FLAG_SAFETY_ARMED),
        (ModeId.AUTO, True, 1 | 4 | 8 | 128),  # + GUIDED: it flies mission items
        (ModeId.FAILSAFE, True, 1 | 128),
    ],
)
def test_base_mode_flags_follow_the_mode(mode: ModeId, armed: bool, flags: int) -> None:
    assert heartbeat_message(mode, armed).base_mode == flags
    assert {listing.mode for listing in MODE_LISTINGS} == set(ModeId)


# -- repeated commands ---------------------------------------------------------------------
def test_a_resent_mission_start_is_acknowledged_again_and_not_executed_again() -> None:
    bench = armed_with_mission()
    first = bench.command(C.MAV_CMD_MISSION_START, 0, 0)
    assert first[0].result == C.MAV_RESULT_ACCEPTED
    bench.controller.set_current_waypoint(5)  # the vehicle has moved on since
    segment = bench.controller.guidance_state.segment
    resent = bench.command(C.MAV_CMD_MISSION_START, 0, 0, confirmation=1)
    assert [m.get_type() for m in resent] == ["COMMAND_ACK"]
    assert resent[0].result == C.MAV_RESULT_ACCEPTED
    assert bench.controller.guidance_state.segment == segment  # not restarted
    assert bench.handler.counters.repeats == 1
    # a new command (confirmation 0) is executed: the GCS means it
    bench.command(C.MAV_CMD_MISSION_START, 0, 0)
    assert bench.controller.guidance_state.segment == 0


def test_a_resent_refusal_is_refused_again_without_a_second_reason() -> None:
    bench = Bench()
    assert bench.ack(C.MAV_CMD_COMPONENT_ARM_DISARM, 1) == C.MAV_RESULT_FAILED
    texts = len(bench.controller.statustext)
    replies = bench.command(C.MAV_CMD_COMPONENT_ARM_DISARM, 1, confirmation=1)
    assert replies[0].result == C.MAV_RESULT_FAILED
    assert len(bench.controller.statustext) == texts


def test_a_resent_request_message_brings_the_message_again() -> None:
    bench = Bench()
    first = bench.command(C.MAV_CMD_REQUEST_MESSAGE, AVAILABLE_MODES, 2)
    again = bench.command(C.MAV_CMD_REQUEST_MESSAGE, AVAILABLE_MODES, 2, confirmation=1)
    assert [m.get_type() for m in again] == ["COMMAND_ACK", "AVAILABLE_MODES"]
    assert again[1].mode_index == first[1].mode_index == 2


def test_a_resend_with_other_params_or_too_late_is_a_new_command() -> None:
    bench = armed_with_mission()
    bench.command(C.MAV_CMD_MISSION_START, 0, 0)
    bench.controller.set_current_waypoint(5)
    bench.command(C.MAV_CMD_MISSION_START, 3, 0, confirmation=1)  # other params
    assert bench.handler.counters.repeats == 0
    bench.controller.set_current_waypoint(7)
    bench.out.clear()
    late = bench.wire.up(_start(3, confirmation=2))
    bench.handler.handle(late, REPEAT_WINDOW_S + 0.1)
    assert bench.handler.counters.repeats == 0
    assert bench.controller.guidance_state.segment == 2  # restarted heading for item 3


def _start(first: int, confirmation: int) -> object:
    return C.MAVLink_command_long_message(1, 1, C.MAV_CMD_MISSION_START, confirmation, first,
                                          0, 0, 0, 0, 0, 0)  # fmt: skip


# -- MISSION_START's first and last items --------------------------------------------------
def test_mission_start_runs_from_the_first_to_the_last_item() -> None:
    bench = armed_with_mission(20)
    assert bench.ack(C.MAV_CMD_MISSION_START, 4, 6) == C.MAV_RESULT_ACCEPTED
    plan = bench.mission.plan
    assert plan is not None
    assert bench.controller.guidance_state.segment == plan.waypoint_of_seq(4) - 1
    # fly it on a perfect estimate along the path: it ends at item 6, in HOLD
    reached = _fly(bench)
    assert [plan.seq_of_waypoint(w) for w in reached] == [4, 5, 6]
    assert bench.controller.modes.id is ModeId.HOLD
    assert bench.controller.guidance_state.finished


def test_mission_start_zero_zero_is_the_whole_mission() -> None:
    bench = armed_with_mission(5)
    assert bench.ack(C.MAV_CMD_MISSION_START, 0, 0) == C.MAV_RESULT_ACCEPTED
    assert bench.controller.guidance_state.segment == 0
    plan = bench.mission.plan
    assert plan is not None
    assert [plan.seq_of_waypoint(w) for w in _fly(bench)] == [1, 2, 3, 4]


@pytest.mark.parametrize(("first", "last"), [(20, 0), (5, 3), (0, 25), (1.5, 0), (-1, 0)])
def test_mission_start_items_outside_the_mission_are_denied(first: float, last: float) -> None:
    bench = armed_with_mission(20)
    assert bench.ack(C.MAV_CMD_MISSION_START, first, last) == C.MAV_RESULT_DENIED
    assert bench.controller.modes.id is ModeId.HOLD


def _fly(bench: Bench, steps: int = 20_000) -> list[int]:
    """Tick the controller with the vehicle placed on each next waypoint in turn (ideal
    tracking) until it leaves AUTO; the path waypoints reached, in order."""
    from firmware_py.messages import PositionFix, SensorFrame

    ctrl = bench.controller
    assert ctrl.params.set("FENCE_ENABLE", 0).ok  # the jumps between waypoints are no swim
    path = ctrl.mission
    assert path is not None
    reached: list[int] = []
    t_us = 1_000_000
    for _ in range(steps):
        if ctrl.modes.id is not ModeId.AUTO:
            break
        target = min(ctrl.guidance_state.segment + 1, path.n_waypoints - 1)
        x, y = (float(v) for v in path.points[target])
        psi = float(path.course_rad[max(target - 1, 0)])
        t_us += 20_000
        ctrl.tick(SensorFrame(t_us, 0.0, psi, PositionFix(t_us, x, y)))
        reached += list(ctrl.reached)
        ctrl.reached.clear()
    return reached
