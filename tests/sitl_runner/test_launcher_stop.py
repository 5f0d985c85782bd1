"""SitlProcesses.stop signals both processes before it waits for either.

A plant slow to exit (a busy machine: its Zenoh session and stats take seconds) must not
leave the firmware running on without frames: past FS_SENSOR_TMO the firmware's stats would
end in a SENSOR failsafe that the run never had (tests/integration/test_byte_flood.py).
"""

from __future__ import annotations

import signal
from pathlib import Path

from sitl_runner.launcher import SitlConfig, SitlProcesses


class _FakeProc:
    """A Popen stand-in that records, in a shared journal, what was done to it."""

    def __init__(self, name: str, journal: list[str]) -> None:
        self.name, self.journal, self.returncode = name, journal, None

    def poll(self) -> int | None:
        return self.returncode

    def send_signal(self, sig: int) -> None:
        self.journal.append(f"{self.name} {signal.Signals(sig).name}")

    def wait(self, timeout: float | None = None) -> int:
        self.journal.append(f"{self.name} waited")
        if self.returncode is None:
            self.returncode = 0  # exits on the signal
        return self.returncode


def test_stop_signals_the_plant_then_the_firmware_before_waiting(tmp_path: Path) -> None:
    journal: list[str] = []
    procs = SitlProcesses(SitlConfig(run_dir=tmp_path))
    procs.plant = _FakeProc("plant", journal)  # type: ignore[assignment]
    procs.firmware = _FakeProc("fw", journal)  # type: ignore[assignment]
    codes = procs.stop()
    assert journal[:2] == ["plant SIGINT", "fw SIGINT"]
    assert set(journal[2:]) == {"plant waited", "fw waited"}
    assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}


def test_stop_does_not_signal_a_process_that_has_exited(tmp_path: Path) -> None:
    journal: list[str] = []
    procs = SitlProcesses(SitlConfig(run_dir=tmp_path))
    plant, fw = _FakeProc("plant", journal), _FakeProc("fw", journal)
    fw.returncode = 3
    procs.plant, procs.firmware = plant, fw  # type: ignore[assignment]
    codes = procs.stop()
    assert "fw SIGINT" not in journal
    assert codes == {"dolphin-plant": 0, "dolphin-fw": 3}
