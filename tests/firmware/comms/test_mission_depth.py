"""3-D missions (issue 25): depth as ArduSub takes it — a negative altitude in
GLOBAL_RELATIVE_ALT_INT — and a depth below the depth fence refused at upload with the
reason (MISSION_ACK error and STATUSTEXT), the old mission kept."""

from __future__ import annotations

from typing import Any

import pytest

from firmware_py.comms.codec import mavlink
from firmware_py.comms.geo import ned_to_global, to_e7
from firmware_py.comms.mission import MissionPlan, build_plan
from firmware_py.depth import DepthFence
from tests.firmware.comms.test_mission_server import Bench
from tests.firmware.comms.wire import HOME, item_int, paper_mission, stored

REL = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


def dive(depths: list[float], frame: int = REL) -> list[Any]:
    """Waypoints 1 m apart northwards, at ``depths`` [m] (as negative altitudes)."""
    items = []
    for seq, depth in enumerate(depths):
        lat, lon = ned_to_global(HOME, 1.0 + seq, 1.0)
        items.append(item_int(seq, to_e7(lat), to_e7(lon), frame=frame, z=-depth))
    return items


def test_negative_relative_altitudes_are_depths() -> None:
    plan = build_plan(stored(dive([0.1, 0.35, 0.1])), HOME, DepthFence())
    assert isinstance(plan, MissionPlan)
    assert plan.path.depth_m.tolist() == pytest.approx([0.1, 0.35, 0.1])
    assert plan.path.has_depth


def test_the_surface_and_the_absolute_frames_are_no_depth() -> None:
    for items in (
        paper_mission(5),
        dive([0.0, -2.0, 0.0]),
        dive([0.2, 0.3], mavlink.MAV_FRAME_GLOBAL_INT),
    ):
        plan = build_plan(stored(items), HOME, DepthFence())
        assert isinstance(plan, MissionPlan) and not plan.path.has_depth


@pytest.mark.parametrize(("depth", "why"), [(0.45, "FENCE_DPT_MAX"), (0.03, "break the surface")])
def test_a_depth_the_fence_refuses_is_refused_at_upload_with_the_reason(
    depth: float, why: str
) -> None:
    bench = Bench(depth_fence=DepthFence)
    assert bench.upload(paper_mission(5)).type == mavlink.MAV_MISSION_ACCEPTED
    ack = bench.upload(dive([0.1, depth, 0.1]))
    assert ack.type == mavlink.MAV_MISSION_INVALID_PARAM7
    said = " ".join(text for _, text in bench.said)
    assert "item 1" in said and why in said and "old mission kept" in said
    assert bench.server.plan is not None and not bench.server.plan.path.has_depth


def test_the_fence_is_the_vehicles_parameter() -> None:
    bench = Bench(depth_fence=lambda: DepthFence(0.05, 0.5))
    assert bench.upload(dive([0.1, 0.45, 0.1])).type == mavlink.MAV_MISSION_ACCEPTED
