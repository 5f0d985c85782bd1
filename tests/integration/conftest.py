"""Fixtures that start the real processes on loopback, on free ports, and always stop them."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from sitl_runner.launcher import SitlConfig, SitlProcesses, free_udp_port
from tests.mavclient import GroundStation


class Sitl:
    def __init__(self, tmp_path: Path) -> None:
        self.tmp_path = tmp_path
        self.started: list[tuple[SitlProcesses, GroundStation]] = []

    def start(self, name: str = "run", **settings: object) -> tuple[SitlProcesses, GroundStation]:
        gcs_port = free_udp_port()
        gcs = GroundStation(gcs_port)  # bind before the firmware starts sending
        config = SitlConfig(
            run_dir=self.tmp_path / name,
            zenoh_port=0,  # a free one (SitlProcesses.start)
            gcs_urls=(f"udpout:127.0.0.1:{gcs_port}",),
            **settings,  # type: ignore[arg-type]
        )
        procs = SitlProcesses(config)
        procs.start()
        self.started.append((procs, gcs))
        return procs, gcs

    def stop_all(self) -> None:
        for procs, gcs in self.started:
            procs.stop()
            gcs.close()


@pytest.fixture
def sitl(tmp_path: Path) -> Iterator[Sitl]:
    s = Sitl(tmp_path)
    try:
        yield s
    finally:
        s.stop_all()
