"""QGroundControl's connect sequence (tests/qgc_replay.py) against the vehicle's protocols,
on simulated time, over a perfect and over a lossy link; then a mode change the QGC way."""

from __future__ import annotations

import heapq
import random
from typing import Any

import pytest

from firmware_py.app.telemetry import LoopFigures, Telemetry
from firmware_py.comms.codec import mavlink
from firmware_py.comms.gcs import GcsEndpoint
from firmware_py.comms.standard_modes import available_modes_monitor_message
from firmware_py.controller import Controller
from firmware_py.messages import PositionFix, SensorFrame
from firmware_py.modes import ModeId
from firmware_py.param_table import PARAMS
from tests.firmware.comms.wire import Wire, count, paper_mission
from tests.qgc_replay import QgcReplay, Sequence

C = mavlink
STEP_S = 0.02
LATENCY_S = 0.005


class Link:
    """The vehicle's protocols and telemetry, QGC's replay, and a seeded lossy link."""

    def __init__(self, loss: float = 0.0, seed: int = 0, monitor_period_s: float = 0.0) -> None:
        self.wire = Wire(gcs=(255, 190))
        # > 0: also stream AVAILABLE_MODES_MONITOR (seq 0) at this period, which the vehicle
        # does not (the spec streams it only after the set of modes has changed once)
        self.monitor_period_s = monitor_period_s
        self.next_monitor_s = 0.0
        self.rng = random.Random(seed)
        self.loss = loss
        self.ctrl = Controller()
        assert self.ctrl.params.set("EST_TYPE", 0).ok  # the fixes are the position
        self.endpoint = GcsEndpoint.create(self.ctrl, self._down, say=self.ctrl.say)
        self.telemetry = Telemetry(
            self.ctrl, self.endpoint, self._down, lambda: LoopFigures(0, 0.0, 0, 0, 0, True)
        )
        self.qgc = QgcReplay(self._up)
        self.t = 0.0
        self.queue: list[tuple[float, int, str, Any]] = []
        self.serial = 0
        self.dropped = {"up": 0, "down": 0}
        self.uplink: list[str] = []  # what QGC sent, in order (for the docs)

    def _post(self, direction: str, msg: Any) -> None:
        if self.rng.random() < self.loss:
            self.dropped[direction] += 1
            return
        self.serial += 1
        heapq.heappush(self.queue, (self.t + LATENCY_S, self.serial, direction, msg))

    def _up(self, msg: Any) -> None:
        self.uplink.append(msg.get_type())
        self._post("up", msg)

    def _down(self, msg: Any) -> None:
        self._post("down", msg)

    def run(self, sequence: Sequence, limit_s: float = 300.0) -> None:
        self.qgc.run(sequence, self.t)
        end = self.t + limit_s
        while not self.qgc.finished:
            assert self.t < end, f"the sequence did not finish: {self.qgc.seen.log[-3:]}"
            self.step()

    def step(self) -> None:
        self.t += STEP_S
        t_us = round(self.t * 1e6)
        self.ctrl.tick(SensorFrame(t_us, 0.0, 0.0, PositionFix(t_us, 1.0, 1.0)))
        self.endpoint.poll(self.t)
        self.telemetry.run(self.t, t_us // 1000)
        if self.monitor_period_s and self.t >= self.next_monitor_s:
            self.next_monitor_s = self.t + self.monitor_period_s
            self._down(available_modes_monitor_message())
        while self.queue and self.queue[0][0] <= self.t:
            _, _, direction, msg = heapq.heappop(self.queue)
            if direction == "up":
                self.endpoint.handle(self.wire.up(msg), self.t)
            else:
                self.qgc.feed(self.wire.down(msg), self.t)
        self.qgc.poll(self.t)

    def preload_mission(self, n: int) -> None:
        items = paper_mission(n)
        server = self.endpoint.mission
        server.handle(self.wire.up(count(n)), 0.0)
        for item in items:
            server.handle(self.wire.up(item), 0.0)
        assert server.plan is not None and server.plan.count == n


# Seeds: at 20 % loss QGC's own retries (5 per mission item, none for AVAILABLE_MODES) give
# out in some loss patterns, which shift with the number of parameters; the test then asks
# for QGC's own report of what it gave up on (seed 2 loses mission item 7 since the vehicle
# file's parameters).
@pytest.mark.parametrize(("loss", "seed"), [(0.0, 0), (0.1, 1), (0.2, 2), (0.2, 6)])
def test_qgc_connects_lists_the_modes_and_switches_them(loss: float, seed: int) -> None:
    link = Link(loss, seed)
    link.preload_mission(20)
    link.run(link.qgc.connect())
    seen = link.qgc.seen
    print(f"\nloss {loss:.0%} (dropped up/down {link.dropped}):")
    print("\n".join(seen.log))
    # the modes listed, named as QGC names them; the menu holds the selectable ones. QGC's
    # StandardModes does not retry a request whose message was lost (only an unanswered
    # command is resent): on a lossy link it may end with no list, and then shows the
    # generic plugin's "Custom:0x…" — a QGC limitation the vehicle cannot repair.
    listed = [(m.name, m.custom_mode) for m in seen.modes]
    all_modes = [
        ("Mission", 3),
        ("Position", 16),
        ("Altitude", 2),
        ("Standby", 0),
        ("Failsafe", 9),
        ("System identification", 25),
    ]
    if loss == 0.0:
        assert listed == all_modes
    else:
        failed = any("AVAILABLE_MODES" in line and "no " in line for line in seen.log)
        assert listed == all_modes or (listed == [] and failed), seen.log
    if listed == all_modes:
        assert seen.menu == ["Mission", "Position", "Altitude", "System identification"]
        assert seen.mode_name(int(link.qgc.heartbeat.custom_mode)) == "Standby"
    # every parameter, the mission as uploaded. QGC re-requests a lost parameter by index
    # five times; at 20 % loss each try fails with p = 1 − 0.8² ≈ 0.36, so over ~120
    # parameters one is given up on in about one connection in five (QGC then says so).
    assert seen.param_count == len(PARAMS)
    gave_up = any("gave up on" in line for line in seen.log)
    assert len(seen.params) == len(PARAMS) or (loss >= 0.2 and gave_up), seen.log
    assert len(seen.params) >= len(PARAMS) - 2
    # the mission as uploaded; at 20 % loss QGC's five tries of an item all fail with
    # p = 0.36⁵ ≈ 0.006, over 20 items in about one connection in eight: QGC says so
    lost_item = any("never came" in line for line in seen.log)
    if seen.mission_complete or loss < 0.2 or not lost_item:
        assert seen.mission_complete and [i.seq for i in seen.mission] == list(range(20))
    # PROTOCOL_VERSION answered (max 200): QGC then loads the pool's fence and the (empty)
    # rally list in its connect sequence — unless loss took the answer (QGC does not resend
    # a request whose message was lost: it assumes MAVLink 1 and skips both)
    caps = seen.capabilities or 0
    assert caps & C.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    assert caps & C.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    if seen.protocol_version_result == "ok":
        assert seen.max_proto_version == 200 and seen.skipped == []
        assert [i.command for i in seen.fence or []] == [
            C.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
        ] * 4
        assert seen.rally == []
    else:
        assert loss > 0 and seen.skipped == ["fence", "rally"], seen.log
    if loss == 0.0:
        assert seen.protocol_version_result == "ok"
    # a mode change the QGC way: arm, then pick "Mission" in the menu (SET_MODE)
    link.run(link.qgc.arm())
    assert link.ctrl.modes.id is ModeId.HOLD
    if listed == all_modes:
        # SET_MODE has no acknowledgement and QGC does not resend it: on a lossy link the
        # operator picks the mode again until the HEARTBEAT shows it
        for _ in range(5 if loss > 0.0 else 1):
            link.run(link.qgc.set_flight_mode("Mission"))
            if link.ctrl.modes.id is ModeId.AUTO:
                break
        assert link.ctrl.modes.id is ModeId.AUTO
        assert seen.log[-1].endswith("HEARTBEAT shows 'Mission'")
    else:
        assert link.ctrl.set_mode(ModeId.AUTO) == ""
    # and by standard mode (DO_SET_STANDARD_MODE), as a GCS using the protocol does
    results: list[int | None] = []

    def hold() -> Sequence:
        results.append((yield from link.qgc.command(
            C.MAV_CMD_DO_SET_STANDARD_MODE, C.MAV_STANDARD_MODE_POSITION_HOLD
        )))  # fmt: skip

    # On a lossy link every one of QGC's tries may be lost (it then shows an error); the
    # operator picks the mode again — which must be harmless — until it is acknowledged.
    for _ in range(5):
        link.run(hold())
        if results[-1] is not None:
            break
    assert results[-1] == C.MAV_RESULT_ACCEPTED
    assert results[0] == C.MAV_RESULT_ACCEPTED or loss > 0
    assert link.ctrl.modes.id is ModeId.HOLD
    assert link.endpoint.errors == 0
    if loss:
        assert link.dropped["up"] and link.dropped["down"]


@pytest.mark.parametrize(("loss", "seed"), [(0.0, 0), (0.2, 2)])
def test_a_streamed_modes_monitor_buys_qgc_one_more_try_not_a_retry(loss: float, seed: int) -> None:
    # Issue 28 item 7: what would make QGC ask for AVAILABLE_MODES again? Mainline QGC
    # re-requests the list when AVAILABLE_MODES_MONITOR's seq differs from the last seen,
    # which starts at −1: a vehicle streaming the monitor (seq 0) gets one more enumeration
    # after the connect, and no other — the seq never changes, since the set never does.
    # The vehicle does not stream it (docs/mavlink.md, "QGroundControl on a lossy link").
    link = Link(loss, seed, monitor_period_s=1 / 0.3)
    link.preload_mission(20)
    link.run(link.qgc.connect())
    assert link.qgc.seen.modes_requests == 0  # monitors during the connect are not passed on
    link.run(link.qgc.monitor_modes(30.0))  # nine monitors
    seen = link.qgc.seen
    assert seen.modes_requests == 1, seen.log
    if loss == 0.0:
        assert [m.name for m in seen.modes] == [
            "Mission",
            "Position",
            "Altitude",
            "Standby",
            "Failsafe",
            "System identification",
        ]
