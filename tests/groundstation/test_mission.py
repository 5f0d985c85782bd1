"""Mission items, the paper's sine mission (eq. 16, tests/firmware/test_path.py) and QGC WPL
files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from firmware_py.comms.geo import Home
from firmware_py.guidance.path import sine_path
from groundstation.mission import (
    FRAME_LOCAL_NED,
    Waypoint,
    WplError,
    mission_xy,
    read_wpl,
    sine_mission,
    write_wpl,
)

HOME = Home(47.397742, 8.545594, 488.0)


def test_sine_mission_items_lie_on_the_path() -> None:
    items = sine_mission(1.0, 1.0, 0.0, HOME, radius_m=0.3)
    assert len(items) == 31 and all(it.radius_m == 0.3 and it.is_global for it in items)
    back = mission_xy(items, HOME)
    assert np.allclose(back, sine_path(0.5, 3, 10.0, 31, 1.0, 1.0), atol=0.01)  # 1e-7° ≈ 1 cm


def test_waypoint_equality_is_as_on_the_wire() -> None:
    a = Waypoint(473977420, 85455940, radius_m=0.3)
    b = Waypoint(473977420, 85455940, radius_m=0.30000001192092896)  # float32(0.3)
    assert a == b and hash(a) == hash(b)  # yaw NaN == NaN, radius equal as float32
    assert a != Waypoint(473977421, 85455940, radius_m=0.3)


def test_waypoint_refuses_values_that_do_not_fit_int32() -> None:
    with pytest.raises(ValueError):
        Waypoint(2**31, 0)


def test_wpl_round_trip(tmp_path: Path) -> None:
    items = [
        *sine_mission(1.0, 1.0, 0.4, HOME, radius_m=0.3),
        Waypoint(-353632621, 1491652374, alt_m=12.5, hold_s=2.0, yaw_deg=90.0, frame=5),
        Waypoint(123456, -78901, frame=FRAME_LOCAL_NED, autocontinue=0),  # metres × 1e4
    ]
    path = tmp_path / "m.waypoints"
    write_wpl(path, items)
    lines = path.read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    assert lines[1].split("\t")[:4] == ["0", "1", "6", "16"]  # item 0 current
    assert lines[2].split("\t")[1] == "0"
    assert all(len(line.split("\t")) == 12 for line in lines[1:])
    assert "\t0.3\t" in lines[1]  # shortest float32 text
    assert read_wpl(path) == items


def test_reads_a_mavproxy_style_file(tmp_path: Path) -> None:
    # as MAVProxy's `wp save` writes: home line first, frame 0 and 3, degrees
    text = (
        "QGC WPL 110\n"
        "0\t1\t0\t16\t0\t0\t0\t0\t-35.363262\t149.165237\t584.090027\t1\n"
        "1\t0\t3\t16\t0.000000\t0.000000\t0.000000\t0.000000\t-35.361354\t149.163224\t100\t1\n"
    )
    path = tmp_path / "mp.txt"
    path.write_text(text)
    home, wp = read_wpl(path)
    assert (home.frame, home.lat_e7, home.lon_e7) == (0, -353632620, 1491652370)
    assert (wp.frame, wp.lat_e7, wp.alt_m) == (3, -353613540, 100.0)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("hello\n", "not a QGC WPL"),
        ("QGC WPL 100\n", "version"),
        ("QGC WPL 110\n0\t1\t0\t16\n", "12 fields"),
        ("QGC WPL 110\n1\t0\t3\t16\t0\t0\t0\t0\t1\t2\t3\t1\n", "seq 1, expected 0"),
        ("QGC WPL 110\n0\t0\t3\t16\t0\t0\t0\t0\tx\t2\t3\t1\n", "could not convert"),
        ("QGC WPL 110\n0\t0\t3\t16\t0\t0\t0\t0\t1e300\t2\t3\t1\n", "int32"),
    ],
)
def test_wpl_errors_name_the_line(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(WplError, match=match):
        read_wpl(path)
