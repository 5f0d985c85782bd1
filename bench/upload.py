"""Mission upload: 10, 100 and 1000 waypoints over UDP loopback against the real dolphin-fw.

dolphin-fw and dolphin-plant run as processes (the plant held at t = 0, as a launcher leaves
it before a mission starts); the ground station is ``VehicleClient`` over ``UdpTransport``,
uploading with the standard mission protocol (one MISSION_REQUEST_INT per item). Each upload
is checked: the vehicle must answer MISSION_ACK ACCEPTED and report the new count in
MISSION_CURRENT, and the 1000-item mission is downloaded again and compared item by item.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from bench.common import Figures, loopback_config
from groundstation.client import VehicleClient
from groundstation.link import UdpTransport
from groundstation.mission import Waypoint, sine_mission
from sitl_runner.launcher import SitlProcesses

SIZES = (10, 100, 1000)
ITEM_SPACING_M = 0.05  # along the path; the firmware merges points closer than its minimum


def waypoints(n: int, client: VehicleClient) -> list[Waypoint]:
    home = client.home_position(timeout_s=5.0)
    x0, y0, heading = client.wait_pose(home, timeout_s=10.0)
    return sine_mission(x0, y0, heading, home, 0.5, 3.0, n * ITEM_SPACING_M, n)


def measure(repeat: int) -> Figures:
    figures = Figures()
    with tempfile.TemporaryDirectory() as tmp:
        config, gcs_in = loopback_config(
            Path(tmp),
            start_paused=True,
        )
        with UdpTransport(gcs_in) as link, SitlProcesses(config):
            client = VehicleClient(link)
            client.wait_heartbeat(30.0)
            missions = {n: waypoints(n, client) for n in SIZES}
            for n, items in missions.items():
                times = []
                for _ in range(repeat):
                    t0 = time.perf_counter()
                    client.upload_mission(items)
                    times.append(time.perf_counter() - t0)
                figures.add(f"upload{n}_s", times)
                figures.add(f"upload{n}_items_per_s", [n / t for t in times])
            t0 = time.perf_counter()
            back = client.download_mission()
            figures.add("download1000_s", [time.perf_counter() - t0])
            sent = missions[SIZES[-1]]
            if [(w.lat_e7, w.lon_e7) for w in back] != [(w.lat_e7, w.lon_e7) for w in sent]:
                raise AssertionError("the downloaded mission differs from the uploaded one")
    return figures
