"""The control tick, closed around a trivial kinematic stand-in for the plant.

The stand-in reads the pulses back with the nominal servo of docs/interface.md: it swims at
a constant speed whenever the fluke moves and turns at a rate proportional to the mean yaw
joint angle (positive yaw offset → turn to starboard).
"""

import math

import numpy as np
import pytest

from firmware_py.controller import Controller
from firmware_py.guidance import WaypointPath
from firmware_py.messages import PositionFix, SensorFrame
from firmware_py.modes import ModeId

DT_US = 20_000
SPEED = 0.3  # [m/s]
TURN_GAIN = 1.0  # [rad/s per rad of mean yaw-joint angle]


class Unicycle:
    def __init__(self, x: float, y: float, psi: float) -> None:
        self.x, self.y, self.psi = x, y, psi
        self.t_us = 0
        self.last_fluke = 1500
        self.r = 0.0

    def frame(self) -> SensorFrame:
        fix = PositionFix(self.t_us, self.x, self.y)
        return SensorFrame(self.t_us, self.r, math.remainder(self.psi, 2 * math.pi), fix)

    def step(self, pwm: tuple[int, ...]) -> None:
        angles = np.radians((np.array(pwm) - 1500) / 10.0)
        swimming = pwm[6] != self.last_fluke
        self.last_fluke = pwm[6]
        r = self.r = TURN_GAIN * float(np.mean(angles[[0, 2, 3]]))
        u = SPEED if swimming else 0.0
        dt = DT_US * 1e-6
        self.psi += r * dt
        self.x += u * math.cos(self.psi) * dt
        self.y += u * math.sin(self.psi) * dt
        self.t_us += DT_US


def fly(ctrl: Controller, plant: Unicycle, seconds: float) -> list[tuple[float, float, float]]:
    track = []
    for _ in range(round(seconds * 1e6 / DT_US)):
        out = ctrl.tick(plant.frame())
        assert len(out.pwm_us) == 9 and out.time_usec == plant.t_us
        plant.step(out.pwm_us)
        track.append((plant.x, plant.y, plant.psi))
    return track


def open_water(ctrl: Controller) -> Controller:
    """The stand-in swims on an unbounded plane (its paths run along y = 0, the pool's west
    wall): no pool fence."""
    assert ctrl.params.set("FENCE_ENABLE", 0).ok
    return ctrl


def truth_feedback() -> Controller:
    ctrl = open_water(Controller())
    assert ctrl.params.set("EST_TYPE", 0).ok  # the stand-in's measurements are exact
    return ctrl


@pytest.mark.parametrize("estimator", [0, 1])
def test_tick_steers_onto_and_along_a_straight_path(estimator: int) -> None:
    # Given a vehicle 1 m to starboard of a northbound path, heading 30° further away
    ctrl = open_water(Controller())
    assert ctrl.params.set("EST_TYPE", estimator).ok
    ctrl.params.set("LOS_ADAPTIVE", 0)
    ctrl.set_mission(WaypointPath(np.array([[0.0, 0.0], [30.0, 0.0]])))
    plant = Unicycle(0.0, 1.0, math.radians(30))
    ctrl.tick(plant.frame())
    assert ctrl.arm() == "" and ctrl.start_mission() == ""
    # when it runs in AUTO for 40 s
    track = np.array(fly(ctrl, plant, 40.0))
    # then it turns toward the path first, reaches it and stays on it, heading north
    assert track[50, 2] < math.radians(30)  # turned to port within a second
    assert np.max(np.abs(track[-500:, 1])) < 0.05
    assert abs(math.remainder(track[-1, 2], 2 * math.pi)) < math.radians(3)
    assert ctrl.modes.id == ModeId.AUTO
    assert ctrl.last is not None and abs(ctrl.last.guidance.cross_track_m) < 0.05  # type: ignore[union-attr]


def test_mission_end_drops_to_hold_and_reports_every_waypoint() -> None:
    ctrl = truth_feedback()
    ctrl.set_mission(WaypointPath(np.array([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]])))
    plant = Unicycle(0.0, 0.0, 0.0)
    ctrl.tick(plant.frame())
    ctrl.arm()
    ctrl.start_mission()
    fly(ctrl, plant, 20.0)
    assert list(ctrl.reached) == [1, 2]
    assert ctrl.modes.id == ModeId.HOLD
    assert any("mission complete" in text for _, text in ctrl.statustext)


