"""Mission items, their validation and persistence (no protocol)."""

import math
import os
from pathlib import Path

import numpy as np
import pytest

from firmware_py import persist
from firmware_py.comms.codec import mavlink
from firmware_py.comms.geo import global_to_ned
from firmware_py.comms.mission import (
    ItemError,
    MissionFileError,
    MissionPlan,
    build_plan,
    check_item,
    item_from_message,
    load_mission,
    mission_from_json,
    mission_to_json,
    save_mission,
)
from tests.firmware.comms.wire import HOME, item_float, item_int, paper_mission, same_items, stored


def plan_of(messages: list) -> MissionPlan:
    plan = build_plan(stored(messages), HOME)
    assert isinstance(plan, MissionPlan), plan
    return plan


def test_the_papers_mission_becomes_its_path_in_ned() -> None:
    plan = plan_of(paper_mission(20))
    assert plan.path.n_waypoints == 20
    assert plan.path.points[0] == pytest.approx([1.0, 1.0], abs=0.01)
    assert plan.path.points[-1] == pytest.approx([11.0, 1.0], abs=0.01)
    assert plan.path.acceptance_m == pytest.approx([0.3] * 20)
    assert plan.waypoint_seq == tuple(range(20))


@pytest.mark.parametrize(
    ("frame", "scale"),
    [
        (mavlink.MAV_FRAME_GLOBAL_INT, 1e7),
        (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 1e7),
        (mavlink.MAV_FRAME_GLOBAL, 1e7),  # MAVProxy: legacy frames with ×1e7 in _INT
        (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, 1e7),
        (mavlink.MAV_FRAME_LOCAL_NED, 1e4),  # metres × 1e4
    ],
)
def test_every_accepted_frame_lands_in_the_same_place(frame: int, scale: float) -> None:
    if scale == 1e4:
        coords = [(0.0, 0.0), (3.0, 1.5)]
    else:
        coords = [(HOME.lat_deg, HOME.lon_deg), (HOME.lat_deg + 3 / 111_200, HOME.lon_deg)]
    messages = [
        item_int(i, round(a * scale), round(b * scale), frame=frame)
        for i, (a, b) in enumerate(coords)
    ]
    plan = plan_of(messages)
    assert plan.path.points[0] == pytest.approx([0.0, 0.0], abs=0.01)
    assert plan.path.points[1][0] == pytest.approx(3.0, abs=0.02)


def test_float_mission_item_in_degrees_is_stored_as_int() -> None:
    item = item_from_message(item_float(0, 47.3977420, 8.5455940))
    assert not isinstance(item, ItemError)
    # float32 degrees: the step at 47° is 3.8e-6°
    assert item.x == pytest.approx(473977420, abs=40)
    assert item.y == pytest.approx(85455940, abs=10)


@pytest.mark.parametrize(
    ("x", "y", "code"),
    [
        (math.nan, 8.5, mavlink.MAV_MISSION_INVALID_PARAM5_X),
        (math.inf, 8.5, mavlink.MAV_MISSION_INVALID_PARAM5_X),
        (47.0, -math.inf, mavlink.MAV_MISSION_INVALID_PARAM6_Y),
        (91.0, 8.5, mavlink.MAV_MISSION_INVALID_PARAM5_X),
        (47.0, 181.0, mavlink.MAV_MISSION_INVALID_PARAM6_Y),
    ],
)
def test_bad_float_coordinates_are_refused_with_the_param_code(
    x: float, y: float, code: int
) -> None:
    error = item_from_message(item_float(0, x, y))
    assert isinstance(error, ItemError) and error.result == code


@pytest.mark.parametrize(
    ("kwargs", "code"),
    [
        ({"command": mavlink.MAV_CMD_NAV_LOITER_TIME}, mavlink.MAV_MISSION_UNSUPPORTED),
        ({"command": mavlink.MAV_CMD_DO_CHANGE_SPEED}, mavlink.MAV_MISSION_UNSUPPORTED),
        ({"frame": mavlink.MAV_FRAME_BODY_NED}, mavlink.MAV_MISSION_UNSUPPORTED_FRAME),
        ({"radius": -1.0}, mavlink.MAV_MISSION_INVALID_PARAM2),
        ({"radius": math.inf}, mavlink.MAV_MISSION_INVALID_PARAM2),
        ({"z": math.inf}, mavlink.MAV_MISSION_INVALID_PARAM7),
        ({"x": 2**31 - 1}, mavlink.MAV_MISSION_INVALID_PARAM5_X),  # INT32_MAX = "current"
        ({"y": -1_800_000_001}, mavlink.MAV_MISSION_INVALID_PARAM6_Y),
    ],
)
def test_item_checks_name_the_offending_field(kwargs: dict, code: int) -> None:
    fields = {"x": 473977420, "y": 85455940} | kwargs
    x, y = fields.pop("x"), fields.pop("y")
    (item,) = stored([item_int(3, x, y, **fields)])
    error = check_item(item)
    assert isinstance(error, ItemError) and error.result == code
    assert "item 3" in error.reason


