"""Deferred storage (issue 14, item 10): parameter and mission saves and the flight log are
written off the control thread, and a change is acknowledged only once it is on disk."""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Any

from firmware_py.app.flightlog import FlightLog
from firmware_py.app.vehicle import VehicleOptions
from firmware_py.comms.codec import mavlink
from firmware_py.persist import WriterThread, write_atomic
from tests.firmware.vehicle_bench import VehicleBench

WAIT_S = 10.0  # bound on every wait for the writer thread


class GatedDisk:
    """``write_atomic`` that waits until the test opens the gate, and says on which thread
    it ran: a disk that is slow right now."""

    def __init__(self) -> None:
        self.gate = threading.Event()
        self.started = threading.Event()
        self.threads: list[str] = []

    def __call__(self, path: Path, data: bytes) -> None:
        self.threads.append(threading.current_thread().name)
        self.started.set()
        assert self.gate.wait(WAIT_S), "the test never opened the gate"
        write_atomic(path, data)


def param_set(name: bytes, value: float) -> Any:
    return mavlink.MAVLink_param_set_message(1, 1, name, value, mavlink.MAV_PARAM_TYPE_REAL32)


def test_a_slow_save_does_not_hold_the_tick_and_is_acknowledged_once_on_disk(
    tmp_path: Path,
) -> None:
    disk = GatedDisk()
    storage = WriterThread(disk)
    bench = VehicleBench(VehicleOptions(state_dir=tmp_path), storage=storage)
    try:
        bench.frames(0.2)
        bench.send(param_set(b"LOS_DELTA_L", 2.5))
        bench.link(0.02)
        assert disk.started.wait(WAIT_S)
        # the write hangs; the control loop goes on answering every frame meanwhile
        answered = len(bench.servo_out)
        bench.frames(1.0)
        assert len(bench.servo_out) == answered + 50
        values = [m for m in bench.received if m.get_type() == "PARAM_VALUE"]
        assert values == []  # not acknowledged: not on disk yet
        assert not (tmp_path / "params.json").exists()
        disk.gate.set()
        assert storage.flush(WAIT_S)
        bench.link(0.02)
        ack = bench.last("PARAM_VALUE")
        assert ack.param_id == "LOS_DELTA_L" and ack.param_value == 2.5
        saved = json.loads((tmp_path / "params.json").read_text())
        assert saved["params"]["LOS_DELTA_L"] == 2.5
        assert disk.threads == ["storage"]  # never the loop's thread
    finally:
        disk.gate.set()
        bench.vehicle.close()


def test_a_flood_of_changes_costs_one_write_at_a_time(tmp_path: Path) -> None:
    disk = GatedDisk()
    storage = WriterThread(disk)
    done: list[str] = []
    path = tmp_path / "params.json"
    storage.submit(path, b"0", done.append)
    assert disk.started.wait(WAIT_S)  # the first write is on its way
    for i in range(1, 1000):
        storage.submit(path, str(i).encode(), done.append)
    disk.gate.set()
    assert storage.flush(WAIT_S)
    assert storage.writes == 2 and storage.coalesced == 998
    assert done == [""] * 1000 and path.read_bytes() == b"999"
    storage.close()


def test_a_failed_write_is_reported_to_every_waiting_change(tmp_path: Path) -> None:
    def disk_full(path: Path, data: bytes) -> None:
        raise OSError(28, "No space left on device")

    storage = WriterThread(disk_full)
    done: list[str] = []
    storage.submit(tmp_path / "mission.json", b"{}", done.append)
    assert storage.flush(WAIT_S)
    assert len(done) == 1 and "No space left" in done[0]
    storage.close()


def test_the_flight_log_is_written_by_its_own_thread(tmp_path: Path) -> None:
    bench = VehicleBench()
    bench.frames(0.1)
    report = bench.controller.last
    assert report is not None
    log = FlightLog(tmp_path / "flight.csv")
    writers: list[str] = []
    real_write = log._file.write

    def recording_write(text: str) -> int:
        writers.append(threading.current_thread().name)
        return real_write(text)

    log._file.write = recording_write  # type: ignore[method-assign]
    for _ in range(500):
        log.write(report)
    log.close()
    assert set(writers) == {"flight-log"}
    rows = (tmp_path / "flight.csv").read_text().splitlines()
    assert len(rows) == 501 and log.written == 500 and log.dropped == 0
