"""Nothing lost (issue 7): dolphin-fw is killed with SIGKILL at seeded random moments while a
ground station drives parameter sets and mission uploads over UDP as fast as they are
acknowledged. After every kill the state files are whole, and the restarted firmware serves
the last state the ground station was told was saved — or the one change in flight when it
died (saved, but its acknowledgement not yet out)."""

from __future__ import annotations

import os
import random
import signal
import struct
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

from firmware_py.comms.mission import load_mission
from firmware_py.config import new_param_store
from sitl_runner.launcher import free_tcp_port, free_udp_port
from tests.mavclient import GroundStation, Timeout, mavlink, ned_to_latlon_e7

SEED = 20240707
CYCLES = 5  # kills
HOME = (47.397742, 8.545594, 488.0)
PARAMS = {  # name → (low, high): values the store accepts
    "LOS_DELTA_L": (0.5, 5.0),
    "WP_RADIUS": (0.1, 2.0),
    "MAP_K": (0.1, 10.0),
    "CPG_FREQ": (0.2, 2.0),
}
Mission = tuple[tuple[int, int], ...]


def f32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


class Firmware:
    def __init__(self, state_dir: Path, gcs_port: int) -> None:
        self.cmd = [
            sys.executable, "-m", "firmware_py.app.main",
            "--gcs", f"udpout:127.0.0.1:{gcs_port}",
            "--zenoh-connect", f"tcp/127.0.0.1:{free_tcp_port()}",  # no plant: none needed
            "--state-dir", str(state_dir),
        ]  # fmt: skip
        self.log = state_dir.parent / "fw.log"
        self.proc: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        with open(self.log, "ab") as log:
            env = {**os.environ, "PYTHONUNBUFFERED": "1"}
            self.proc = subprocess.Popen(self.cmd, stdout=log, stderr=subprocess.STDOUT, env=env)

    def kill9(self) -> None:
        assert self.proc is not None
        self.proc.send_signal(signal.SIGKILL)

    def stop(self) -> int | None:
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


def read_params(gcs: GroundStation) -> dict[str, float]:
    values = {}
    for name in PARAMS:
        gcs.conn.mav.param_request_read_send(1, 1, name.encode(), -1)
        msg = gcs.wait("PARAM_VALUE", 5.0, lambda m, n=name: m.param_id == n)
        values[name] = float(msg.param_value)
    return values


def download(gcs: GroundStation) -> Mission:
    gcs.conn.mav.mission_request_list_send(1, 1, 0)
    n = gcs.wait("MISSION_COUNT", 5.0).count
    items = []
    for seq in range(n):
        gcs.conn.mav.mission_request_int_send(1, 1, seq, 0)
        item = gcs.wait("MISSION_ITEM_INT", 5.0, lambda m, s=seq: m.seq == s)
        items.append((int(item.x), int(item.y)))
    gcs.conn.mav.mission_ack_send(1, 1, 0, 0)
    return tuple(items)


class Died(Exception):
    """The firmware was killed while we waited for its answer."""


def answer(gcs: GroundStation, fw: Firmware, kind: str, cond: Any = None) -> Any:
    """The vehicle's answer, or ``Died`` once it has been killed."""
    while True:
        try:
            return gcs.wait(kind, 0.5, cond or (lambda m: True))
        except Timeout:
            if fw.proc is not None and fw.proc.poll() is not None:
                raise Died from None
            continue


