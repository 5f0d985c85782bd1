"""Stock ground stations fly the real processes, as their users would, with no special setup.

dolphin-plant and dolphin-fw run in lockstep on free loopback ports (sitl_runner.launcher).
Between the firmware's ground-station link and the GCS sits a wire tap: a UDP relay that
forwards every datagram both ways unchanged and decodes a copy, so that each test can check
the vehicle's side (modes, MISSION_ITEM_REACHED) and record exactly what the GCS sent
(docs/mavlink.md, "Stock ground stations, verified", was written from these records; run
with ``-s`` to print them).

* MAVProxy 1.8 (headless: commands on stdin, as typed at its prompt): ``wp load`` of a QGC
  WPL 110 file of the paper's sine mission, ``wp list``, ``param set`` / ``param show``,
  ``arm throttle``, ``mode auto``, ``long MISSION_START``.
* MAVSDK 4 (the native binding; ``tests/integration/mavsdk_client.py`` in a process of its
  own): ``mission_raw.upload_mission`` / ``download_mission``, ``param``, ``action.arm``,
  ``mission_raw.start_mission``, ``mission_progress`` to the last item.

Both are run offline: MAVSDK 4 is a library inside its wheel (there is no mavsdk_server to
download or start), and MAVProxy is started without its ``terrain`` module, whose SRTM
downloader looks up terrain.ardupilot.org at start-up. Every process a test starts runs in
a session of its own and is killed, with anything it spawned, in a ``finally``.
"""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import re
import select
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np
import pytest

from sitl_plant.process import read_truth_log
from sitl_runner.launcher import SitlConfig, SitlProcesses, free_udp_port
from tests.mavclient import mavlink, ned_to_latlon_e7, sine_waypoints
from tests.support import wait_for

pytestmark = pytest.mark.timeout(300)

HOME = (47.397742, 8.545594, 488.0)  # the firmware's default HOME_* parameters
RADIUS_M = 0.3  # acceptance radius, param2 of every waypoint
REPO = Path(__file__).resolve().parents[2]
# MAVProxy lives outside .venv's site-packages (installed without its GUI dependencies, see
# the Makefile's test install); ROBODOLPHIN_TOOLS names another such directory.
MAVPROXY_DIR = Path(os.environ.get("ROBODOLPHIN_TOOLS", REPO / ".venv" / "tools"))
# MAVProxy's default module list without "terrain" (its SRTM downloader goes online)
MAVPROXY_MODULES = (
    "log,signing,wp,rally,fence,ftp,param,relay,tuneopt,arm,mode,calibration,rc,auxopt,misc,"
    "cmdlong,battery,output,adsb,layout"
)
TELEMETRY = {
    "HEARTBEAT",
    "SYS_STATUS",
    "ATTITUDE",
    "LOCAL_POSITION_NED",
    "GLOBAL_POSITION_INT",
    "SERVO_OUTPUT_RAW",
    "NAMED_VALUE_FLOAT",
    "MISSION_CURRENT",
}


def float32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


