"""Faults injected into the real processes (issue 7): the plant killed mid-mission and
restarted, and the estimator failing on the plant's own sensor stream. dolphin-plant and
dolphin-fw run on loopback, a pymavlink ground station (tests/mavclient.py) watches."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
from typing import Any

from sitl_plant.scenario import Scenario
from sitl_runner.launcher import SitlConfig, SitlProcesses, free_udp_port
from tests.mavclient import GroundStation, mavlink, ned_to_latlon_e7, sine_waypoints
from tests.support import wait_for

HOME = (47.397742, 8.545594, 488.0)
FAILSAFE_MODE = 9


def start(tmp_path: Any, name: str, **settings: Any) -> tuple[SitlProcesses, GroundStation]:
    port = free_udp_port()
    gcs = GroundStation(port)
    config = SitlConfig(
        run_dir=tmp_path / name,
        zenoh_port=0,  # a free one (SitlProcesses.start)
        gcs_urls=(f"udpout:127.0.0.1:{port}",),
        start_paused=True,
        **settings,
    )
    procs = SitlProcesses(config)
    procs.start()
    return procs, gcs


def start_mission(procs: SitlProcesses, gcs: GroundStation) -> None:
    """Upload the paper's mission where the vehicle is, arm, start, release the plant."""
    gcs.wait_vehicle(timeout_s=30.0)
    pos = gcs.wait("LOCAL_POSITION_NED", 30.0)
    items = [ned_to_latlon_e7(HOME, x, y) for x, y in sine_waypoints(pos.x, pos.y, 0.0, n=11)]
    assert gcs.upload(items, 0.3) == mavlink.MAV_MISSION_ACCEPTED
    assert gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    assert gcs.command(mavlink.MAV_CMD_MISSION_START, 0, 0) == mavlink.MAV_RESULT_ACCEPTED
    procs.release()


def statustext(gcs: GroundStation, prefix: str, timeout_s: float = 30.0) -> str:
    msg = gcs.wait("STATUSTEXT", timeout_s, lambda m: m.text.startswith(prefix))
    return str(msg.text)


def test_a_plant_restarted_mid_mission_is_detected_as_a_reset(tmp_path) -> None:
    procs, gcs = start(tmp_path, "restart", fw_params={"FS_SENSOR_TMO": 1.0})
    restarted = None
    try:
        start_mission(procs, gcs)
        gcs.wait("MISSION_CURRENT", 30.0, lambda m: m.seq >= 2)  # under way
        assert procs.plant is not None
        procs.plant.kill()  # kill -9 of dolphin-plant mid-mission
        procs.plant.wait(10)
        statustext(gcs, "failsafe: sensor stream lost", 30.0)  # lockstep: 10 s liveness
        gcs.wait("HEARTBEAT", 5.0, lambda m: m.custom_mode == FAILSAFE_MODE)
        # the plant comes back (its clock starts again at 0): a reset, not garbage
        config = dataclasses.replace(procs.config, start_paused=False, duration_s=4.0)
        with open(config.run_dir / "plant2.log", "wb") as log:
            restarted = subprocess.Popen(
                config.plant_command(),
                stdout=log,
                stderr=subprocess.STDOUT,
                env={**os.environ, "PYTHONUNBUFFERED": "1"},
            )
        statustext(gcs, "sensor clock went backwards: plant reset")
        statustext(gcs, "failsafe: plant restarted")
        statustext(gcs, "failsafe cleared: plant restarted")
        # and the vehicle stays stopped: nothing resumes a mission across a reset
        gcs.wait("HEARTBEAT", 5.0, lambda m: m.custom_mode == FAILSAFE_MODE)
        assert restarted.wait(60) == 0  # the new plant ran its 4 s: every frame answered
        procs.check_alive_firmware()
    finally:
        if restarted is not None and restarted.poll() is None:
            restarted.kill()
            restarted.wait()
        codes = procs.stop()
        gcs.close()
    assert codes["dolphin-fw"] == 0, procs.log_tail("dolphin-fw")
    fw = json.loads(procs.config.fw_stats.read_text())
    assert fw["clock_resets"] == 1 and fw["frames"]["resets"] == 1
    assert fw["mode"] == "FAILSAFE" and fw["gcs_handler_errors"] == 0
    plant = json.loads(procs.config.plant_stats.read_text())
    assert plant["steps"] == 200 and plant["frames_dropped"] == 0  # 4 s at 50 Hz


def test_a_diverging_estimator_is_a_failsafe_through_the_processes(tmp_path) -> None:
    # a GPS dropout from t = 1 s on: the position uncertainty passes EKF_POS_SMAX
    procs, gcs = start(
        tmp_path,
        "estimator",
        scenario=Scenario(gps_dropouts_s=((1.0, 60.0),)),
        fw_params={"EKF_POS_SMAX": 0.3},
        duration_s=20.0,
    )
    try:
        start_mission(procs, gcs)
        text = statustext(gcs, "failsafe: estimator")
        assert "position" in text or "sigma" in text
        gcs.wait("HEARTBEAT", 5.0, lambda m: m.custom_mode == FAILSAFE_MODE)
        wait_for(procs.plant_finished, 60.0, "the plant to finish its 20 s")
    finally:
        codes = procs.stop()
        gcs.close()
    assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}
    fw = json.loads(procs.config.fw_stats.read_text())
    assert "ESTIMATOR" in fw["failsafes"] and fw["mode"] == "FAILSAFE"
    assert fw["mission_completed_usec"] is None
