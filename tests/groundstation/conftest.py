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


@dataclass
class SitlVehicle:
    procs: SitlProcesses
    url: str  # where the ground station listens: udpin:127.0.0.1:PORT

    @contextlib.contextmanager
    def client(self) -> Iterator[VehicleClient]:
        """A connected client; its socket is closed afterwards (so the CLI can bind it)."""
        with UdpTransport(self.url) as transport:
            client = VehicleClient(transport)
            client.wait_heartbeat(CONNECT_TIMEOUT_S)
            yield client


def _sitl(tmp_path: Path, **settings: object) -> Iterator[SitlVehicle]:
    port = free_udp_port()
    config = SitlConfig(
        run_dir=tmp_path / "sitl",
        zenoh_port=0,  # a free one (SitlProcesses.start)
        gcs_url=f"udpout:127.0.0.1:{port}",
        **settings,  # type: ignore[arg-type]
    )
    procs = SitlProcesses(config)
    procs.start()
    try:
        yield SitlVehicle(procs, f"udpin:127.0.0.1:{port}")
    finally:
        procs.stop()


@pytest.fixture
def sitl_vehicle(tmp_path: Path) -> Iterator[SitlVehicle]:
    """Lockstep, as fast as the CPU allows."""
    yield from _sitl(tmp_path)


@pytest.fixture
def sitl_vehicle_realtime(tmp_path: Path) -> Iterator[SitlVehicle]:
    """Real time ×5: a mission takes a known wall time (≈ 12 s), so a test can run several
    commands one after another while it is under way, however fast the machine is."""
    yield from _sitl(tmp_path, realtime=True, speedup=5.0)