# -- the wire tap ----------------------------------------------------------------------------
class WireTap:
    """UDP relay: the firmware's ``udpout`` talks to ``port``; datagrams go on to the GCS's
    ``udpin`` port and the GCS's replies back to the firmware. A decoded copy of every message
    is kept in ``log`` as (monotonic time, "up" GCS→vehicle | "down", message)."""

    def __init__(self, gcs_port: int) -> None:
        self.vehicle_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.vehicle_side.bind(("127.0.0.1", 0))
        self.gcs_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.gcs_side.bind(("127.0.0.1", 0))
        self.port = int(self.vehicle_side.getsockname()[1])
        self.gcs = ("127.0.0.1", gcs_port)
        self.vehicle: tuple[str, int] | None = None
        self.parsers = {"up": mavlink.MAVLink(None), "down": mavlink.MAVLink(None)}
        for parser in self.parsers.values():
            parser.robust_parsing = True
        self.log: list[tuple[float, str, Any]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="wire-tap", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        sockets = [self.vehicle_side, self.gcs_side]
        while not self._stop.is_set():
            ready, _, _ = select.select(sockets, [], [], 0.05)
            for sock in ready:
                try:
                    data, sender = sock.recvfrom(65535)
                except OSError:
                    continue
                if sock is self.vehicle_side:
                    self.vehicle, direction, to = sender, "down", (self.gcs_side, self.gcs)
                else:
                    direction, to = "up", (self.vehicle_side, self.vehicle)
                with contextlib.suppress(OSError, TypeError):  # no GCS / no vehicle yet
                    to[0].sendto(data, to[1])
                now = time.monotonic()
                for msg in self.parsers[direction].parse_buffer(data) or []:
                    if msg.get_type() != "BAD_DATA":
                        self.log.append((now, direction, msg))

    def messages(self, direction: str, kind: str | None = None) -> list[Any]:
        return [
            m
            for _, d, m in list(self.log)
            if d == direction and (kind is None or m.get_type() == kind)
        ]

    def find(self, direction: str, kind: str, cond: Callable[[Any], bool] = lambda m: True):
        return next((m for m in self.messages(direction, kind) if cond(m)), None)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        self.vehicle_side.close()
        self.gcs_side.close()

    def summary(self, direction: str = "up") -> list[str]:
        """The messages in one direction, runs of one kind collapsed ("X ×n"), periodic
        telemetry and heartbeats left out."""
        out: list[list[Any]] = []
        for _, d, m in list(self.log):
            if d != direction or m.get_type() in TELEMETRY:
                continue
            label = m.get_type()
            if label in ("COMMAND_LONG", "COMMAND_INT"):
                label += f"({m.command}: {m.param1:g}, {m.param2:g}, {m.param3:g})"
            elif label == "FILE_TRANSFER_PROTOCOL":
                label += f"(opcode {m.payload[3]})"
            elif label in ("PARAM_SET",):
                label += f"({m.param_id}={m.param_value:g}, type {m.param_type})"
            elif label in ("MISSION_ITEM_INT", "MISSION_ITEM"):
                label += f"(frame {m.frame})"
            if out and out[-1][0] == label:
                out[-1][1] += 1
            else:
                out.append([label, 1])
        return [label if n == 1 else f"{label} ×{n}" for label, n in out]


# -- the vehicle -----------------------------------------------------------------------------
class Vehicle:
    def __init__(self, tmp_path: Path) -> None:
        self.gcs_port = free_udp_port()  # where the ground station will listen (udpin)
        self.tap = WireTap(self.gcs_port)
        self.procs = SitlProcesses(
            SitlConfig(
                run_dir=tmp_path / "sitl",
                zenoh_port=0,  # a free one (SitlProcesses.start)
                gcs_urls=(f"udpout:127.0.0.1:{self.tap.port}",),
                # These tests are about the protocols. The sine mission ends 0.2 m from the
                # east wall: gliding on in HOLD, the robot may trip the pool fence there,
                # which then refuses the MISSION_START the tests send after the end
                # (tests/integration/test_fence.py is the fence's own test).
                fw_params={"FENCE_ENABLE": 0},
            )
        )
        self.procs.start()

    @property
    def mission_file(self) -> Path:
        return self.procs.config.firmware_state_dir / "mission.json"

    def until(self, cond: Callable[[], Any], timeout_s: float, what: str, *others: Any) -> Any:
        """Poll ``cond`` until it is truthy (bounded); fail at once if a process died."""

        def alive() -> None:
            self.procs.check_alive()
            for other in others:
                other.check_alive()

        return wait_for(cond, timeout_s, what, poll=alive)

    def start_pose(self) -> tuple[float, float, float]:
        pos = self.until(
            lambda: self.tap.find("down", "LOCAL_POSITION_NED"), 30, "a position estimate"
        )
        att = self.until(lambda: self.tap.find("down", "ATTITUDE"), 30, "a heading")
        return pos.x, pos.y, att.yaw

    def sine_mission(self) -> tuple[list[tuple[float, float]], list[tuple[int, int]]]:
        """Eq. 16 from where the vehicle says it is: NED waypoints and their lat/lon × 1e7."""
        x0, y0, yaw = self.start_pose()
        ned = sine_waypoints(x0, y0, yaw)
        return ned, [ned_to_latlon_e7(HOME, x, y) for x, y in ned]

    def stored_items(self) -> list[dict[str, Any]]:
        return list(json.loads(self.mission_file.read_text())["items"])

    def heartbeat_in_auto(self) -> Any:
        return self.tap.find(
            "down",
            "HEARTBEAT",
            lambda m: m.custom_mode == 3 and m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED,
        )

    def reached(self) -> list[int]:
        return [m.seq for m in self.tap.messages("down", "MISSION_ITEM_REACHED")]

    def check_clean_stop(self, last_waypoint: tuple[float, float]) -> float:
        """Stop both processes; they must exit cleanly with no GCS handler error. Returns the
        truth track's closest approach to the last waypoint [m]."""
        codes = self.procs.stop()
        assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}, (
            self.procs.log_tail("dolphin-plant"),
            self.procs.log_tail("dolphin-fw"),
        )
        fw = json.loads(self.procs.config.fw_stats.read_text())
        assert fw["gcs_handler_errors"] == 0 and fw["gcs_bad_packets"] == 0
        truth = read_truth_log(self.procs.config.truth_log)
        north, east = last_waypoint
        return float(np.min(np.hypot(truth[:, 1] - north, truth[:, 2] - east)))

    def close(self) -> None:
        self.procs.stop()
        self.tap.close()


