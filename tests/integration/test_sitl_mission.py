"""The paper's mission flown end to end by the real processes over loopback.

dolphin-plant and dolphin-fw run as processes (Zenoh between them, MAVLink over UDP to a
pymavlink client that shares no code with the firmware); the client uploads the sinusoidal
mission from the vehicle's reported position, arms and starts it, and waits for the last
MISSION_ITEM_REACHED.
"""

from __future__ import annotations

import json
import math

import numpy as np

from sitl_plant.process import read_truth_log
from sitl_plant.scenario import Scenario
from tests.mavclient import GroundStation, mavlink, ned_to_latlon_e7, sine_waypoints

HOME = (47.397742, 8.545594, 488.0)  # the firmware's default HOME_* parameters
RADIUS_M = 0.3  # acceptance radius sent in param2


def fly_paper_mission(procs, gcs: GroundStation, timeout_s: float) -> list[tuple[float, float]]:
    gcs.wait_vehicle(timeout_s=30.0)
    pos = gcs.wait("LOCAL_POSITION_NED", 30.0)
    att = gcs.wait("ATTITUDE", 30.0)
    waypoints = sine_waypoints(pos.x, pos.y, att.yaw)
    items = [ned_to_latlon_e7(HOME, x, y) for x, y in waypoints]
    assert gcs.upload(items, RADIUS_M) == mavlink.MAV_MISSION_ACCEPTED
    assert gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    assert gcs.command(mavlink.MAV_CMD_MISSION_START, 0, 0) == mavlink.MAV_RESULT_ACCEPTED
    last = len(waypoints) - 1
    reached: list[int] = []
    deadline_msgs = gcs.wait(
        "MISSION_ITEM_REACHED",
        timeout_s,
        lambda m: reached.append(m.seq) is None and m.seq == last,
    )
    assert deadline_msgs.seq == last
    assert reached == sorted(set(reached)), reached  # in order, each once
    procs.check_alive()
    return waypoints


def test_lockstep_mission_to_the_last_waypoint(sitl) -> None:
    # Waypoints switch by circle of acceptance — MAVLink's meaning of param2 — and the
    # vehicle steers on ideal sensors, so "reached" can be checked against the truth.
    procs, gcs = sitl.start(
        "lockstep",
        scenario=Scenario(ideal_sensors=True),
        fw_params={"WP_SWITCH": 1, "EST_TYPE": 0},
    )
    waypoints = fly_paper_mission(procs, gcs, timeout_s=120.0)
    codes = procs.stop()
    assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}, (
        procs.log_tail("dolphin-plant"),
        procs.log_tail("dolphin-fw"),
    )
    cfg = procs.config
    truth = read_truth_log(cfg.truth_log)
    plant = json.loads(cfg.plant_stats.read_text())
    fw = json.loads(cfg.fw_stats.read_text())
    # the true position when the firmware declared the last waypoint reached
    at_completion = truth[truth[:, 0] == fw["mission_completed_usec"]][0]
    last = np.array(waypoints[-1])
    closest = float(np.hypot(at_completion[1] - last[0], at_completion[2] - last[1]))
    assert closest <= RADIUS_M + 0.01, closest  # the estimate is the truth rounded to 1e-7°
    assert plant["mode"] == "lockstep" and plant["error"] == ""
    # a firmware paused past resend_s (a loaded machine) answers the resend late: no loss
    assert plant["frames_dropped"] == 0
    c = plant["counters"]
    assert c["answers_late"] <= c["resends"] + c["startup_resends"]
    assert fw["frames"]["missed"] == 0 and fw["frames"]["out_of_order"] == 0
    assert fw["frames_dropped"] == 0 and fw["gcs_handler_errors"] == 0
    assert fw["zenoh"]["overflowed"] == 0 and c["link_overflowed"] == 0  # reported, none
    assert fw["frames"]["ticks"] == plant["counters"]["answers"]
    print(
        f"lockstep: {plant['sim_s']:.1f} s simulated at ×{plant['rtf']:.1f}, "
        f"{closest:.3f} m from the last waypoint when it was reached"
    )


def test_realtime_mission_with_a_speedup_reports_loop_statistics(sitl) -> None:
    procs, gcs = sitl.start("realtime", realtime=True, speedup=4.0)
    fly_paper_mission(procs, gcs, timeout_s=120.0)
    codes = procs.stop()
    assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}
    plant = json.loads(procs.config.plant_stats.read_text())
    fw = json.loads(procs.config.fw_stats.read_text())
    loop = fw["control_loop"]
    assert plant["mode"] == "realtime"
    assert loop["loops"] > 0 and math.isfinite(loop["period_us_p99"])
    # statistics, not a speed assertion: the machine is shared
    print(
        f"real time ×4: plant period p99 {plant['period_us_p99']:.0f} µs, "
        f"overruns {plant['overruns']}, missed answers {plant['counters']['missed']}; "
        f"firmware period p50/p99 {loop['period_us_p50']:.0f}/{loop['period_us_p99']:.0f} µs, "
        f"long loops {loop['long_loops']}, stale ticks {fw['frames']['stale_ticks']}"
    )
