"""The paper's mission flown end to end by the real processes over loopback.

dolphin-plant and dolphin-fw run as processes (Zenoh between them, MAVLink over UDP to a
pymavlink client that shares no code with the firmware); the client uploads the sinusoidal
mission from the vehicle's reported position, arms and starts it, and waits for the last
MISSION_ITEM_REACHED.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest

from sitl_plant.process import read_truth_log
from sitl_plant.scenario import Scenario
from tests.mavclient import GroundStation, mavlink, ned_to_latlon_e7, sine_waypoints

HOME = (47.397742, 8.545594, 488.0)  # the firmware's default HOME_* parameters
RADIUS_M = 0.3  # acceptance radius sent in param2


# The paper's mission takes about 80 simulated seconds: the plant runs twice that, then
# stops (SitlConfig.duration_s). The test waits on that simulated budget, however fast or
# busy the machine is; wall time only guards against a hang.
MISSION_BUDGET_S = 160.0
HANG_GUARD_S = 240.0


def start_paper_mission(gcs: GroundStation) -> list[tuple[float, float]]:
    """Upload the paper's mission from where the vehicle is, arm and start it."""
    gcs.wait_vehicle(timeout_s=30.0)
    pos = gcs.wait("LOCAL_POSITION_NED", 30.0)
    att = gcs.wait("ATTITUDE", 30.0)
    waypoints = sine_waypoints(pos.x, pos.y, att.yaw)
    items = [ned_to_latlon_e7(HOME, x, y) for x, y in waypoints]
    assert gcs.upload(items, RADIUS_M) == mavlink.MAV_MISSION_ACCEPTED
    assert gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    assert gcs.command(mavlink.MAV_CMD_MISSION_START, 0, 0) == mavlink.MAV_RESULT_ACCEPTED
    return waypoints


def fly_paper_mission(procs, gcs: GroundStation) -> list[tuple[float, float]]:
    """Start the mission and wait for the last MISSION_ITEM_REACHED — until the plant
    has run its simulated budget; a mission that has not ended by then fails, with what
    the plant and the firmware said about keeping time."""
    waypoints = start_paper_mission(gcs)
    last = len(waypoints) - 1
    reached: list[int] = []
    guard = time.monotonic() + HANG_GUARD_S
    while not (reached and reached[-1] == last):
        msg = gcs.recv(0.2)
        if msg is not None and msg.get_type() == "MISSION_ITEM_REACHED":
            reached.append(int(msg.seq))
        if procs.plant_finished() or time.monotonic() > guard:
            break
    if not (reached and reached[-1] == last):
        procs.stop()
        texts = [m.text for m in gcs.seen if m.get_type() == "STATUSTEXT"]
        pytest.fail(
            f"the mission did not end within {procs.config.duration_s:g} simulated s "
            f"(items reached {reached}); plant: {procs.config.plant_stats.read_text()[:600]}; "
            f"vehicle said: {texts[-8:]}"
        )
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
        duration_s=MISSION_BUDGET_S,
    )
    waypoints = fly_paper_mission(procs, gcs)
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


REALTIME_BUDGET_S = 30.0  # simulated seconds of the real-time run (7.5 s of wall at ×4)


def test_realtime_mission_with_a_speedup_reports_loop_statistics(sitl) -> None:
    # Real time is the point here: the loops' statistics on the wall clock, with the
    # mission flying. Its budget is simulated time (the plant stops itself after
    # REALTIME_BUDGET_S); whether the speed-up was kept is measured — the plant's pace, the
    # firmware's late periods — and said, by the vehicle and by the test, never assumed.
    # Flying the mission to its end is the lockstep test's job. On a machine that cannot
    # hold ×4 the plant waits for late answers (issue 28 item 3), so the vehicle flies on
    # each frame's own answer and reaches its waypoints, kept or not.
    procs, gcs = sitl.start("realtime", realtime=True, speedup=4.0, duration_s=REALTIME_BUDGET_S)
    start_paper_mission(gcs)
    reached: list[int] = []
    guard = time.monotonic() + HANG_GUARD_S
    while not procs.plant_finished() and time.monotonic() < guard:
        msg = gcs.recv(0.2)
        if msg is not None and msg.get_type() == "MISSION_ITEM_REACHED":
            reached.append(int(msg.seq))
    assert procs.plant_finished(), f"the plant did not run its {REALTIME_BUDGET_S:g} s"
    codes = procs.stop()
    assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}
    plant = json.loads(procs.config.plant_stats.read_text())
    fw = json.loads(procs.config.fw_stats.read_text())
    loop = fw["control_loop"]
    assert plant["mode"] == "realtime" and plant["steps"] == round(REALTIME_BUDGET_S / 0.02)
    assert plant["kept_up"] == (plant["pace"] >= 0.9 * 4.0)
    assert loop["loops"] > 0 and math.isfinite(loop["period_us_p99"])
    # what the vehicle said matches what it counted: a warning for every window it lost
    # (the last one may still have been on its way when the processes were stopped)
    warned = [m for m in gcs.seen if m.get_type() == "STATUSTEXT" and "not kept" in m.text]
    assert fw["pace_warnings"] - 1 <= len(warned) <= fw["pace_warnings"]
    kept = plant["kept_up"] and fw["pace_warnings"] == 0
    assert reached and reached == sorted(set(reached)), reached  # in order, none twice
    # statistics, not a speed assertion: the machine is shared
    print(
        f"real time ×4 {'kept' if kept else 'NOT KEPT (the machine is too busy)'}: plant "
        f"pace ×{plant['pace']:.2f}, period p99 {plant['period_us_p99']:.0f} µs, overruns "
        f"{plant['overruns']}, missed answers {plant['counters']['missed']}, waits for an "
        f"answer {plant['answer_waits']} ({plant['answer_wait_s']:.2f} s); firmware "
        f"period p50/p99 {loop['period_us_p50']:.0f}/{loop['period_us_p99']:.0f} µs, long "
        f"loops {loop['long_loops']} of {loop['loops']}, stale ticks "
        f"{fw['frames']['stale_ticks']}, {fw['pace_warnings']} pace warnings; items reached "
        f"{reached}"
    )