@pytest.fixture
def vehicle(tmp_path: Path) -> Iterator[Vehicle]:
    v = Vehicle(tmp_path)
    try:
        yield v
    finally:
        v.close()


# -- child processes -------------------------------------------------------------------------
def processes_in_group(pgid: int) -> list[str]:
    """Processes still in process group ``pgid`` (read from /proc), as "pid comm"."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        comm = text[text.find("(") + 1 : text.rfind(")")]
        fields = text[text.rfind(")") + 2 :].split()
        if int(fields[2]) == pgid and fields[0] != "Z":
            found.append(f"{stat.parent.name} {comm}")
    return found


class Child:
    """A process started in a session of its own, its output in a log file; ``kill()`` ends it
    and everything it started (its process group), by id."""

    def __init__(self, cmd: list[str], log: Path, cwd: Path, env: dict[str, str]) -> None:
        self.log = log
        self._out: IO[bytes] = open(log, "wb")  # noqa: SIM115 - closed in kill()
        self.proc = subprocess.Popen(
            cmd,
            stdin=subprocess.PIPE,
            stdout=self._out,
            stderr=subprocess.STDOUT,
            cwd=cwd,
            env=env,
            start_new_session=True,
        )

    def output(self) -> str:
        return self.log.read_text(errors="replace")

    def check_alive(self) -> None:
        if self.proc.poll() is not None:
            raise AssertionError(
                f"{self.proc.args[:3]} exited with {self.proc.returncode}:\n"
                + self.output()[-3000:]
            )

    def send(self, line: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(line.encode() + b"\n")
        self.proc.stdin.flush()

    def close_stdin(self) -> None:
        if self.proc.stdin is not None:
            with contextlib.suppress(OSError):
                self.proc.stdin.close()

    def kill(self) -> None:
        pgid = self.proc.pid
        if self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(pgid, signal.SIGKILL)
        self.proc.wait(timeout=10)

        def kill_group() -> None:  # members of the group exit just after the leader
            with contextlib.suppress(ProcessLookupError):
                os.killpg(pgid, signal.SIGKILL)

        wait_for(lambda: not processes_in_group(pgid), 5.0, "the GCS's processes to exit",
                 poll=kill_group)  # fmt: skip
        self.close_stdin()
        self._out.close()


def quiet_env(home: Path) -> dict[str, str]:
    """The environment for a GCS: its own HOME (no user start-up scripts), no proxies."""
    env = {k: v for k, v in os.environ.items() if not k.lower().endswith("_proxy")}
    env.update(HOME=str(home), PYTHONUNBUFFERED="1", MAVLINK20="1")
    return env


# -- MAVProxy --------------------------------------------------------------------------------
def wpl_file(path: Path, home_e7: tuple[int, int], waypoints_e7: list[tuple[int, int]]) -> None:
    """A QGC WPL 110 file as users write and MAVProxy saves them: line 0 the home line
    (frame 0, absolute altitude), then the waypoints in frame 3 (relative altitude) with the
    acceptance radius in param2. Columns: index, current, frame, command, param1–4, lat, lon,
    alt, autocontinue."""
    lines = ["QGC WPL 110"]
    lines.append(f"0\t1\t0\t16\t0\t0\t0\t0\t{home_e7[0] / 1e7:.7f}\t{home_e7[1] / 1e7:.7f}\t488\t1")
    for i, (lat, lon) in enumerate(waypoints_e7, start=1):
        lines.append(f"{i}\t0\t3\t16\t0\t{RADIUS_M}\t0\t0\t{lat / 1e7:.7f}\t{lon / 1e7:.7f}\t0\t1")
    path.write_text("\n".join(lines) + "\n")


def read_wpl(path: Path) -> list[tuple[int, int, float, float]]:
    """(frame, command, lat, lon) of each line of a QGC WPL 110 file."""
    rows = [line.split("\t") for line in path.read_text().splitlines()[1:] if line.strip()]
    return [(int(r[2]), int(r[3]), float(r[8]), float(r[9])) for r in rows]


def mavproxy_env(home: Path) -> dict[str, str]:
    """``quiet_env`` with MAVProxy's directory first on the path; the test fails in CI and
    is skipped elsewhere when it is missing (``make venv`` installs it)."""
    if not (MAVPROXY_DIR / "MAVProxy").is_dir():
        message = f"MAVProxy is not installed in {MAVPROXY_DIR} (make venv installs it)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    env = quiet_env(home)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(MAVPROXY_DIR), str(REPO), *filter(None, [env.get("PYTHONPATH")])]
    )
    return env


def test_mavproxy_loads_the_sine_mission_and_flies_it(vehicle: Vehicle, tmp_path: Path) -> None:
    env = mavproxy_env(tmp_path)
    t0 = time.monotonic()
    mp = Child(
        [
            sys.executable, "-m", "MAVProxy.mavproxy",
            f"--master=udpin:127.0.0.1:{vehicle.gcs_port}",
            f"--state-basedir={tmp_path / 'mavproxy'}",
            f"--default-modules={MAVPROXY_MODULES}",
        ],
        tmp_path / "mavproxy.out",
        cwd=tmp_path,
        env=env,
    )  # fmt: skip
    try:
        out = mp.output
        vehicle.until(lambda: "Detected vehicle" in out(), 30, "MAVProxy to see the vehicle", mp)
        ned, mission = vehicle.sine_mission()
        plan = tmp_path / "sine.waypoints"
        wpl_file(plan, mission[0], mission)  # home line: where the vehicle is
        n = len(mission) + 1

        mp.send(f"wp load {plan}")
        vehicle.until(
            lambda: "Got MISSION_ACK: TYPE_MISSION: ACCEPTED" in out(), 30, "the upload", mp
        )
        stored = vehicle.stored_items()
        sent = read_wpl(plan)
        assert [i["seq"] for i in stored] == list(range(n))
        assert [(i["frame"], i["command"]) for i in stored] == [(f, c) for f, c, _, _ in sent]
        for item, (_, _, lat, lon) in zip(stored, sent, strict=True):
            # MAVProxy sends int(degrees × 1e7), truncating: at most 1e-7° (1 cm) off
            assert abs(item["x"] - lat * 1e7) <= 1 and abs(item["y"] - lon * 1e7) <= 1, item
        assert [i["param2"] for i in stored[1:]] == [float32(RADIUS_M)] * len(mission)

        mp.send("wp list")
        saved = vehicle.until(
            lambda: re.search(rf"Saved {n} waypoints to (\S+)", out()), 20, "wp list", mp
        )
        # what it prints (command frame lat lon alt …, 10 decimals) and saves (6 decimals)
        printed = [
            (int(m[2]), int(m[1]), float(m[3]), float(m[4]))
            for m in re.finditer(r"^(\d+) (\d+) (-?[\d.]+) (-?[\d.]+) \S+ p1=", out(), re.M)
        ]
        for listing, decimals in ((printed, 10), (read_wpl(Path(saved.group(1))), 6)):
            assert [(f, c) for f, c, _, _ in listing] == [(f, c) for f, c, _, _ in sent]
            half_digit = 0.5 * 10.0**-decimals + 1e-12
            for (_, _, lat, lon), item in zip(listing, stored, strict=True):
                assert item["x"] / 1e7 == pytest.approx(lat, abs=half_digit)
                assert item["y"] / 1e7 == pytest.approx(lon, abs=half_digit)

        # MAVProxy fetches the parameters on connect (FTP first: refused at once, so it falls
        # back to PARAM_REQUEST_LIST within a second instead of after ~10 s of FTP retries)
        vehicle.until(lambda: re.search(r"Received \d+ parameters", out()), 20, "params", mp)
        ftp = vehicle.tap.messages("up", "FILE_TRANSFER_PROTOCOL")
        naks = vehicle.tap.messages("down", "FILE_TRANSFER_PROTOCOL")
        assert ftp and all(m.payload[3] == 129 for m in naks) and len(naks) >= len(ftp) - 1
        mp.send("param set LOS_GAMMA 0.07")
        vehicle.until(
            lambda: vehicle.tap.find(
                "down", "PARAM_VALUE", lambda m: m.param_id == "LOS_GAMMA" and m.param_value > 0.06
            ),
            10,
            "PARAM_VALUE LOS_GAMMA 0.07",
            mp,
        )
        mp.send("param show LOS_GAMMA")
        vehicle.until(lambda: re.search(r"LOS_GAMMA\s+0\.0700", out()), 30, "param show", mp)

        mp.send("arm throttle")
        vehicle.until(lambda: "COMPONENT_ARM_DISARM: ACCEPTED" in out(), 10, "arming", mp)
        mp.send("mode auto")
        vehicle.until(lambda: "DO_SET_MODE: ACCEPTED" in out(), 10, "mode auto", mp)
        vehicle.until(vehicle.heartbeat_in_auto, 10, "a HEARTBEAT in AUTO, armed", mp)
        last = n - 1
        # a bound, not a speed: real time in a loaded machine's processes can fall behind
        vehicle.until(lambda: last in vehicle.reached(), 150, "the last waypoint", mp)
        reached = vehicle.reached()
        assert reached == sorted(set(reached)) and reached[0] <= 2, reached
        # after the end, MISSION_CURRENT stays on the last item (MAVProxy: "waypoint 31")
        vehicle.until(
            lambda: vehicle.tap.find(
                "down",
                "MISSION_CURRENT",
                lambda m: m.seq == last and m.mission_state == mavlink.MISSION_STATE_COMPLETE,
            ),
            5,
            "MISSION_CURRENT of the completed mission",
            mp,
        )

        mp.send("long MISSION_START")
        vehicle.until(lambda: "MISSION_START: ACCEPTED" in out(), 10, "MISSION_START", mp)
        mp.close_stdin()  # end of input: MAVProxy unloads its modules and exits
        mp.proc.wait(timeout=10)
    finally:
        mp.kill()
    assert not processes_in_group(mp.proc.pid)
    text = mp.output()
    assert "fence breach" not in text and "Unable to find parameter" not in text, text[-3000:]
    closest = vehicle.check_clean_stop(ned[-1])
    assert closest <= RADIUS_M, closest
    print(
        f"\nMAVProxy session {time.monotonic() - t0:.1f} s; reached {reached[0]}…{reached[-1]}; "
        f"closest {closest:.3f} m"
    )
    print("MAVProxy sent:", *vehicle.tap.summary("up"), sep="\n  ")


# -- MAVSDK ----------------------------------------------------------------------------------
def mavsdk_items(mission: list[tuple[int, int]]) -> list[dict[str, Any]]:
    """MissionItem fields as a MAVSDK user fills them in (param4 NaN: yaw unchanged)."""
    return [
        {
            "seq": i,
            "frame": mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            "command": mavlink.MAV_CMD_NAV_WAYPOINT,
            "current": 1 if i == 0 else 0,
            "autocontinue": 1,
            "param1": 0.0,
            "param2": RADIUS_M,
            "param3": 0.0,
            "param4": None,
            "x": lat,
            "y": lon,
            "z": 0.0,
            "mission_type": 0,
        }
        for i, (lat, lon) in enumerate(mission)
    ]


@pytest.mark.skipif(
    importlib.util.find_spec("mavsdk") is None,
    reason="MAVSDK is not installed (pip install mavsdk, part of the test extra)",
)
def test_mavsdk_mission_raw_uploads_starts_and_finishes(vehicle: Vehicle, tmp_path: Path) -> None:
    t0 = time.monotonic()
    ned, mission = vehicle.sine_mission()
    items = mavsdk_items(mission)
    (tmp_path / "mission.json").write_text(json.dumps(items))
    result_file = tmp_path / "result.json"
    client = Child(
        [
            sys.executable, "-m", "tests.integration.mavsdk_client",
            str(vehicle.gcs_port), str(tmp_path / "mission.json"), str(result_file),
        ],
        tmp_path / "mavsdk.out",
        cwd=REPO,
        env=quiet_env(tmp_path),
    )  # fmt: skip
    try:
        try:
            client.proc.wait(timeout=110)
        except subprocess.TimeoutExpired:
            pytest.fail("the MAVSDK session did not end:\n" + client.output()[-3000:])
    finally:
        client.kill()
    assert not processes_in_group(client.proc.pid)  # MAVSDK 4 starts no mavsdk_server
    assert result_file.exists(), client.output()[-3000:]
    result = json.loads(result_file.read_text())
    assert result["error"] == "", (result, client.output()[-3000:])
    assert client.proc.returncode == 0

    # the round trip: downloaded exactly as uploaded (param2 as a float32)
    expected = [{**i, "param2": float32(RADIUS_M)} for i in items]
    assert result["downloaded"] == expected
    stored = vehicle.stored_items()
    assert [(i["frame"], i["current"], i["x"], i["y"]) for i in stored] == [
        (i["frame"], i["current"], i["x"], i["y"]) for i in items
    ]
    assert result["gamma_after"] == pytest.approx(0.07) and result["gamma_before"] != 0.07
    assert result["loop_hz"] == 50  # SCHED_LOOP_HZ, decoded bytewise
    # progress to the end, and still at the end afterwards
    assert result["final_progress"] == [len(items), len(items)]
    assert result["is_mission_finished"] is True
    currents = [c for _, c, _ in result["progress"]]
    assert currents[-1] == len(items) and currents == sorted(currents), result["progress"]

    # the vehicle's side: what MAVSDK sent, and what the vehicle did
    tap = vehicle.tap
    start = tap.find("up", "COMMAND_LONG", lambda m: m.command == mavlink.MAV_CMD_DO_SET_MODE)
    # PX4's auto/mission encoding; MAVSDK 4.1 sends param1 = CUSTOM_MODE_ENABLED only
    assert start is not None and (start.param1, start.param2, start.param3) == (1, 4, 4)
    assert tap.find("up", "COMMAND_LONG", lambda m: m.command == 400 and m.param1 == 1)
    assert tap.find("down", "AUTOPILOT_VERSION") is not None
    assert tap.find("up", "MISSION_REQUEST_INT") is not None  # the download
    assert vehicle.heartbeat_in_auto() is not None
    reached = vehicle.reached()
    assert reached[-1] == len(items) - 1 and reached == sorted(set(reached)), reached
    closest = vehicle.check_clean_stop(ned[-1])
    assert closest <= RADIUS_M, closest
    print(
        f"\nMAVSDK {result['mavsdk_version']} session {time.monotonic() - t0:.1f} s; "
        f"steps {result['steps']}; reached {reached[0]}…{reached[-1]}; closest {closest:.3f} m"
    )
    print("MAVSDK sent:", *tap.summary("up"), sep="\n  ")