def upload(gcs: GroundStation, fw: Firmware, mission: Mission) -> None:
    """The mission protocol; raises ``Died`` if the vehicle is killed on the way."""
    gcs.conn.mav.mission_count_send(1, 1, len(mission), 0)
    while True:
        msg = answer(gcs, fw, "MISSION_REQUEST_INT")
        lat, lon = mission[msg.seq]
        gcs.conn.mav.mission_item_int_send(
            1, 1, msg.seq, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            mavlink.MAV_CMD_NAV_WAYPOINT, int(msg.seq == 0), 1, 0.0, 0.3, 0.0, 0.0,
            lat, lon, 0.0, 0,
        )  # fmt: skip
        if msg.seq == len(mission) - 1:
            assert answer(gcs, fw, "MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED
            return


def random_mission(rng: random.Random) -> Mission:
    n = rng.randint(2, 8)
    return tuple(
        ned_to_latlon_e7(HOME, rng.uniform(1.0, 14.0), rng.uniform(0.2, 1.8)) for _ in range(n)
    )


def files_are_whole(state_dir: Path) -> tuple[dict[str, Any], Mission]:
    """Both state files parse completely (never torn, never empty); their contents."""
    store = new_param_store()
    params_file, mission_file = state_dir / "params.json", state_dir / "mission.json"
    if params_file.exists():
        assert params_file.stat().st_size > 0
        assert store.load(params_file) == []
    mission: Mission = ()
    if mission_file.exists():
        assert mission_file.stat().st_size > 0
        mission = tuple((item.x, item.y) for item in load_mission(mission_file))
    return {name: f32(store[name]) for name in PARAMS}, mission


def test_kill_9_during_saves_never_loses_or_tears_the_state(tmp_path) -> None:
    rng = random.Random(SEED)
    state_dir = tmp_path / "fw-state"
    port = free_udp_port()
    gcs = GroundStation(port)
    fw = Firmware(state_dir, port)
    defaults = new_param_store()
    acked_params = {name: f32(defaults[name]) for name in PARAMS}
    acked_mission: Mission = ()
    kills = sets = uploads = landed = 0
    on_disk: tuple[dict[str, Any], Mission] = ({}, ())
    try:
        for cycle in range(CYCLES + 1):
            fw.start()
            gcs.wait_vehicle(timeout_s=30.0)
            if kills:  # the restarted firmware: its state is what the files said
                assert (read_params(gcs), download(gcs)) == on_disk
            inflight: tuple[str, Any] | None = None
            if cycle == CYCLES:
                break
            # SIGKILL at a seeded random moment while the ground station keeps the vehicle
            # saving: every acknowledged PARAM_SET and upload was written before its answer
            killer = threading.Timer(rng.uniform(0.2, 1.0), fw.kill9)
            killer.start()
            try:
                while True:
                    if rng.random() < 0.75:
                        name = rng.choice(sorted(PARAMS))
                        value = f32(rng.uniform(*PARAMS[name]))
                        inflight = ("param", (name, value))
                        gcs.conn.mav.param_set_send(1, 1, name.encode(), value, 9)
                        reply = answer(gcs, fw, "PARAM_VALUE", lambda m, n=name: m.param_id == n)
                        assert reply.param_value == value
                        acked_params[name] = value
                        sets += 1
                    else:
                        mission = random_mission(rng)
                        inflight = ("mission", mission)
                        upload(gcs, fw, mission)
                        acked_mission = mission
                        uploads += 1
                    inflight = None
            except Died:
                pass
            finally:
                killer.join()
            assert fw.proc is not None and fw.proc.wait(10) == -signal.SIGKILL
            kills += 1
            on_disk_params, on_disk_mission = files_are_whole(state_dir)
            # what was acknowledged is on disk; only the change in flight may have made it too
            expected_params, expected_mission = dict(acked_params), acked_mission
            if inflight is not None and inflight[0] == "param":
                name, value = inflight[1]
                if on_disk_params[name] == value:
                    expected_params[name] = acked_params[name] = value
                    landed += 1
            if inflight is not None and inflight[0] == "mission" and on_disk_mission == inflight[1]:
                expected_mission = acked_mission = inflight[1]
                landed += 1
            assert on_disk_params == expected_params
            assert on_disk_mission == expected_mission
            on_disk = (on_disk_params, on_disk_mission)
    finally:
        code = fw.stop()
        gcs.close()
    assert code == 0
    assert kills == CYCLES and sets >= 20 and uploads >= 5, (sets, uploads)
    # a write cut short leaves its temporary file; the next start removes it
    assert sorted(p.name for p in state_dir.iterdir()) == ["mission.json", "params.json"]
    print(f"\nkill -9: {kills} kills after {sets} acknowledged PARAM_SETs and {uploads} "
          f"uploads; {landed} changes in flight were saved before the kill")  # fmt: skip
