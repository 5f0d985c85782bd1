"""The soak (issue 14, item 14): dolphin-plant and dolphin-fw in lockstep with a ground
station connected, mission after mission, for three simulated hours — across the 32-bit
wrap of SERVO_OUTPUT_RAW.time_usec twice. Nothing may freeze (every mission completes), no
counter may wrap into nonsense, memory must stay flat.

Opt-in (``make soak``, marker ``soak``; about 20–30 min here). ``SOAK_SIM_S`` shortens it
and ``SOAK_CLOCK_START_S`` starts the plant's clock elsewhere (just before the wrap, say).
The figures are printed and written to ``SOAK_REPORT`` (default: bench/soak.json).
"""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path
from typing import Any

import pytest

from groundstation.client import VehicleClient
from groundstation.link import UdpTransport
from groundstation.mission import sine_mission
from sitl_plant.hil import UINT32_WRAP
from sitl_plant.scenario import Scenario
from sitl_runner.launcher import SitlConfig, SitlProcesses, free_udp_port

pytestmark = pytest.mark.soak

SIM_S = float(os.environ.get("SOAK_SIM_S", 3 * 3600))
CLOCK_START_S = float(os.environ.get("SOAK_CLOCK_START_S", 0.0))
REPORT = Path(os.environ.get("SOAK_REPORT", "bench/soak.json"))
MISSION_WALL_TIMEOUT_S = 120.0  # one ~80 s mission takes ~10 s of wall clock in lockstep
RSS_GROWTH_LIMIT_MB = 10.0


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return math.nan


@pytest.mark.timeout(4 * 3600)
def test_three_simulated_hours_of_missions_with_the_ground_station_connected(
    tmp_path: Path,
) -> None:
    gcs_port = free_udp_port()
    config = SitlConfig(
        run_dir=tmp_path,
        zenoh_port=0,  # a free one (SitlProcesses.start)
        gcs_urls=(f"udpout:127.0.0.1:{gcs_port}",),
        scenario=Scenario(seed=3, open_water=True),  # missions chain on, the pool would end
        fw_params={"FENCE_ENABLE": 0.0},
        duration_s=SIM_S,
        clock_start_s=CLOCK_START_S,
    )
    missions = 0
    rss: dict[str, list[float]] = {"dolphin-fw": [], "dolphin-plant": []}
    wall0 = time.monotonic()
    with UdpTransport(f"udpin:127.0.0.1:{gcs_port}") as link, SitlProcesses(config) as procs:
        client = VehicleClient(link)
        client.wait_heartbeat(60.0)
        home = client.home_position(timeout_s=5.0)
        while not procs.plant_finished():
            procs.check_alive_firmware()
            x0, y0, heading = client.wait_pose(home, timeout_s=30.0)
            items = sine_mission(x0, y0, heading, home)
            client.upload_mission(items)
            if not client.armed:
                client.arm()
            client.start_mission()
            deadline = time.monotonic() + MISSION_WALL_TIMEOUT_S
            done = False
            while not done and not procs.plant_finished():
                assert time.monotonic() < deadline, f"mission {missions + 1} froze"
                procs.check_alive_firmware()
                msg = client.wait_message("MISSION_ITEM_REACHED", 1.0)
                done = msg is not None and int(msg.seq) == len(items) - 1
            if not done:
                break  # the plant reached the end of the soak mid-mission
            missions += 1
            assert procs.firmware is not None and procs.plant is not None
            rss["dolphin-fw"].append(rss_mb(procs.firmware.pid))
            rss["dolphin-plant"].append(rss_mb(procs.plant.pid))
        codes = procs.stop()
    wall_s = time.monotonic() - wall0
    assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}
    plant: dict[str, Any] = json.loads(config.plant_stats.read_text())
    fw: dict[str, Any] = json.loads(config.fw_stats.read_text())
    c, frames = plant["counters"], fw["frames"]
    start_usec, end_usec = round(CLOCK_START_S * 1e6), round(plant["sim_s"] * 1e6)
    warm = max(1, len(rss["dolphin-fw"]) // 10)  # after 10 % of the missions
    figures = {
        "sim_s": plant["sim_s"] - CLOCK_START_S,
        "clock_start_s": CLOCK_START_S,
        "wall_s": wall_s,
        "missions_completed": missions,
        "steps": plant["steps"],
        "uint32_wraps_crossed": end_usec // UINT32_WRAP - start_usec // UINT32_WRAP,
        "plant_counters": c,
        "frames_dropped": plant["frames_dropped"] + fw["frames_dropped"],
        "fw_frames": frames,
        "fw_overruns": fw["control_loop"]["overruns"],
        "fw_failsafes": fw["failsafe_count"],
        "gcs_handler_errors": fw["gcs_handler_errors"],
        "zenoh": fw["zenoh"],
        "rss_mb": {
            name: {"first": v[0], "after_warmup": v[warm], "last": v[-1], "max": max(v)}
            for name, v in rss.items()
            if len(v) > warm
        },
    }
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(json.dumps(figures, indent=1, default=float))
    print(json.dumps(figures, indent=1, default=float))
    # nothing froze: missions went on to the end, every frame was answered and ticked
    assert missions >= SIM_S / 120
    assert c["answers"] == plant["steps"] and frames["ticks"] >= plant["steps"]
    assert plant["frames_dropped"] == 0 and fw["frames_dropped"] == 0
    assert c["answers_unexpected"] == 0 and frames["out_of_order"] == frames["resets"] == 0
    assert fw["failsafe_count"] == 0 and fw["gcs_handler_errors"] == 0
    for name, v in figures["rss_mb"].items():
        assert v["last"] - v["after_warmup"] <= RSS_GROWTH_LIMIT_MB, (name, v)
