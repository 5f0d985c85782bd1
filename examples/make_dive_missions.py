"""Writes the 3-D example missions (issue 25): the paper's sine path in plan (eq. 16: 0.5 m
amplitude, 3 periods over 10 m, 31 waypoints) from where `dolphin-sitl run` starts the
vehicle (its antenna at (1, 1) m NED, heading north, about the default home), with depth:

* ``dive.waypoints``: 0.10 m at the start, 0.35 m half-way, 0.10 m at the end (linear in
  the along-path distance), the issue's 3-D mission;
* ``dive_level.waypoints``: the same path at one depth, 0.20 m (the depth-hold target and
  the 3-D mission's horizontal reference).

Depth is a negative altitude (MAV_FRAME_GLOBAL_RELATIVE_ALT), as ArduSub's missions give it.

    .venv/bin/python examples/make_dive_missions.py   # rewrites both files beside it
"""

from __future__ import annotations

from pathlib import Path

from firmware_py.comms.geo import Home
from firmware_py.guidance.path import DEFAULT_POINTS, sine_path
from groundstation.mission import Waypoint, waypoints_from_ned, write_wpl
from sitl_plant.hil import Home as PlantHome

START_M = (1.0, 1.0)  # the antenna's start (sitl_plant.scenario.Scenario's default)
HERE = Path(__file__).parent


def missions() -> dict[str, list[Waypoint]]:
    plant = PlantHome()
    home = Home(plant.lat_deg, plant.lon_deg, plant.alt_m)
    points = sine_path(0.5, 3.0, 10.0, DEFAULT_POINTS, *START_M, 0.0)
    n = len(points)
    dive = [0.10 + 0.25 * (1.0 - abs(2.0 * i / (n - 1) - 1.0)) for i in range(n)]
    items = waypoints_from_ned(home, points)
    return {
        "dive.waypoints": [
            Waypoint(w.lat_e7, w.lon_e7, alt_m=-round(d, 4))
            for w, d in zip(items, dive, strict=True)
        ],
        "dive_level.waypoints": [Waypoint(w.lat_e7, w.lon_e7, alt_m=-0.20) for w in items],
    }


if __name__ == "__main__":
    for name, items in missions().items():
        write_wpl(HERE / name, items)
        print(f"wrote {HERE / name} ({len(items)} items)")
