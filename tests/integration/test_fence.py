"""The pool fence with the plant (issue 7): a mission that aims the robot at a wall is stopped
short of it — the robot turns away and circles, and never touches the wall — while the
paper's mission, which passes 0.2 m from a side wall, never trips it. In-process: the
firmware's Vehicle and the plant stepped by one loop, the mission uploaded over MAVLink."""

from __future__ import annotations

import math

import pytest

from firmware_py.comms.geo import ned_to_e7
from firmware_py.modes import ModeId
from groundstation.client import VehicleClient
from groundstation.mission import Waypoint
from sitl_plant.scenario import Scenario
from sitl_runner.inprocess import InMemoryTransport, InProcessSim
from sitl_runner.run import RunSpec, fly_mission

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
