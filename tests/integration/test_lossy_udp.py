"""Mission uploads through a lossy UDP path (issue 7): dolphin-gcs's client and dolphin-fw
over real sockets, with a relay between them that drops 10 % or 30 % of the datagrams each
way, duplicates some and reorders some (seeded). Each upload ends with exactly the new
mission or, when the client gives up, with a mission somebody uploaded — never another.
(tests/firmware/comms/test_lossy_link.py runs 50 seeds of the same on simulated time.)"""

from __future__ import annotations

import os
import random
import select
import signal
import socket
import subprocess
import sys
import threading
import time

from groundstation.client import GcsError, VehicleClient
from groundstation.link import UdpTransport
from groundstation.mission import sine_mission
from sitl_runner.launcher import free_tcp_port, free_udp_port

SEED = 3
HOLD_S = 0.05  # a datagram held back for reordering goes out after the next, or this


class LossyRelay(threading.Thread):
    """vehicle ⇄ relay ⇄ ground station, losing, repeating and swapping datagrams."""

    def __init__(self, gcs_port: int, seed: int) -> None:
        super().__init__(daemon=True)
        self.vehicle_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.vehicle_side.bind(("127.0.0.1", 0))
        self.gcs_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.gcs_side.bind(("127.0.0.1", 0))
        self.gcs = ("127.0.0.1", gcs_port)
        self.vehicle: tuple[str, int] | None = None
        self.rng = random.Random(seed)
        self.drop = 0.0
        self.duplicate = 0.05
        self.swap = 0.1
        self.stop = threading.Event()
        self.counts = {"forwarded": 0, "dropped": 0, "duplicated": 0, "swapped": 0}
        # per direction: a datagram held back, to go out after the next one (or 50 ms)
        self._held: dict[int, tuple[bytes, tuple[str, int], float]] = {}

    @property
    def port(self) -> int:
        return int(self.vehicle_side.getsockname()[1])

    def _forward(self, out: socket.socket, data: bytes, to: tuple[str, int]) -> None:
        rng, key = self.rng, out.fileno()
        if rng.random() < self.drop:
            self.counts["dropped"] += 1
            return
        if key not in self._held and rng.random() < self.swap:
            self._held[key] = (data, to, time.monotonic() + HOLD_S)
            self.counts["swapped"] += 1
            return
        copies = 2 if rng.random() < self.duplicate else 1
        self.counts["duplicated"] += copies - 1
        for _ in range(copies):
            out.sendto(data, to)
            self.counts["forwarded"] += 1
        self._release(out, always=True)

    def _release(self, out: socket.socket, always: bool = False) -> None:
        held = self._held.get(out.fileno())
        if held is not None and (always or time.monotonic() >= held[2]):
            del self._held[out.fileno()]
            out.sendto(held[0], held[1])

    def run(self) -> None:
        while not self.stop.is_set():
            ready, _, _ = select.select([self.vehicle_side, self.gcs_side], [], [], 0.01)
            for sock in (self.vehicle_side, self.gcs_side):
                self._release(sock)
            for sock in ready:
                data, sender = sock.recvfrom(65535)
                if sock is self.vehicle_side:
                    self.vehicle = sender
                    self._forward(self.gcs_side, data, self.gcs)
                elif self.vehicle is not None:
                    self._forward(self.vehicle_side, data, self.vehicle)

    def close(self) -> None:
        self.stop.set()
        self.join(5)
        self.vehicle_side.close()
        self.gcs_side.close()


def test_uploads_over_a_lossy_udp_path_are_exact_or_leave_a_mission_somebody_sent(
    tmp_path,
) -> None:
    rng = random.Random(SEED)
    gcs_port = free_udp_port()
    relay = LossyRelay(gcs_port, SEED)
    relay.start()
    fw = subprocess.Popen(
        [sys.executable, "-m", "firmware_py.app.main", "--gcs", f"udpout:127.0.0.1:{relay.port}",
         "--zenoh-connect", f"tcp/127.0.0.1:{free_tcp_port()}", "--state-dir",
         str(tmp_path / "state")],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )  # fmt: skip
    outcomes = []
    try:
        with UdpTransport(f"udpin:127.0.0.1:{gcs_port}") as link:
            client = VehicleClient(link)
            client.wait_heartbeat(30.0)
            home = client.home_position()
            uploaded = []  # every mission ever sent
            held = None
            for drop in (0.1, 0.3, 0.3):
                items = sine_mission(
                    1.0, rng.uniform(0.8, 1.2), 0.0, home, n_points=rng.randint(5, 8)
                )
                uploaded.append(items)
                relay.drop = drop
                try:
                    client.upload_mission(items, timeout_s=0.5, retries=8)
                    ok = True
                except GcsError:
                    ok = False
                relay.drop = 0.0  # read back over a clean link
                held = client.download_mission()
                assert held in uploaded, "the vehicle holds a mission nobody uploaded"
                if ok:
                    assert held == items, "ACCEPTED, but the vehicle holds another mission"
                outcomes.append((drop, ok, held == items))
    finally:
        relay.close()
        fw.send_signal(signal.SIGINT)
        out, _ = fw.communicate(timeout=30)
    assert fw.returncode == 0, out
    print(f"\nlossy UDP: (drop, accepted, holds the new mission) {outcomes}; relay {relay.counts}")
    assert sum(ok for _, ok, _ in outcomes) >= 2
    assert relay.counts["dropped"] > 0 and relay.counts["swapped"] > 0
