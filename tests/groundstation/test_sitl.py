"""The ground station against the real processes (dolphin-fw and dolphin-plant over Zenoh,
MAVLink over UDP on loopback): missions, refusals, parameters, and a whole flight driven by
the dolphin-gcs command — recorded, reported and plotted."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from groundstation.cli import main
from groundstation.client import MissionError, ParamError
from groundstation.mission import Waypoint, read_wpl
from tests.groundstation.conftest import CONNECT_TIMEOUT_S, SitlVehicle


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


def test_a_flight_with_the_command(
    sitl_vehicle_realtime: SitlVehicle, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sitl_vehicle = sitl_vehicle_realtime
    conn = ["--connect", sitl_vehicle.url, "--timeout", str(CONNECT_TIMEOUT_S)]
    log = tmp_path / "run.tlog"

    def gcs(*argv: str, code: int = 0) -> str:
        assert main([*argv, *conn]) == code, capsys.readouterr()
        out = capsys.readouterr()
        return out.out + out.err

    assert "mode      STANDBY   armed no" in gcs("monitor", "--once")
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
    assert "mode      AUTO   armed yes" in gcs("monitor", "--once")
    out = gcs("record", str(log), "--append", "--until-complete", "--duration", "90")
    assert "mission complete" in out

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
