"""The pool fence with the plant (issue 7): a mission that aims the robot at a wall is stopped
short of it — the robot turns away and circles, and never touches the wall — while the
paper's mission never trips it, and one that passes 0.16 m from a side wall (issue 28) is
steered clear of it and goes on. A run the fence stops says so. In-process: the
firmware's Vehicle and the plant stepped by one loop, the mission uploaded over MAVLink."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from firmware_py.comms.geo import Home, ned_to_e7
from firmware_py.config import new_param_store
from firmware_py.modes import ModeId
from groundstation.client import VehicleClient
from groundstation.mission import Waypoint, waypoints_from_ned, write_wpl
from sitl_plant.scenario import Scenario
from sitl_runner.cli import print_result
from sitl_runner.inprocess import InMemoryTransport, InProcessSim
from sitl_runner.run import RunSpec, fly_mission, run_inprocess

AFTER_BREACH_S = 30.0  # circling, watched for contacts


def aim_at(
    start: tuple[float, float, float], waypoints: list[tuple[float, float]]
) -> tuple[InProcessSim, list[str], float]:
    """Start at (north, east, heading°) on the EKF and follow ``waypoints`` (the last beyond
    a wall) until AFTER_BREACH_S after the fence stopped it; its texts and that time."""
    x, y, psi = start
    spec = RunSpec(feedback="ekf")
    sim = InProcessSim(Scenario(x_m=x, y_m=y, psi_deg=psi), spec.firmware_params())
    sim.exchange()
    client = VehicleClient(InMemoryTransport(sim))
    client.wait_heartbeat(10.0)
    home = client.home_position()
    client.upload_mission([Waypoint(*ned_to_e7(home, *p)) for p in waypoints])
    client.arm()
    client.start_mission()
    ctrl = sim.vehicle.controller
    texts: list[str] = []
    breach_s = math.inf
    while sim.sim_s < min(breach_s + AFTER_BREACH_S, 120.0):
        sim.advance()
        while ctrl.statustext:
            text = ctrl.statustext.popleft()[1]
            texts.append(text)
            if text.startswith("failsafe: fence") and breach_s == math.inf:
                breach_s = sim.sim_s
    return sim, texts, breach_s


@pytest.mark.parametrize(
    ("start", "waypoints"),
    [
        ((8.0, 1.0, 0.0), [(9.0, 1.0), (30.0, 1.0)]),  # head-on at the north end wall
        ((1.0, 1.0, 0.0), [(3.0, 1.0), (3.0, 12.0)]),  # turns, then head-on at the east wall
        ((1.0, 1.0, 0.0), [(3.0, 1.0), (3.0, -10.0)]),  # and at the west wall
        ((3.0, 0.8, 30.0), [(3.9, 1.3), (13.0, 6.6)]),  # 30° at the east wall
    ],
    ids=["north", "east", "west", "30deg"],
)
def test_a_robot_aimed_at_a_wall_stops_short_of_it(
    start: tuple[float, float, float], waypoints: list[tuple[float, float]]
) -> None:
    sim, texts, breach_s = aim_at(start, waypoints)
    assert breach_s < math.inf, texts
    assert sum(t.startswith("failsafe: fence") for t in texts) == 1  # once, then it circles
    assert sim.vehicle.controller.modes.id == ModeId.HOLD
    assert sim.plant.state.wall_contacts == 0
    # the body's mid-length point (the hull reaches 0.15 m beside it, more when bent)
    closest = min(min(x, 15.0 - x, y, 2.0 - y) for _, x, y, _ in sim.truth)
    print(f"\nfence: breach at {breach_s:.1f} s; mid-point within {closest:.2f} m of a wall")


def test_the_papers_mission_never_trips_the_fence() -> None:
    sim = InProcessSim(Scenario(), RunSpec().firmware_params())
    sim.exchange()
    fly_mission(RunSpec(), VehicleClient(InMemoryTransport(sim)))
    ctrl = sim.vehicle.controller
    while ctrl.mission_completed_usec is None and sim.sim_s < 150.0:
        sim.advance()
    assert ctrl.mission_completed_usec is not None
    assert ctrl.failsafe_count == 0


def test_a_mission_passing_close_to_a_wall_is_steered_clear_not_stopped() -> None:
    # Seed 13's mission, laid out from the vehicle's first estimate (heading 2° off), passes
    # 0.16 m from the west wall near x = 9.9 m; the head overshoots that trough toward the
    # wall. The path stays inside the fence, so the fence steers clear and the mission goes
    # on (before issue 28 it stopped it in HOLD: "west edge 0.11 m ahead", 0.85 m RMSE).
    result = run_inprocess(RunSpec(seed=13))
    assert result.completed, result.why_not_completed()
    assert result.fence_clearances >= 1 and result.failsafes == ()
    assert result.wall_contacts == 0 and result.final_mode == "HOLD"  # HOLD: mission done
    assert result.rmse_m < 0.1


def test_a_run_the_fence_stops_says_why(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    home = Home.from_params(new_param_store().values())  # the firmware's default home
    mission = tmp_path / "out.waypoints"
    write_wpl(mission, waypoints_from_ned(home, [(3.0, 1.0), (3.0, 12.0)]))  # through the wall
    result = run_inprocess(RunSpec(mission_file=mission, timeout_s=60.0))
    assert not result.completed and result.final_mode == "HOLD"
    (fence,) = result.failsafes
    assert fence.kind == "FENCE" and fence.reason.startswith("fence: east edge")
    assert 5.0 < fence.time_s < 60.0
    print_result(result)
    printed = capsys.readouterr().out
    assert "NOT completed within 60 s" in printed
    assert f"why: mode HOLD; failsafes: FENCE at {fence.time_s:.1f} s (fence: east" in printed
    summary = json.loads(result.to_json())
    assert summary["final_mode"] == "HOLD"
    assert summary["failsafes"] == [
        {"time_s": fence.time_s, "kind": "FENCE", "reason": fence.reason}
    ]
