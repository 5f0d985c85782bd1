"""Failsafes (issue 7), each by injecting its fault into a vehicle on in-memory links:
sensor stream lost and back, ground station lost (each FS_GCS_ACT), the sensor clock going
back (plant restarted), the estimator's recovery, and the pool fence's geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_py.config import new_param_store
from firmware_py.controller import Controller
from firmware_py.failsafe import (
    Edge,
    FenceConfig,
    circle_heading_error,
    clear_course,
    fence_breach,
    fence_room,
    path_inside,
    turn_away_sign,
)
from firmware_py.guidance.path import WaypointPath
from firmware_py.messages import PositionFix, SensorFrame
from firmware_py.modes import ModeId
from firmware_py.tick_types import FailsafeKind
from tests.firmware.vehicle_bench import VehicleBench

NEUTRAL = (1500,) * 9


def swimming(**params: float) -> VehicleBench:
    """A vehicle at (5, 1) m heading north, in AUTO on a mission that stays in the pool."""
    bench = VehicleBench(**params)
    bench.frames(0.5)
    ctrl = bench.controller
    ctrl.set_mission(WaypointPath(np.array([[5.0, 1.0], [12.0, 1.0]])))
    assert ctrl.arm() == "" and ctrl.start_mission() == ""
    bench.frames(2.0)
    assert ctrl.modes.id == ModeId.AUTO and bench.last_pwm() != NEUTRAL
    return bench


def test_defaults_are_documented_and_do_not_stop_a_mission() -> None:
    store = new_param_store()
    assert (store["FS_SENSOR_TMO"], store["FS_SENSOR_RESUME"]) == (2.0, 0)
    assert (store["FS_GCS_TMO"], store["FS_GCS_ACT"]) == (5.0, 0)
    assert (store["FENCE_ENABLE"], store["FENCE_X_MAX"], store["FENCE_Y_MAX"]) == (1, 15.0, 2.0)
    bench = swimming()
    bench.frames(10.0)
    assert bench.controller.failsafes == {} and bench.controller.modes.id == ModeId.AUTO


# -- sensor stream -----------------------------------------------------------------------------
def test_a_silent_sensor_stream_is_a_failsafe_and_the_mission_is_not_resumed() -> None:
    bench = swimming()
    ctrl = bench.controller
    # the plant dies: frames stop, the wall clock goes on; in lockstep the wall-clock
    # liveness limit (10 s) applies, FS_SENSOR_TMO being on the sensor clock
    bench.link(9.9)
    assert ctrl.modes.id == ModeId.AUTO
    bench.link(0.3)
    assert ctrl.modes.id == ModeId.FAILSAFE
    assert any(t.startswith("failsafe: sensor stream lost") for t in bench.texts())
    bench.link(1.0)  # (HEARTBEAT is 1 Hz)
    assert bench.last("HEARTBEAT").system_status == 5  # MAV_STATE_CRITICAL
    # frames come back: the failsafe clears, the vehicle stays stopped, servos neutral
    bench.frames(1.0)
    assert ctrl.modes.id == ModeId.FAILSAFE and FailsafeKind.SENSOR not in ctrl.failsafes
    assert bench.last_pwm() == NEUTRAL
    texts = bench.texts()
    assert any(t.startswith("failsafe cleared: sensor stream lost") for t in texts)
    assert any("mission not resumed" in t for t in texts)
    # the operator recovers: FAILSAFE → HOLD → AUTO
    assert ctrl.set_mode(ModeId.HOLD) == "" and ctrl.set_mode(ModeId.AUTO) == ""


def test_a_lockstep_pause_on_the_wall_clock_is_not_a_sensor_failsafe() -> None:
    # Issue 14 item 7: the 2 s watchdog ran on the wall clock, so a paused or loaded
    # lockstep run tripped a failsafe and changed a "deterministic" trajectory.
    bench, again = swimming(), swimming()
    bench.link(5.0)  # the plant (or the machine) stalls for 5 s; no frame is missed
    bench.frames(2.0)
    again.frames(2.0)
    assert bench.controller.failsafes == {} and bench.controller.modes.id == ModeId.AUTO
    assert bench.servo_out[-100:] == again.servo_out[-100:]  # the same run


def test_in_lockstep_fs_sensor_tmo_is_on_the_sensor_clock() -> None:
    bench = swimming()
    bench.t_us += 2_500_000  # 2.5 s of simulated time without a frame, at once
    bench.frames(0.5)
    ctrl = bench.controller
    assert ctrl.modes.id == ModeId.FAILSAFE and FailsafeKind.SENSOR not in ctrl.failsafes
    assert any(t.startswith("failsafe: sensor stream lost (2.5 s") for t in bench.texts())


def test_fs_sensor_resume_continues_the_interrupted_mission() -> None:
    bench = swimming(FS_SENSOR_RESUME=1)
    segment = bench.controller.guidance_state.segment
    bench.link(10.5)
    assert bench.controller.modes.id == ModeId.FAILSAFE
    bench.frames(0.5)
    assert bench.controller.modes.id == ModeId.AUTO
    assert bench.controller.guidance_state.segment == segment  # resumed, not restarted
    assert any("mission resumed" in t for t in bench.texts())


def test_in_real_time_stale_frames_give_neutral_servos_and_no_estimator_failsafe() -> None:
    # The real-time loop ticks on the last frame when no new one comes; with the stream gone
    # the EKF would diverge on repeated frames, so it is reset and not fed until frames return.
    bench = VehicleBench(EST_TYPE=1)
    vehicle = bench.vehicle
    for _ in range(100):
        vehicle.on_sensor_payload_realtime(bench.payload(bench.t_us, 5.0, 1.0, 0.0))
        vehicle.tick_realtime(bench.t_us)
        bench.t_us += 20_000
        bench.link(0.02)
    ctrl = bench.controller
    ctrl.set_mission(WaypointPath(np.array([[5.0, 1.0], [12.0, 1.0]])))
    assert ctrl.arm() == "" and ctrl.start_mission() == ""
    for _ in range(150):  # 3 s of timer ticks, no new frame
        vehicle.tick_realtime(bench.t_us)
        bench.t_us += 20_000
        bench.link(0.02)
    assert ctrl.modes.id == ModeId.FAILSAFE
    assert set(ctrl.failsafes) == {FailsafeKind.SENSOR}
    assert bench.last_pwm() == NEUTRAL
    assert vehicle.frames.counters.stale_ticks >= 150


def test_no_sensor_failsafe_before_the_first_frame() -> None:
    bench = VehicleBench()
    bench.link(10.0)
    assert bench.controller.failsafes == {}


# -- ground station ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("action", "mode", "stays_active"),
    [(0, ModeId.AUTO, False), (1, ModeId.HOLD, True), (2, ModeId.FAILSAFE, True)],
)
def test_a_lost_ground_station_does_what_fs_gcs_act_says(
    action: int, mode: ModeId, stays_active: bool
) -> None:
    bench = swimming(FS_GCS_ACT=action, FS_GCS_TMO=1.0)
    bench.heartbeat()
    bench.frames(0.9)
    assert bench.controller.modes.id == ModeId.AUTO
    bench.frames(0.3)  # 1.2 s since the heartbeat
    ctrl = bench.controller
    assert ctrl.modes.id == mode
    assert any("GCS lost" in t for t in bench.texts())
    assert (FailsafeKind.GCS in ctrl.failsafes) is stays_active
    if stays_active:  # recovery is refused while it lasts
        assert "failsafe active" in ctrl.set_mode(ModeId.HOLD if action == 2 else ModeId.AUTO)
    bench.heartbeat()
    bench.frames(0.2)
    assert FailsafeKind.GCS not in ctrl.failsafes
    if action == 1:
        assert ctrl.set_mode(ModeId.AUTO) == ""


def test_no_gcs_failsafe_before_a_ground_station_was_seen() -> None:
    bench = swimming(FS_GCS_ACT=2, FS_GCS_TMO=1.0)
    bench.frames(5.0)
    assert bench.controller.modes.id == ModeId.AUTO and bench.controller.failsafes == {}


# -- plant restarted -----------------------------------------------------------------------------
def test_a_clock_going_back_is_a_plant_reset_failsafe_that_never_resumes() -> None:
    bench = swimming(FS_SENSOR_RESUME=1)
    ctrl = bench.controller
    bench.t_us = 0  # the plant restarts: its clock begins again at 0
    bench.frames(1.0, x_m=1.0, y_m=1.0)
    assert ctrl.modes.id == ModeId.FAILSAFE
    assert ctrl.clock_resets == 1 and bench.vehicle.frames.counters.resets == 1
    texts = bench.texts()
    assert "sensor clock went backwards: plant reset" in texts
    assert any(t.startswith("failsafe: plant restarted") for t in texts)
    # the reset failsafe clears once the estimate is valid again; the vehicle stays stopped
    assert any(t.startswith("failsafe cleared: plant restarted") for t in texts)
    assert ctrl.failsafes == {} and bench.last_pwm() == NEUTRAL
    assert bench.vehicle.stats()["clock_resets"] == 1


# -- estimator -----------------------------------------------------------------------------------
def test_a_diverged_estimator_is_a_failsafe_cleared_by_disarming() -> None:
    bench = swimming(EST_TYPE=1, EKF_REJ_TIME=0.5)
    ctrl = bench.controller
    bench.frames(1.0, x_m=9.0)  # every fix 4 m off the estimate: rejected, then diverged
    assert ctrl.modes.id == ModeId.FAILSAFE and FailsafeKind.ESTIMATOR in ctrl.failsafes
    assert any(t.startswith("failsafe: estimator") for t in bench.texts())
    assert "failsafe active" in ctrl.set_mode(ModeId.HOLD)
    assert ctrl.disarm() == ""  # the recovery: disarm resets the filter
    assert FailsafeKind.ESTIMATOR not in ctrl.failsafes
    bench.frames(1.0, x_m=9.0)
    assert ctrl.arm() == ""


# -- the fence -----------------------------------------------------------------------------------
POOL = FenceConfig()


@pytest.mark.parametrize(
    ("pose", "edge"),
    [
        # the position is the antenna's, 0.12 m behind the nose: 0.5 m of room to the edge
        ((14.38, 1.0, 0.0), Edge.NORTH),
        ((0.62, 1.0, math.pi), Edge.SOUTH),
        ((5.0, 1.38, math.pi / 2), Edge.EAST),
        ((5.0, 0.62, -math.pi / 2), Edge.WEST),
    ],
)
def test_heading_at_an_edge_within_a_turn_of_it_is_a_breach(
    pose: tuple[float, float, float], edge: Edge
) -> None:
    x, y, psi = pose
    v = 0.15
    breach = fence_breach(x, y, psi, v * math.cos(psi), v * math.sin(psi), POOL)
    assert breach is not None and breach.edge is edge
    assert "edge" in breach.describe()


def test_room_to_turn_is_not_a_breach() -> None:
    # a third of the pool away, heading at the east wall: room to turn
    assert fence_breach(5.0, 0.3, math.pi / 2, 0.0, 0.15, POOL) is None
    # swimming along a wall 0.2 m off it, or away from it, or stopped: none is a breach
    assert fence_breach(5.0, 1.8, 0.0, 0.15, 0.0, POOL) is None
    assert fence_breach(5.0, 1.8, -math.pi / 2, 0.0, -0.15, POOL) is None
    assert fence_breach(14.3, 1.0, math.pi, 0.0, 0.0, POOL) is None
    # off, or nothing to go on
    assert fence_breach(14.5, 1.0, 0.0, 0.15, 0.0, FenceConfig(enabled=False)) is None
    assert fence_breach(math.nan, 1.0, 0.0, 0.15, 0.0, POOL) is None


def test_the_room_needed_grows_with_the_angle_speed_and_look_ahead() -> None:
    def room(psi: float, speed: float, **cfg: float) -> float:
        r = fence_room(
            5.0, 1.0, psi, speed * math.cos(psi), speed * math.sin(psi), FenceConfig(**cfg)
        )
        assert r is not None and r.edge is Edge.EAST
        return r.room_m

    assert room(math.radians(80), 0.15) < room(math.radians(30), 0.15)
    assert room(math.radians(60), 0.3) < room(math.radians(60), 0.1)
    assert room(math.radians(60), 0.2, predict_s=2.0) < room(math.radians(60), 0.2)
    # head-on: 1 m away, less the nose (0.12 m ahead of the antenna), 1 s at 0.15 m/s, the
    # margin and a full turn
    assert room(math.pi / 2, 0.15) == pytest.approx(1.0 - 0.12 - 0.15 - 0.05 - 0.38)


def test_guidance_already_turning_away_is_not_a_breach() -> None:
    # 0.2 m off the east wall, heading toward it at 40°: a breach, unless the commanded
    # course turns away (as the paper's path does at its crests)
    args = (5.0, 1.8, math.radians(40), 0.12, 0.1, POOL)
    assert fence_breach(*args) is not None
    assert fence_breach(*args, course_rad=math.radians(-10)) is None


def test_without_a_velocity_the_heading_is_the_direction() -> None:
    assert fence_breach(14.5, 1.0, 0.0, math.nan, math.nan, POOL) is not None
    assert fence_breach(14.5, 1.0, math.pi, math.nan, math.nan, POOL) is None


def test_the_turn_is_away_from_the_edge() -> None:
    assert turn_away_sign(math.radians(80), Edge.EAST) == -1.0  # turn to port, toward north
    assert turn_away_sign(math.radians(100), Edge.EAST) == 1.0  # starboard, toward south
    assert turn_away_sign(math.radians(10), Edge.NORTH) == 1.0


def test_a_fence_that_leaves_no_room_is_refused() -> None:
    store = new_param_store()
    result = store.set("FENCE_MARGIN", 1.5)
    assert not result.ok and "no room" in result.reason
    assert not store.set("FENCE_Y_MAX", -1.0).ok


def test_a_breach_stops_the_mission_circles_and_refuses_auto_until_it_clears() -> None:
    ctrl = Controller()
    assert ctrl.params.set("EST_TYPE", 0).ok
    ctrl.set_mission(WaypointPath(np.array([[10.0, 1.0], [20.0, 1.0]])))
    ctrl.tick(SensorFrame(0, 0.0, 0.0, PositionFix(0, 13.5, 1.0)))
    assert ctrl.arm() == "" and ctrl.start_mission() == ""
    ctrl.tick(SensorFrame(20_000, 0.0, 0.0, PositionFix(20_000, 14.6, 1.0)))
    assert ctrl.modes.id == ModeId.HOLD
    assert any(t.startswith("failsafe: fence: north edge") for _, t in ctrl.statustext)
    assert "failsafe active: fence" in ctrl.set_mode(ModeId.AUTO)
    ctrl.tick(SensorFrame(40_000, 0.0, 0.0, PositionFix(40_000, 14.6, 1.0)))
    assert ctrl.last is not None and ctrl.last.mode == ModeId.HOLD
    # circling: the yaw joints bend to one side (HOLD without a breach would glide straight)
    for n in range(2, 40):
        ctrl.tick(SensorFrame(n * 20_000, 0.0, 0.0, PositionFix(n * 20_000, 14.6, 1.0)))
    assert ctrl.last is not None and abs(ctrl.last.joint_angles_rad[0]) > math.radians(5)
    # turned around (heading south): no edge ahead, AUTO may be asked for again
    ctrl.tick(SensorFrame(900_000, 0.0, math.pi, PositionFix(900_000, 14.6, 1.0)))
    assert FailsafeKind.FENCE not in ctrl.failsafes
    assert ctrl.set_mode(ModeId.AUTO) == ""


def test_hold_leaves_a_wall_before_it_circles() -> None:
    right = 0.5 * math.pi
    # one body length (0.758 m) inside every edge: a right angle the circling way
    assert circle_heading_error(7.5, 1.0, 0.3, -1.0, POOL) == -right
    assert circle_heading_error(7.5, 1.0, 0.3, 1.0, POOL) == right
    # 0.4 m off the east wall, turning to port: steer 15° off parallel, away from the wall
    assert circle_heading_error(7.5, 1.6, math.radians(60), -1.0, POOL) == pytest.approx(
        math.radians(-15 - 60)
    )
    # on that course already: no error; and turning to starboard the course is south-west
    assert circle_heading_error(7.5, 1.6, math.radians(-15), -1.0, POOL) == pytest.approx(0.0)
    assert circle_heading_error(7.5, 1.6, math.radians(195), 1.0, POOL) == pytest.approx(0.0)
    # the error is never beyond a right angle, whatever the heading
    for deg in range(-180, 180, 15):
        e = circle_heading_error(7.5, 1.6, math.radians(deg), -1.0, POOL)
        assert -right <= e <= right
    # in a corner the course leaves along the diagonal (north-east corner → south-west)
    e = circle_heading_error(14.6, 1.6, math.radians(-135 - 75), 1.0, POOL)
    assert e == pytest.approx(0.0, abs=1e-9)
    # no fence: circle anywhere
    assert circle_heading_error(7.5, 1.9, 0.0, 1.0, FenceConfig(enabled=False)) == right


def test_the_path_ahead_is_inside_when_every_segment_end_within_reach_is() -> None:
    # the paper's kind of path, along the pool: inside; a waypoint beyond the north wall
    # (15 m) is outside once it is the active segment's end or within reach of it
    along_pool = WaypointPath(np.array([[1.0, 1.0], [5.0, 1.8], [9.0, 0.2], [13.0, 1.0]]))
    assert path_inside(along_pool, 0, 1.0, 1.3, POOL)
    out = WaypointPath(np.array([[9.0, 1.0], [12.0, 1.0], [14.0, 1.0], [30.0, 1.0]]))
    assert path_inside(out, 0, 1.8, 1.3, POOL)  # ends at 12 and 14 m; 14 → 30 is 3.2 m on
    assert path_inside(out, 1, 0.0, 1.3, POOL)  # 14 → 30 begins 2 m on: beyond reach
    assert not path_inside(out, 1, 1.0, 1.3, POOL)  # … and 1 m on: within it
    assert not path_inside(out, 2, 0.0, 0.1, POOL)  # the active segment ends beyond the wall
    # the whole segment counts, however short the reach (the box is convex)
    assert not path_inside(WaypointPath(np.array([[3.0, 1.0], [3.0, 12.0]])), 0, 0.0, 0.0, POOL)


def test_steering_clear_leaves_the_edge_at_least_at_the_escape_angle() -> None:
    east = Edge.EAST
    # toward the east wall, or along it: 15° off parallel, away from it, the mission's way
    assert clear_course(math.radians(30), east) == pytest.approx(math.radians(-15))
    assert clear_course(0.0, east) == pytest.approx(math.radians(-15))
    assert clear_course(math.radians(160), east) == pytest.approx(math.radians(-165))
    # already leaving it by 15° or more: guidance's own course
    assert clear_course(math.radians(-20), east) == math.radians(-20)
    assert clear_course(math.radians(45), Edge.WEST) == math.radians(45)
    assert clear_course(0.0, Edge.WEST) == pytest.approx(math.radians(15))


def test_a_breach_on_a_mission_inside_the_fence_steers_clear_and_the_mission_goes_on() -> None:
    # the mission runs along the pool 0.05 m off the east wall; the vehicle, 0.12 m off it,
    # heads 40° into the wall: a breach, but the path ahead is inside — AUTO steers clear
    ctrl = Controller()
    assert ctrl.params.set("EST_TYPE", 0).ok
    ctrl.set_mission(WaypointPath(np.array([[2.0, 1.95], [12.0, 1.95]])))
    psi = math.radians(40)
    fix = PositionFix(0, 5.0, 1.88, 0.15 * math.cos(psi), 0.15 * math.sin(psi))
    ctrl.tick(SensorFrame(0, 0.0, psi, fix))
    assert ctrl.arm() == "" and ctrl.start_mission() == ""
    for k in range(1, 3):
        fix = PositionFix(k * 20_000, 5.0, 1.88, 0.15 * math.cos(psi), 0.15 * math.sin(psi))
        ctrl.tick(SensorFrame(k * 20_000, 0.0, psi, fix))
    assert ctrl.modes.id == ModeId.AUTO and ctrl.failsafe_count == 0
    assert ctrl.fence_clearances == 1
    assert any(t.startswith("fence: steering clear, east edge") for _, t in ctrl.statustext)
    report = ctrl.last
    assert report is not None and report.guidance is not None
    # steered 15° off parallel, away from the wall (guidance's own course was toward it)
    assert report.guidance.course_rad == pytest.approx(math.radians(-15))
    assert report.heading_error_rad < math.radians(-40)  # turning to port, away
    # swimming along the wall, away from it at 20°: guidance has its course back
    psi = math.radians(-20)
    for k in range(3, 150):  # (the beat-mean velocity turns away within 3 s)
        fix = PositionFix(k * 20_000, 5.0, 1.88, 0.15 * math.cos(psi), 0.15 * math.sin(psi))
        ctrl.tick(SensorFrame(k * 20_000, 0.0, psi, fix))
    assert any(t.startswith("fence: clear") for _, t in ctrl.statustext)
    assert ctrl.modes.id == ModeId.AUTO and ctrl.failsafe_count == 0
    report = ctrl.last
    assert report is not None and report.guidance is not None
    assert report.guidance.course_rad > 0.0  # guidance's own: back toward the path at 1.95 m


def test_a_failsafe_is_logged_with_its_time_and_reason() -> None:
    ctrl = Controller()
    assert ctrl.params.set("EST_TYPE", 0).ok
    ctrl.set_mission(WaypointPath(np.array([[10.0, 1.0], [20.0, 1.0]])))  # out of the pool
    ctrl.tick(SensorFrame(0, 0.0, 0.0, PositionFix(0, 13.5, 1.0)))
    assert ctrl.arm() == "" and ctrl.start_mission() == ""
    ctrl.tick(SensorFrame(20_000, 0.0, 0.0, PositionFix(20_000, 14.6, 1.0)))
    assert ctrl.modes.id == ModeId.HOLD and ctrl.fence_clearances == 0
    (event,) = ctrl.failsafe_log
    assert event.time_usec == 20_000 and event.kind is FailsafeKind.FENCE
    assert event.reason.startswith("fence: north edge")
