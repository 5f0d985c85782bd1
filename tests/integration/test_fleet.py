"""A fleet: three vehicles (dolphin-plant + dolphin-fw each, lockstep) through one Zenoh
router (``python -m mavzenoh.router``), with Zenoh access control on every process, flown
to the end of their missions by one ground station that addresses them by system id.

Ports are free ones picked here (the instance scheme's fixed 14550+10N / 7450+10N are for
users); the missions are short and the plant's speed is not assumed: the plants may run
600 simulated seconds, and completion is what is asserted.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from firmware_py.comms.geo import ned_to_global, to_e7
from groundstation.client import VehicleClient, Waypoint
from groundstation.link import UdpTransport, mavlink
from mavzenoh.config import ZenohEndpoints, key_space_acl, session_config, tcp_endpoint
from mavzenoh.keys import VehicleKeys
from sitl_plant.scenario import Scenario
from sitl_runner.launcher import SitlConfig, SitlProcesses, free_tcp_port, free_udp_port
from tests.support import wait_for

FLEET = 3
SIM_LIMIT_S = 600.0  # generous: completion, not speed, is the test
WALL_LIMIT_S = 400.0  # bounds the wait should a vehicle hang


@pytest.fixture
def router(tmp_path: Path) -> Iterator[str]:
    endpoint = tcp_endpoint(free_tcp_port())
    log = tmp_path / "router.log"
    with open(log, "wb") as handle:
        proc = subprocess.Popen(
            [sys.executable, "-m", "mavzenoh.router", "--listen", endpoint],
            stdout=handle, stderr=subprocess.STDOUT,
        )  # fmt: skip
        try:
            wait_for(lambda: "listening" in log.read_text(errors="replace") or proc.poll(),
                     30.0, "the Zenoh router")  # fmt: skip
            assert proc.poll() is None, log.read_text()
            yield endpoint
        finally:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(10.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def short_mission(client: VehicleClient) -> list[Waypoint]:
    """Three waypoints ahead of where the vehicle is (north along the pool)."""
    home = client.home_position(timeout_s=5.0)
    x, y, _ = client.wait_pose(home, timeout_s=30.0)
    points = [(x, y), (x + 1.0, y), (x + 2.0, y + 0.2)]
    items = []
    for north, east in points:
        lat, lon = ned_to_global(home, north, east)
        items.append(Waypoint(to_e7(lat), to_e7(lon), radius_m=0.3))
    return items


class Probe:
    """A Zenoh session on the router counting the samples of one key."""

    def __init__(self, router: str, key: str, acl_of: int | None) -> None:
        import zenoh

        extra = key_space_acl([VehicleKeys(acl_of).space]) if acl_of is not None else {}
        endpoints = ZenohEndpoints(mode="client", connect=(router,), extra=extra)
        self.session: Any = zenoh.open(session_config(endpoints))
        self.samples = 0
        self.sub = self.session.declare_subscriber(key, self._on_sample)

    def _on_sample(self, sample: Any) -> None:
        self.samples += 1

    def close(self) -> None:
        self.sub.undeclare()
        self.session.close()


def test_three_vehicles_through_one_router_flown_by_one_ground_station(
    router: str, tmp_path: Path
) -> None:
    links: list[UdpTransport] = []
    fleet: list[SitlProcesses] = []
    try:
        for n in range(FLEET):
            port = free_udp_port()
            links.append(UdpTransport(f"udpin:127.0.0.1:{port}"))  # bound before fw sends
            config = SitlConfig(
                run_dir=tmp_path / f"vehicle-{n}",
                sysid=1 + n,
                gcs_urls=(f"udpout:127.0.0.1:{port}",),
                zenoh_router=router,
                zenoh_acl=True,
                scenario=Scenario(ideal_sensors=True),
                fw_params={"EST_TYPE": 0, "WP_SWITCH": 1},
                duration_s=SIM_LIMIT_S,
            )
            fleet.append(SitlProcesses(config))
            fleet[-1].start()
        clients = [VehicleClient(link, target_system=1 + n) for n, link in enumerate(links)]
        last_seq: list[int] = []
        for n, client in enumerate(clients):
            client.wait_heartbeat(30.0)
            items = short_mission(client)
            client.upload_mission(items)
            client.arm()
            last_seq.append(len(items) - 1)
            # three ways to start, all addressed by system id
            if n == 0:
                client.start_mission()
            elif n == 1:
                modes = client.available_modes()
                mission = next(
                    m for m in modes if m.standard_mode == mavlink.MAV_STANDARD_MODE_MISSION
                )
                assert mission.custom_mode == 3
                client.set_standard_mode(mavlink.MAV_STANDARD_MODE_MISSION)
            else:
                client.set_mode("AUTO")
        # an open probe sees vehicle 2's truth; one with vehicle 1's access control does not
        open_probe = Probe(router, VehicleKeys(2).truth, None)
        acl_probe = Probe(router, VehicleKeys(2).truth, 1)
        done = [False] * FLEET

        def poll() -> None:
            for n, client in enumerate(clients):
                client.pump(0.0)
                reached = client.latest("MISSION_ITEM_REACHED")
                if reached is not None and int(reached.seq) == last_seq[n]:
                    done[n] = True
            for procs in fleet:
                procs.check_alive_firmware()

        wait_for(lambda: all(done), WALL_LIMIT_S, f"every mission to end ({done})", poll)
        wait_for(lambda: open_probe.samples >= 10, 30.0, "vehicle 2's truth", poll)
        acl_samples = acl_probe.samples
        open_probe.close()
        acl_probe.close()
        assert acl_samples == 0
        for procs in fleet:
            codes = procs.stop()
            assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}, procs.log_tail("dolphin-fw")
        for n, procs in enumerate(fleet):
            fw = json.loads(procs.config.fw_stats.read_text())
            plant = json.loads(procs.config.plant_stats.read_text())
            assert fw["mission_completed_usec"] is not None
            assert fw["frames"]["other_system"] == 0 and fw["gcs_handler_errors"] == 0
            assert plant["frames_dropped"] == 0
            mission_s = (fw["mission_completed_usec"] - fw["mission_started_usec"]) / 1e6
            print(f"vehicle {n + 1}: mission {mission_s:.1f} s simulated; plant "
                  f"{plant['sim_s']:.1f} s at ×{plant['rtf']:.1f}")  # fmt: skip
        print(f"open probe: {open_probe.samples} truth samples of vehicle 2; ACL probe: 0")
    finally:
        for procs in fleet:
            procs.stop()
        for link in links:
            link.close()