def test_nan_radius_and_altitude_mean_default() -> None:
    (item,) = stored([item_int(0, 473977420, 85455940, radius=math.nan, z=math.nan)])
    assert check_item(item) is None


def test_waypoints_beyond_the_flat_earth_range_are_refused() -> None:
    far = item_int(1, round((HOME.lat_deg + 0.05) * 1e7), round(HOME.lon_deg * 1e7))  # 5.6 km
    result = build_plan(stored([paper_mission(2)[0], far]), HOME)
    assert isinstance(result, ItemError)
    assert result.result == mavlink.MAV_MISSION_INVALID_PARAM5_X


def test_a_home_item_equal_to_the_first_waypoint_is_merged() -> None:
    # Given a QGC WPL file as MAVProxy loads it: item 0 is home, item 1 the same place
    first, *rest = paper_mission(5)
    home_item = item_int(0, first.x, first.y, frame=mavlink.MAV_FRAME_GLOBAL)
    messages = [home_item] + [item_int(i + 1, m.x, m.y) for i, m in enumerate([first, *rest])]
    plan = plan_of(messages)
    assert plan.count == 6 and plan.path.n_waypoints == 5
    assert plan.waypoint_seq == (1, 2, 3, 4, 5)
    assert plan.waypoint_of_seq(0) == 0 and plan.waypoint_of_seq(1) == 0
    assert plan.waypoint_of_seq(5) == 4 and plan.waypoint_of_seq(6) is None
    assert plan.seq_of_waypoint(99) == 5


@pytest.mark.parametrize("n", [1, 2])
def test_fewer_than_two_distinct_waypoints_is_not_a_mission(n: int) -> None:
    one = paper_mission(2)[0]
    result = build_plan(stored([item_int(i, one.x, one.y) for i in range(n)]), HOME)
    assert isinstance(result, ItemError) and result.result == mavlink.MAV_MISSION_INVALID


def test_the_path_follows_the_coordinates_not_the_frame_numbers() -> None:
    plan = plan_of(paper_mission(7))
    for item, point in zip(plan.items, plan.path.points, strict=True):
        north, east = global_to_ned(HOME, item.x * 1e-7, item.y * 1e-7)
        assert np.allclose(point, [north, east])


def test_json_round_trip_keeps_every_field_including_nan() -> None:
    items = stored(paper_mission(4))
    assert math.isnan(items[0].param4)
    back = mission_from_json(mission_to_json(items))
    assert mission_to_json(back) == mission_to_json(items)
    assert [i.x for i in back] == [i.x for i in items]


@pytest.mark.parametrize(
    "data",
    [
        b"",
        b'{"format": "robodolphin-mission", "version": 1, "items": [{"seq": 0',  # torn
        b'{"format": "something-else", "items": []}',
        b'{"format": "robodolphin-mission", "items": [{"seq": 1.5}]}',
        b'{"format": "robodolphin-mission", "items": ["x"]}',
        b"\xff\xfe",
    ],
)
def test_damaged_files_raise_mission_file_error(data: bytes) -> None:
    with pytest.raises(MissionFileError):
        mission_from_json(data)


def test_a_crash_during_save_leaves_the_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Given a saved mission
    path = tmp_path / "mission.json"
    old = stored(paper_mission(4))
    save_mission(path, old)

    # When the next save dies between writing the temporary file and renaming it
    def die(*args: object) -> None:
        raise OSError("power cut")

    monkeypatch.setattr(persist.os, "replace", die)
    with pytest.raises(OSError):
        save_mission(path, stored(paper_mission(9)))
    monkeypatch.undo()

    # Then the file still holds the old mission, and a stray torn temp file is ignored
    (tmp_path / f".mission.json.tmp-{os.getpid() + 1}").write_bytes(b'{"format": "robo')
    assert same_items(load_mission(path), old)