def test_standby_holds_every_channel_at_trim_and_refuses_auto() -> None:
    ctrl = truth_feedback()
    ctrl.set_mission(WaypointPath(np.array([[0.0, 0.0], [2.0, 0.0]])))
    plant = Unicycle(0.0, 0.0, 0.0)
    out = ctrl.tick(plant.frame())
    assert out.pwm_us == (1500,) * 9
    assert "arm first" in ctrl.set_mode(ModeId.AUTO)
    assert ctrl.modes.id == ModeId.STANDBY


def test_arming_needs_a_position_estimate() -> None:
    ctrl = Controller()
    ctrl.tick(SensorFrame(0, 0.0, 0.0, None))
    assert "estimate" in ctrl.arm()
    assert not ctrl.modes.armed


def test_failsafe_sends_servos_to_neutral() -> None:
    ctrl = truth_feedback()
    ctrl.set_mission(WaypointPath(np.array([[0.0, 0.0], [20.0, 0.0]])))
    plant = Unicycle(0.0, 0.3, 0.0)
    ctrl.tick(plant.frame())
    ctrl.arm()
    ctrl.start_mission()
    fly(ctrl, plant, 3.0)
    assert ctrl.last is not None and ctrl.last.pwm_us != (1500,) * 9
    ctrl.raise_failsafe("sensor stream lost")
    out = ctrl.tick(plant.frame())
    assert ctrl.modes.id == ModeId.FAILSAFE
    assert out.pwm_us == (1500,) * 9
    assert "recover" in ctrl.set_mode(ModeId.AUTO)


def test_clock_going_backwards_is_a_reset_not_a_negative_step() -> None:
    ctrl = Controller()
    ctrl.tick(SensorFrame(1_000_000, 0.0, 0.0, PositionFix(0, 0.0, 0.0)))
    ctrl.tick(SensorFrame(20_000, 0.0, 0.0, PositionFix(0, 0.0, 0.0)))
    assert ctrl.clock_resets == 1


def test_parameter_change_takes_effect_on_the_next_tick() -> None:
    ctrl = Controller()
    assert ctrl.config.guidance.lookahead_m == pytest.approx(1.75 * 0.758)
    assert ctrl.params.set("LOS_DELTA_L", 2.0).ok
    assert ctrl.config.guidance.lookahead_m == pytest.approx(2.0 * 0.758)


def test_truth_feedback_reports_the_fixs_velocity_and_steers_on_the_course() -> None:
    # EST_TYPE 0 (truth feedback) takes the fix as it comes, velocity over ground included,
    # so that course feedback (the default) and the preview see what the EKF would give
    from firmware_py.estimation import DirectFeedback

    est = DirectFeedback()
    nav = est.update(SensorFrame(0, 0.01, 0.2, PositionFix(0, 1.0, 2.0, 0.12, 0.05)), 0.0)
    assert (nav.x_m, nav.y_m, nav.psi_rad, nav.r_radps) == (1.0, 2.0, 0.2, 0.01)
    assert (nav.vn_mps, nav.ve_mps) == (0.12, 0.05) and nav.valid
    held = est.update(SensorFrame(20_000, 0.0, 0.2), 0.02)  # no fix: the last one is held
    assert (held.x_m, held.vn_mps, held.ve_mps) == (1.0, 0.12, 0.05)
    blind = est.update(SensorFrame(40_000, 0.0, 0.2, PositionFix(40_000, 1.1, 2.0)), 0.02)
    assert math.isnan(blind.vn_mps) and math.isnan(blind.ve_mps)  # a fix without velocity
    est.reset()
    assert not est.update(SensorFrame(60_000, 0.0, 0.2), 0.02).valid

    ctrl = Controller()
    assert ctrl.params.set("EST_TYPE", 0).ok and ctrl.config.steering.feedback == 1
    ctrl.set_mission(WaypointPath(np.array([[0.0, 0.0], [10.0, 0.0]])))
    ctrl.tick(SensorFrame(0, 0.0, 0.0, PositionFix(0, 0.5, 0.0, 0.2, 0.0)))
    assert ctrl.arm() == "" and ctrl.start_mission() == ""
    for k in range(1, 100):  # drifting east at 0.1 m/s while heading north
        ctrl.tick(SensorFrame(k * 20_000, 0.0, 0.0, PositionFix(k * 20_000, 0.5, 0.0, 0.2, 0.1)))
    assert ctrl.last is not None and ctrl.last.on_course
    # the course is east of the heading: the error turns the body west of the path's north
    assert ctrl.last.heading_error_rad < -0.2
