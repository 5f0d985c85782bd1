"""The ground station against the real processes (dolphin-fw and dolphin-plant over Zenoh,
MAVLink over UDP on loopback): missions, refusals, parameters, and a whole flight driven by
the dolphin-gcs command — recorded, reported and plotted."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from groundstation.cli import main
from groundstation.client import MissionError, ParamError
from groundstation.mission import Waypoint, read_wpl
from tests.groundstation.conftest import CONNECT_TIMEOUT_S, PAUSED_BUDGET_S, SitlVehicle
from tests.support import wait_for


def test_mission_round_trip_and_refusals_keep_the_old_mission(sitl_vehicle: SitlVehicle) -> None:
    with sitl_vehicle.client() as c:
        home = c.home_position()
        mission = c.sine_mission_here(home, radius_m=0.3, timeout_s=CONNECT_TIMEOUT_S)
        t0 = time.perf_counter()
        c.upload_mission(mission)
        upload_s = time.perf_counter() - t0
        assert c.download_mission() == mission

        bad = list(mission)
        bad[7] = Waypoint(910_000_000, mission[7].lon_e7)  # latitude 91°
        with pytest.raises(MissionError) as err:
            c.upload_mission(bad)
        assert err.value.result_name == "MAV_MISSION_INVALID_PARAM5_X"
        assert "item 7" in err.value.reason
        assert c.download_mission() == mission

        with pytest.raises(MissionError) as err:
            c.upload_mission([mission[0]] * 1001)  # the vehicle holds 1000
        assert err.value.result_name == "MAV_MISSION_NO_SPACE"
        assert c.download_mission() == mission

        c.clear_mission()
        assert c.download_mission() == []
    sitl_vehicle.procs.check_alive()
    print(f"31-waypoint upload over UDP: {upload_s * 1000:.0f} ms")


def test_parameters(sitl_vehicle: SitlVehicle) -> None:
    with sitl_vehicle.client() as c:
        assert c.param_get("LOS_DELTA_L").value == pytest.approx(1.75)
        home_lat = c.param_get("HOME_LAT_DEG")
        assert (home_lat.value, home_lat.is_int) == (47, True)  # bytewise INT32
        assert c.param_set("LOS_DELTA_L", 2.0).value == 2.0
        assert c.param_set("WP_SWITCH", 1).value == 1
        assert c.param_get("WP_SWITCH").value == 1
        with pytest.raises(ParamError) as err:
            c.param_set("LOS_DELTA_L", 100.0)
        assert err.value.kept == 2.0 and "outside" in str(err.value)
        with pytest.raises(ParamError, match="unknown parameter"):
            c.param_get("NO_SUCH_PARAM")
        values = c.param_list()
        assert len(values) == values[0].count and values[0].name == "VEH_LENGTH"
        assert {v.name: v.value for v in values}["LOS_DELTA_L"] == 2.0


HANG_GUARD_S = 240.0  # wall seconds before a lockstep flight is taken for hung


@pytest.mark.timeout(300)
def test_a_flight_with_the_command(
    sitl_vehicle_paused: SitlVehicle, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The whole flight from the command line, in lockstep: the commands run while the
    plant holds t = 0, then ``record`` follows the mission to its end as fast as the CPU
    allows — bounded by the plant's simulated budget, not by a guess of wall time."""
    sitl_vehicle = sitl_vehicle_paused
    live = ["--connect", sitl_vehicle.url, "--timeout", str(CONNECT_TIMEOUT_S)]
    conn = ["--connect", sitl_vehicle.command_url, "--timeout", str(CONNECT_TIMEOUT_S)]
    log = tmp_path / "run.tlog"

    def gcs(*argv: str, code: int = 0, at: list[str] = conn) -> str:
        assert main([*argv, *at]) == code, capsys.readouterr()
        out = capsys.readouterr()
        return out.out + out.err

    assert "mode      STANDBY   armed no" in gcs("monitor", "--once", at=live)
    assert "refused (FAILED)" in gcs("start", code=1)  # disarmed
    assert "mission uploaded: 31 items" in gcs("upload", "--radius", "0.3", "--tlog", str(log))
    # the installed console script, as a user runs it
    wpl = tmp_path / "mission.waypoints"
    script = Path(sys.executable).parent / "dolphin-gcs"
    done = subprocess.run(
        [str(script), "download", str(wpl), *conn], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert len(read_wpl(wpl)) == 31
    assert "armed" in gcs("arm", "--tlog", str(log))
    assert "mission started" in gcs("start", "--tlog", str(log))
    assert "mode      AUTO   armed yes" in gcs("monitor", "--once", at=live)
    out_file = tmp_path / "record.out"
    with out_file.open("w") as out_handle:
        record = subprocess.Popen(
            [str(script), "record", str(log), "--append", "--until-complete", *live],
            stdout=out_handle, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
    try:
        wait_for(lambda: "recording to" in out_file.read_text() or record.poll() is not None,
                 60.0, "record to read the mission and parameters")  # fmt: skip
        sitl_vehicle.procs.release()  # now the simulated clock runs
        # A hang guard only: the budget that matters is the plant's simulated one.
        wait_for(
            lambda: record.poll() is not None or sitl_vehicle.procs.plant_finished(),
            HANG_GUARD_S,
            "the mission to end or the plant's simulated budget to run out",
        )
    finally:
        if record.poll() is None:
            record.terminate()
            record.wait(timeout=10)
    out = out_file.read_text()
    assert "mission complete" in out, (
        f"no mission complete within the plant's {PAUSED_BUDGET_S:g} simulated seconds "
        f"(plant: {sitl_vehicle.procs.log_tail('plant', 3)}):\n{out}"
    )

    assert main(["report", str(log), "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["completed"] is True and figures["mission_source"] == "uploaded"
    assert figures["start_event"] == "MAV_CMD_MISSION_START accepted"
    assert figures["samples"] >= 10 and 0.0 < figures["rmse_m"] < 1.0
    assert main(["plot", str(log), "-o", str(tmp_path / "run.png")]) == 0
    assert (tmp_path / "run.png").read_bytes()[:4] == b"\x89PNG"
    assert "disarmed" in gcs("disarm")
    sitl_vehicle.procs.check_alive()
    stats_codes = sitl_vehicle.procs.stop()
    assert stats_codes == {"dolphin-plant": 0, "dolphin-fw": 0}
    fw = json.loads(sitl_vehicle.procs.config.fw_stats.read_text())
    assert fw["gcs_handler_errors"] == 0 and fw["gcs_bad_packets"] == 0
    print(
        f"flight: RMSE {figures['rmse_m']:.3f} m, MAE {figures['mae_m']:.3f} m from "
        f"{figures['samples']} reported positions over {figures['duration_s']:.1f} s"
    )


LINK_LINE = re.compile(r"link\s+(\d+) received, (\d+) lost")


@pytest.mark.timeout(300)
def test_a_monitor_beside_a_burst_of_commands_loses_nothing(
    sitl_vehicle_paused: SitlVehicle, tmp_path: Path
) -> None:
    """``dolphin-gcs monitor`` runs on the vehicle's first output while one-shot commands
    (upload, download, param get/set, arm, mode, start, disarm) go to the second, each in a
    process of its own as a user runs them: the monitor sees every packet the vehicle sent
    — no gap in the sequence numbers — and a command pointed at the monitor's port is
    refused at once instead of taking its packets (issue 18)."""
    script = Path(sys.executable).parent / "dolphin-gcs"
    live = ["--connect", sitl_vehicle_paused.url, "--timeout", str(CONNECT_TIMEOUT_S)]
    conn = ["--connect", sitl_vehicle_paused.command_url, "--timeout", str(CONNECT_TIMEOUT_S)]
    out_file = tmp_path / "monitor.out"

    def link_lines() -> list[tuple[int, int]]:
        return [(int(a), int(b)) for a, b in LINK_LINE.findall(out_file.read_text())]

    def gcs(*argv: str, at: list[str] = conn) -> subprocess.CompletedProcess[str]:
        return subprocess.run([str(script), *argv, *at], capture_output=True, text=True,
                              timeout=120)  # fmt: skip

    with out_file.open("w") as handle:
        monitor = subprocess.Popen(
            [str(script), "monitor", "--rate", "5", *live], stdout=handle, stderr=subprocess.STDOUT
        )
    try:
        wait_for(lambda: link_lines() or monitor.poll() is not None, 60.0, "the monitor's view")
        taken = gcs("param", "get", "LOS_DELTA_L", at=live)  # on the monitor's port
        assert taken.returncode == 2 and "is taken by another program" in taken.stderr
        burst = [
            ("upload", "--radius", "0.3"),
            ("download", str(tmp_path / "m.waypoints")),
            ("param", "get", "LOS_DELTA_L", "WP_SWITCH"),
            ("param", "set", "LOS_DELTA_L", "2.0"),
            ("arm",),
            ("mode", "HOLD"),
            ("start",),
            ("param", "set", "LOS_DELTA_L", "1.75"),
            ("disarm",),
        ]
        for argv in burst * 2:
            done = gcs(*argv)
            assert done.returncode == 0, (argv, done.stdout, done.stderr)
        during = len(link_lines())
        wait_for(lambda: len(link_lines()) > during + 1, 30.0, "a view after the burst")
        assert monitor.poll() is None, out_file.read_text()
    finally:
        monitor.terminate()
        monitor.wait(timeout=10)
    received, lost = link_lines()[-1]
    print(f"monitor beside {2 * len(burst)} commands: {received} packets received, {lost} lost")
    assert received > 100 and lost == 0, out_file.read_text()[-2000:]
