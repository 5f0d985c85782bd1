import pytest

from firmware_py.modes import TRANSITIONS, ModeId, ModeMachine, VehicleStatus

READY = VehicleStatus(nav_valid=True, mission_valid=True, failsafe="")


class Ctx:
    def __init__(self) -> None:
        self.entered: list[ModeId] = []

    def on_mode_enter(self, mode: ModeId) -> None:
        self.entered.append(mode)


def machine_in(mode: ModeId) -> ModeMachine:
    m = ModeMachine(Ctx())
    if mode != ModeId.STANDBY:
        assert m.request(ModeId.HOLD, READY) == ""
    if mode in (ModeId.AUTO, ModeId.SYSID, ModeId.DEPTH_HOLD):
        assert m.request(mode, READY) == ""
    if mode == ModeId.FAILSAFE:
        assert m.failsafe()
    assert m.id == mode
    return m


def test_normal_sequence_arm_auto_hold_disarm() -> None:
    ctx = Ctx()
    m = ModeMachine(ctx)
    assert not m.armed
    assert m.request(ModeId.HOLD, READY) == ""
    assert m.armed
    assert m.request(ModeId.AUTO, READY) == ""
    assert m.request(ModeId.HOLD, READY) == ""
    assert m.request(ModeId.STANDBY, READY) == ""
    assert ctx.entered == [ModeId.HOLD, ModeId.AUTO, ModeId.HOLD, ModeId.STANDBY]


@pytest.mark.parametrize(
    ("start", "target", "status", "reason"),
    [
        (ModeId.STANDBY, ModeId.AUTO, READY, "arm first"),
        (ModeId.STANDBY, ModeId.FAILSAFE, READY, "not allowed"),
        (ModeId.STANDBY, ModeId.HOLD, VehicleStatus(False, True, ""), "estimate"),
        (ModeId.STANDBY, ModeId.HOLD, VehicleStatus(True, True, "sensor lost"), "failsafe"),
        (ModeId.HOLD, ModeId.AUTO, VehicleStatus(True, False, ""), "no mission"),
        (ModeId.HOLD, ModeId.AUTO, VehicleStatus(False, True, ""), "estimate"),
        (ModeId.HOLD, ModeId.FAILSAFE, READY, "not allowed"),
        (ModeId.AUTO, ModeId.FAILSAFE, READY, "not allowed"),
        (ModeId.FAILSAFE, ModeId.AUTO, READY, "recover to HOLD"),
        (ModeId.FAILSAFE, ModeId.HOLD, VehicleStatus(True, True, "gcs lost"), "failsafe"),
        (ModeId.STANDBY, ModeId.SYSID, READY, "arm first"),
        (ModeId.FAILSAFE, ModeId.SYSID, READY, "recover to HOLD"),
        (ModeId.AUTO, ModeId.SYSID, READY, "HOLD first"),
        (ModeId.SYSID, ModeId.AUTO, READY, "HOLD first"),
        (ModeId.HOLD, ModeId.SYSID, VehicleStatus(False, False, ""), "estimate"),
        (ModeId.HOLD, ModeId.SYSID, VehicleStatus(True, False, "fence"), "failsafe"),
    ],
)
def test_refused_transitions_leave_the_mode_and_say_why(
    start: ModeId, target: ModeId, status: VehicleStatus, reason: str
) -> None:
    m = machine_in(start)
    refusals = m.refusals
    result = m.request(target, status)
    assert reason in result
    assert m.id == start
    assert m.refusals == refusals + 1


def test_every_transition_not_in_the_table_is_refused() -> None:
    for start in ModeId:
        for target in ModeId:
            if start == target or (start, target) in TRANSITIONS:
                continue
            m = machine_in(start)
            assert m.request(target, READY) != ""
            assert m.id == start


def test_failsafe_only_from_armed_modes_and_recovery() -> None:
    m = machine_in(ModeId.STANDBY)
    assert not m.failsafe() and m.id == ModeId.STANDBY
    m = machine_in(ModeId.AUTO)
    assert m.failsafe() and m.id == ModeId.FAILSAFE
    assert not m.failsafe()  # already there
    assert m.request(ModeId.HOLD, READY) == ""  # cause cleared: operator recovers


def test_disarm_is_always_allowed() -> None:
    for start in (ModeId.HOLD, ModeId.AUTO, ModeId.FAILSAFE):
        m = machine_in(start)
        assert m.request(ModeId.STANDBY, VehicleStatus(False, False, "x")) == ""
        assert not m.armed


def test_sysid_needs_no_mission_and_stops_like_auto() -> None:
    m = machine_in(ModeId.HOLD)
    assert m.request(ModeId.SYSID, VehicleStatus(True, False, "")) == ""  # no mission needed
    assert m.armed
    assert m.hold() and m.id == ModeId.HOLD  # a fence or lost GCS stops it (AUTO's rule)
    m = machine_in(ModeId.SYSID)
    assert m.failsafe() and m.id == ModeId.FAILSAFE
    m = machine_in(ModeId.SYSID)
    assert m.request(ModeId.STANDBY, READY) == "" and not m.armed
