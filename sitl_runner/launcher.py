"""Start and stop dolphin-plant and dolphin-fw as real processes with matching settings.

Used by ``dolphin-sitl`` (the launcher users run, as ArduPilot's sim_vehicle.py is) and by
the integration tests. Both processes are started with this interpreter
(``python -m …``), so no PATH lookup is involved, and their output goes to log files in
the run directory. ``stop()`` sends SIGINT, waits a bounded time for a clean exit (each
writes its stats JSON on the way out), then kills.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import IO

from firmware_py.app.udp import DEFAULT_GCS
from sitl_plant.run_command import EXIT_ADDRESS_IN_USE, LISTENING_BANNER
from sitl_plant.scenario import Scenario

STOP_TIMEOUT_S = 10.0
PORT_ATTEMPTS = 5  # zenoh_port = 0: ports tried before giving up


def free_tcp_port(host: str = "127.0.0.1") -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])


def free_udp_port(host: str = "127.0.0.1") -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])


@dataclass(frozen=True)
class SitlConfig:
    run_dir: Path  # logs, stats, truth and the firmware's state directory go here
    sysid: int = 1
    zenoh_port: int = 7450  # 0: a free one, chosen again if another process takes it first
    gcs_urls: tuple[str, ...] = DEFAULT_GCS  # the firmware's ground-station outputs
    realtime: bool = False
    speedup: float = 1.0
    answer_wait_ms: float | None = None  # real time: dolphin-plant --answer-wait-ms; None: its
    # default
    scenario: Scenario = field(default_factory=Scenario)
    fw_params: Mapping[str, float] = field(default_factory=dict)
    duration_s: float = 0.0  # plant stops after this simulated time; 0 = until stopped
    clock_start_s: float = 0.0  # the plant's clock starts here (e.g. near the uint32 wrap)
    peer_timeout_s: float = 10.0
    state_dir: Path | None = None  # default run_dir / "fw-state"
    start_paused: bool = False  # lockstep: the plant holds t = 0 until release()
    # A Zenoh router both processes connect to (several vehicles on one network); None:
    # the plant listens on zenoh_port and the firmware connects to it.
    zenoh_router: str | None = None
    signing_key: Path | None = None  # the firmware's MAVLink 2 signing key file
    zenoh_acl: bool = False  # both processes: only this vehicle's key space on their links
    zenoh_tls: tuple[Path, Path, Path] | None = None  # both: TLS with (CA, cert, key) PEMs
    policy_file: Path | None = None  # the firmware's learned look-ahead (dolphin-fw --policy)

    @property
    def firmware_state_dir(self) -> Path:
        return self.state_dir if self.state_dir is not None else self.run_dir / "fw-state"

    @property
    def truth_log(self) -> Path:
        return self.run_dir / "truth.csv"

    @property
    def plant_stats(self) -> Path:
        return self.run_dir / "plant-stats.json"

    @property
    def fw_stats(self) -> Path:
        return self.run_dir / "fw-stats.json"

    @property
    def flight_log(self) -> Path:
        return self.run_dir / "flight.csv"

    def zenoh_endpoint(self) -> str:
        scheme = "tls" if self.zenoh_tls is not None else "tcp"
        return f"{scheme}/127.0.0.1:{self.zenoh_port}"

    def zenoh_security_args(self) -> list[str]:
        args = ["--zenoh-acl"] if self.zenoh_acl else []
        if self.zenoh_tls is not None:
            ca, cert, key = self.zenoh_tls
            args += ["--zenoh-tls-ca", str(ca), "--zenoh-tls-cert", str(cert)]
            args += ["--zenoh-tls-key", str(key)]
        return args

    def plant_command(self) -> list[str]:
        scenario = self.scenario
        if "SCHED_LOOP_HZ" in self.fw_params:  # the plant steps at the firmware's rate
            scenario = replace(scenario, loop_hz=int(self.fw_params["SCHED_LOOP_HZ"]))
        cmd = [
            sys.executable, "-m", "sitl_plant.cli", "run",
            "--sysid", str(self.sysid),
            *(
                ("--zenoh-connect", self.zenoh_router, "--zenoh-mode", "client")
                if self.zenoh_router
                else ("--zenoh-listen", self.zenoh_endpoint())
            ),
            "--truth-log", str(self.truth_log),
            "--stats-json", str(self.plant_stats),
            "--duration", repr(self.duration_s),
            *(("--clock-start", repr(self.clock_start_s)) if self.clock_start_s else ()),
            "--peer-timeout", repr(self.peer_timeout_s),
            *scenario.to_args(),
            *self.zenoh_security_args(),
        ]  # fmt: skip
        if self.realtime:
            cmd += ["--realtime", "--speedup", repr(self.speedup)]
            if self.answer_wait_ms is not None:
                cmd += ["--answer-wait-ms", repr(self.answer_wait_ms)]
        elif self.start_paused:
            cmd.append("--start-paused")
        return cmd

    def fw_command(self) -> list[str]:
        cmd = [
            sys.executable, "-m", "firmware_py.app.main",
            "--sysid", str(self.sysid),
            *(arg for url in self.gcs_urls for arg in ("--gcs", url)),
            "--zenoh-connect", self.zenoh_router or self.zenoh_endpoint(),
            *(("--zenoh-mode", "client") if self.zenoh_router else ()),
            "--state-dir", str(self.firmware_state_dir),
            "--stats-json", str(self.fw_stats),
            "--flight-log", str(self.flight_log),
            "--vehicle", self.scenario.vehicle,
            *self.zenoh_security_args(),
        ]  # fmt: skip
        if self.realtime:
            cmd += ["--realtime", "--speedup", repr(self.speedup)]
        for name, value in self.fw_params.items():
            cmd += ["--param", f"{name}={value!r}"]
        if self.signing_key is not None:
            cmd += ["--signing-key", str(self.signing_key)]
        if self.policy_file is not None:
            cmd += ["--policy", str(self.policy_file)]
        return cmd


def _read(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except OSError:
        return ""


class ProcessDied(RuntimeError):
    pass


class SitlProcesses:
    """The two processes of one simulated vehicle. A context manager: leaving it stops both."""

    def __init__(self, config: SitlConfig) -> None:
        self.config = config
        self.plant: subprocess.Popen[bytes] | None = None
        self.firmware: subprocess.Popen[bytes] | None = None
        self._logs: list[IO[bytes]] = []

    def start(self) -> None:
        """Start both. With ``zenoh_port = 0`` a free port is chosen, and chosen again (both
        processes restarted) if another process binds it between the choice and the plant's
        listen: a free-port check is only a guess until the port is bound."""
        self.config.run_dir.mkdir(parents=True, exist_ok=True)
        auto_port = self.config.zenoh_port == 0 and self.config.zenoh_router is None
        for attempt in range(PORT_ATTEMPTS if auto_port else 1):
            if auto_port:
                self.config = replace(self.config, zenoh_port=free_tcp_port())
            self._spawn_both()
            if not auto_port or self._plant_listening() != EXIT_ADDRESS_IN_USE:
                break
            self.stop()
            if attempt == PORT_ATTEMPTS - 1:
                raise ProcessDied(f"no free Zenoh port after {PORT_ATTEMPTS} attempts")
        pids = {"dolphin-fw": self.firmware.pid, "dolphin-plant": self.plant.pid}  # type: ignore[union-attr]
        (self.config.run_dir / "pids.json").write_text(json.dumps(pids))

    def _spawn_both(self) -> None:
        cfg = self.config
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        # Firmware first: it waits for frames, the plant resends its first frame until then.
        self.firmware = self._spawn(cfg.fw_command(), cfg.run_dir / "fw.log", env)
        self.plant = self._spawn(cfg.plant_command(), cfg.run_dir / "plant.log", env)

    def _plant_listening(self, timeout_s: float = 60.0) -> int | None:
        """Wait until the plant listens (None) or exits (its code); bounded."""
        log = self.config.run_dir / "plant.log"
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if LISTENING_BANNER in _read(log):
                return None
            assert self.plant is not None
            if self.plant.poll() is not None:
                return self.plant.returncode
            time.sleep(0.02)  # polling the plant's log while it imports and opens Zenoh
        return None

    def _spawn(self, cmd: list[str], log: Path, env: dict[str, str]) -> subprocess.Popen[bytes]:
        handle = open(log, "wb")  # noqa: SIM115 - closed in stop()
        self._logs.append(handle)
        return subprocess.Popen(cmd, stdout=handle, stderr=subprocess.STDOUT, env=env)

    def check_alive(self) -> None:
        """Raise ``ProcessDied`` with the tail of its log if either process has exited."""
        for name, proc in (("dolphin-fw", self.firmware), ("dolphin-plant", self.plant)):
            if proc is not None and proc.poll() is not None:
                raise ProcessDied(
                    f"{name} exited with code {proc.returncode}:\n{self.log_tail(name)}"
                )

    def wait_ready(self, timeout_s: float = 60.0) -> None:
        """Until both processes have printed their start line (set up, signals handled);
        raises ``ProcessDied`` if one exits first, ``TimeoutError`` after ``timeout_s``."""
        banners = {"fw.log": "dolphin-fw: sysid", "plant.log": "dolphin-plant: vehicle"}
        deadline = time.monotonic() + timeout_s
        while True:
            self.check_alive()
            ready = all(
                banner in _read(self.config.run_dir / log) for log, banner in banners.items()
            )
            if ready:
                return
            if time.monotonic() > deadline:
                raise TimeoutError(f"the processes did not start within {timeout_s:g} s")
            time.sleep(0.05)  # polling two log files while the processes import and start

    def check_alive_firmware(self) -> None:
        """Like ``check_alive`` for the firmware only (the plant ends by itself at its
        duration)."""
        proc = self.firmware
        if proc is not None and proc.poll() is not None:
            raise ProcessDied(
                f"dolphin-fw exited with code {proc.returncode}:\n{self.log_tail('dolphin-fw')}"
            )

    def log_tail(self, name: str, lines: int = 20) -> str:
        path = self.config.run_dir / ("fw.log" if name == "dolphin-fw" else "plant.log")
        try:
            return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return "(no log)"

    def release(self) -> None:
        """Let a plant started paused run (SIGUSR1)."""
        if self.plant is not None and self.plant.poll() is None:
            self.plant.send_signal(signal.SIGUSR1)

    def plant_finished(self) -> bool:
        return self.plant is not None and self.plant.poll() is not None

    def stop(self, timeout_s: float = STOP_TIMEOUT_S) -> dict[str, int | None]:
        """SIGINT both (plant first, so it stops asking), wait, kill what remains.

        Both are signalled before either is waited for: a plant that takes seconds to exit
        on a busy machine would otherwise leave the firmware running without frames for
        longer than FS_SENSOR_TMO, and its stats would end in a SENSOR failsafe that the
        run never had (tests/integration/test_byte_flood.py under load)."""
        codes: dict[str, int | None] = {}
        procs = (("dolphin-plant", self.plant), ("dolphin-fw", self.firmware))
        for _, proc in procs:
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for name, proc in procs:
            if proc is None:
                continue
            deadline = time.monotonic() + timeout_s
            try:
                proc.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            codes[name] = proc.returncode
        for handle in self._logs:
            handle.close()
        self._logs.clear()
        return codes

    def __enter__(self) -> SitlProcesses:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
