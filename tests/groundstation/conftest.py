"""A real simulated vehicle for the ground-station tests: dolphin-plant and dolphin-fw started
with the launcher on free loopback ports, always stopped afterwards."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from groundstation.client import VehicleClient
from groundstation.link import UdpTransport
from sitl_runner.launcher import SitlConfig, SitlProcesses, free_udp_port

CONNECT_TIMEOUT_S = 30.0  # process start-up on a shared machine
PAUSED_BUDGET_S = 200.0  # simulated seconds a paused vehicle runs once released (a mission: ~80)


@dataclass
class SitlVehicle:
    procs: SitlProcesses
    url: str  # where a live view listens (the firmware's first output): udpin:127.0.0.1:PORT
    command_url: str  # where one-shot commands listen: the second output

    @contextlib.contextmanager
    def client(self) -> Iterator[VehicleClient]:
        """A connected client; its socket is closed afterwards (so the CLI can bind it)."""
        with UdpTransport(self.url) as transport:
            client = VehicleClient(transport)
            client.wait_heartbeat(CONNECT_TIMEOUT_S)
            yield client


def _sitl(tmp_path: Path, **settings: object) -> Iterator[SitlVehicle]:
    ports = (free_udp_port(), free_udp_port())  # as dolphin-sitl's 14550 and 14551
    config = SitlConfig(
        run_dir=tmp_path / "sitl",
        zenoh_port=0,  # a free one (SitlProcesses.start)
        gcs_urls=tuple(f"udpout:127.0.0.1:{port}" for port in ports),
        **settings,  # type: ignore[arg-type]
    )
    procs = SitlProcesses(config)
    procs.start()
    try:
        yield SitlVehicle(procs, *(f"udpin:127.0.0.1:{port}" for port in ports))
    finally:
        procs.stop()


@pytest.fixture
def sitl_vehicle(tmp_path: Path) -> Iterator[SitlVehicle]:
    """Lockstep, as fast as the CPU allows."""
    yield from _sitl(tmp_path)


@pytest.fixture
def sitl_vehicle_paused(tmp_path: Path) -> Iterator[SitlVehicle]:
    """Lockstep with the plant holding t = 0 until ``procs.release()``: a test runs its
    commands while the simulated clock stands still, then lets the mission fly as fast as
    the CPU allows, within the plant's budget of simulated time (``PAUSED_BUDGET_S``)."""
    yield from _sitl(tmp_path, start_paused=True, duration_s=PAUSED_BUDGET_S)
