"""Depth (issue 25): the pressure → depth law, the depth filter (gating, NaN and
out-of-range readings, the fault rules), the depth controller's signs and limits, the depth
fence, DEPTH_HOLD and the depth failsafes — all on the sensor clock, frame by frame."""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_py.config import new_param_store
from firmware_py.controller import Controller
from firmware_py.depth import (
    DepthControlConfig,
    DepthController,
    DepthFence,
    DepthFilter,
    DepthFilterConfig,
    PressureConfig,
    depth_from_pressure,
)
from firmware_py.guidance.path import WaypointPath
from firmware_py.messages import PositionFix, SensorFrame
from firmware_py.modes import ModeId
from firmware_py.tick_types import FailsafeKind

DT_US = 20_000
RHO_G_HPA_PER_M = 998.2 * 9.80665 / 100.0  # fresh water: 97.9 hPa per metre


def pressure_at(depth_m: float) -> float:
    return 1013.25 + RHO_G_HPA_PER_M * depth_m


def test_depth_from_pressure_is_the_hydrostatic_law_and_refuses_nonsense() -> None:
    cfg = PressureConfig()
    assert depth_from_pressure(pressure_at(0.30), cfg) == pytest.approx(0.30, abs=1e-12)
    assert depth_from_pressure(1013.25, cfg) == 0.0
    for bad in (math.nan, math.inf, -5.0, 0.0, 30_001.0):
        assert math.isnan(depth_from_pressure(bad, cfg))


def run_filter(
    filt: DepthFilter, depths: list[float], dt: float = 0.04, sigma_hpa: float = 0.2
) -> None:
    rng = np.random.default_rng(3)
    for d in depths:
        filt.update(pressure_at(d) + sigma_hpa * float(rng.standard_normal()), dt)


def test_the_filter_tracks_a_descent_and_estimates_its_speed() -> None:
    # Given readings of a steady 0.05 m/s descent at 25 Hz with the Bar30's 0.2 mbar noise
    filt = DepthFilter()
    rng = np.random.default_rng(3)
    speeds = []
    for k in range(250):
        p = pressure_at(0.05 + 0.05 * k * 0.04) + 0.2 * float(rng.standard_normal())
        speeds.append(filt.update(p, 0.04).w_mps)
    est = filt.estimate()
    # then depth within a few mm, and the vertical speed right on average (its σ ≈ 7 mm/s
    # at DPT_Q_ACC 0.045: the filter lets the speed change as fast as the body's own)
    assert est.valid and est.depth_m == pytest.approx(0.05 + 0.05 * 249 * 0.04, abs=0.005)
    assert np.mean(speeds[-150:]) == pytest.approx(0.05, abs=0.003)
    assert np.std(speeds[-150:]) < 0.012
    assert filt.accepted == 250 and filt.rejected == 0


def test_nan_and_out_of_range_pressure_is_counted_and_ignored() -> None:
    filt, twin = DepthFilter(), DepthFilter()
    run_filter(filt, [0.2] * 50)
    run_filter(twin, [0.2] * 50)
    for bad in (math.nan, math.inf, -1.0, 1e6):
        filt.update(bad, 0.04)
        twin.update(math.nan, 0.04)  # frames without a reading
    # NaN means "no reading this frame" on the wire; the others are readings that are not:
    # counted, and the filter is where it would be had they not come
    assert filt.invalid == 3 and filt.accepted == 50 and twin.invalid == 0
    assert filt.estimate() == twin.estimate()


def test_an_outlier_is_rejected_by_the_gate() -> None:
    filt = DepthFilter()
    run_filter(filt, [0.2] * 50)
    filt.update(pressure_at(1.2), 0.04)  # a metre off: 500 σ
    assert filt.rejected == 1 and filt.estimate().depth_m == pytest.approx(0.2, abs=0.005)
    assert filt.last_ratio > 1.0


def test_a_silent_or_rejected_sensor_is_a_fault_after_the_reject_time() -> None:
    cfg = DepthFilterConfig(reject_timeout_s=1.0)
    silent, rejected = DepthFilter(cfg), DepthFilter(cfg)
    run_filter(silent, [0.2] * 25)
    run_filter(rejected, [0.2] * 25)
    for k in range(24):  # 0.96 s: not yet
        silent.update(math.nan, 0.04)
        rejected.update(pressure_at(2.0), 0.04)
        assert not silent.fault and not rejected.fault, k
    for _ in range(2):
        silent.update(math.nan, 0.04)
        rejected.update(pressure_at(2.0), 0.04)
    assert "silent" in silent.fault and "rejected" in rejected.fault
    assert not silent.estimate().valid
    run_filter(silent, [0.2] * 3)  # readings back: accepted, the fault clears
    assert not silent.fault and silent.estimate().valid


def test_the_depth_sigma_rule_is_a_fault() -> None:
    filt = DepthFilter(DepthFilterConfig(sigma_max_m=0.01, reject_timeout_s=60.0))
    run_filter(filt, [0.2] * 10)
    for _ in range(50):
        filt.update(math.nan, 0.04)
    assert "σ" in filt.fault


def test_the_depth_controller_pitches_up_when_too_deep_and_saturates() -> None:
    cfg = DepthControlConfig()
    ctl = DepthController()
    # too deep by 0.1 m, still: nose up (θ_d > 0), flippers leading edge up
    delta = ctl.step(0.2, 0.3, 0.0, 0.0, 0.02, cfg)
    assert ctl.pitch_command_rad == pytest.approx(cfg.kp_rad_per_m * 0.1) and delta > 0.0
    # too shallow and rising fast: nose down, at the limits
    delta = DepthController().step(0.3, 0.0, -1.0, 0.0, 0.02, cfg)
    assert delta == -cfg.flipper_max_rad
    # descending at the target: the vertical speed damps (nose up)
    assert DepthController().step(0.2, 0.2, 0.1, 0.0, 0.02, cfg) > 0.0
    # the inner loop: already pitched up as commanded → no flipper
    ctl = DepthController()
    theta = cfg.kp_rad_per_m * 0.1
    assert ctl.step(0.2, 0.3, 0.0, theta, 0.02, cfg) == pytest.approx(0.0, abs=1e-3)
    # no estimate: level
    assert DepthController().step(0.2, math.nan, 0.0, 0.0, 0.02, cfg) == 0.0


def test_the_integral_does_not_wind_up_while_saturated() -> None:
    cfg = DepthControlConfig()
    ctl = DepthController()
    for _ in range(5000):  # 100 s a metre too deep: θ_d saturated all along
        ctl.step(0.0, 1.0, 0.0, 0.0, 0.02, cfg)
    assert ctl.integral_m_s == 0.0
    ctl = DepthController()
    for _ in range(5000):  # 1 cm too deep: unsaturated, the integral grows to its bound
        ctl.step(0.0, 0.01, 0.0, 0.0, 0.02, cfg)
    assert cfg.ki_rad_per_m_s * ctl.integral_m_s == pytest.approx(0.1 * 0.01 * 100, rel=1e-6)


def test_the_depth_fence_refuses_the_floor_and_breaking_the_surface() -> None:
    fence = DepthFence()
    assert fence.refusal(0.0) == "" and fence.refusal(0.2) == "" and fence.refusal(0.38) == ""
    assert "FENCE_DPT_MAX" in fence.refusal(0.45)
    assert "break the surface" in fence.refusal(0.03)
    assert "above the surface" in fence.refusal(-0.1)
    assert "not a number" in fence.refusal(math.nan)
    with pytest.raises(ValueError):
        DepthFence(0.3, 0.2)


# -- the controller: DEPTH_HOLD and its failsafes --------------------------------------------
class Pool:
    """Frames of a vehicle at (5, 1) m heading north at a given depth, direct feedback."""

    def __init__(self, **params: float) -> None:
        store = new_param_store()
        assert store.set("EST_TYPE", 0).ok
        for name, value in params.items():
            assert store.set(name, value).ok, name
        self.ctrl = Controller(store)
        self.t_us = 0
        self.depth_m = 0.2

    def frames(self, seconds: float, pressure: float | None = None, w_mps: float = 0.0) -> None:
        for _ in range(round(seconds * 1e6 / DT_US)):
            self.depth_m += w_mps * DT_US * 1e-6
            p = pressure_at(self.depth_m) if pressure is None else pressure
            fix = PositionFix(self.t_us, 5.0, 1.0)
            frame = SensorFrame(self.t_us, 0.0, 0.0, fix, p, 20.0, 0.0, 0.0)
            self.ctrl.tick(frame)
            self.t_us += DT_US

    def fins(self) -> tuple[float, ...]:
        assert self.ctrl.last is not None
        return self.ctrl.last.joint_angles_rad[7:]


def holding() -> Pool:
    pool = Pool()
    pool.frames(0.5)
    assert pool.ctrl.arm() == "" and pool.ctrl.set_mode(ModeId.DEPTH_HOLD) == ""
    return pool


def test_depth_hold_takes_the_depth_it_is_at_and_keeps_the_heading() -> None:
    pool = holding()
    depth = pool.ctrl.depth
    assert depth.target_m == pytest.approx(0.2, abs=0.005)
    pool.frames(1.0)
    last = pool.ctrl.last
    assert last is not None and last.depth is not None
    assert last.mode == ModeId.DEPTH_HOLD and last.depth.target_m == depth.target_m
    assert last.heading_error_rad == 0.0  # swims on at the heading of entry (north)
    assert pool.fins()[0] == pool.fins()[1]  # the flippers move together


def test_a_commanded_depth_moves_the_dive_planes_and_the_fence_refuses_the_floor() -> None:
    pool = holding()
    assert pool.ctrl.command_depth(0.35) == ""  # deeper than it is: nose down
    pool.frames(0.2)
    assert pool.fins()[0] < 0.0 and pool.fins()[0] == pool.fins()[1]
    assert "FENCE_DPT_MAX" in pool.ctrl.command_depth(0.45)
    assert pool.ctrl.depth.target_m == 0.35


def test_depth_is_commanded_only_in_depth_hold_and_not_without_a_depth_sensor() -> None:
    pool = Pool()
    pool.frames(0.5, pressure=math.nan)  # no pressure sensor on this vehicle
    assert pool.ctrl.arm() == ""
    assert "DEPTH_HOLD" in pool.ctrl.command_depth(0.2)
    reason = pool.ctrl.set_mode(ModeId.DEPTH_HOLD)
    assert "depth sensor" in reason and pool.ctrl.modes.id == ModeId.HOLD


def test_the_fins_stay_at_trim_outside_depth_hold() -> None:
    pool = Pool()
    pool.frames(0.5)
    pool.ctrl.set_mission(WaypointPath(np.array([[5.0, 1.0], [12.0, 1.0]])))
    assert pool.ctrl.arm() == "" and pool.ctrl.start_mission() == ""
    pool.depth_m = 0.35
    pool.frames(2.0)
    assert pool.fins() == (0.0, 0.0)


def test_a_lost_depth_sensor_in_depth_hold_is_a_failsafe_that_surfaces() -> None:
    pool = holding()
    pool.frames(0.5)
    pool.frames(0.9, pressure=math.nan)  # silent for less than DPT_REJ_TIME: holding on
    assert pool.ctrl.modes.id == ModeId.DEPTH_HOLD
    pool.frames(0.2, pressure=math.nan)
    ctrl = pool.ctrl
    assert FailsafeKind.DEPTH in ctrl.failsafes and ctrl.modes.id == ModeId.FAILSAFE
    # the safe state: the gait stopped, every servo at trim (fins level): positive buoyancy
    assert ctrl.last is not None and ctrl.last.pwm_us == (1500,) * 9
    assert any("failsafe: depth" in text for _, text in ctrl.statustext)
    pool.frames(0.2)  # readings back: the failsafe clears, the operator recovers
    assert FailsafeKind.DEPTH not in ctrl.failsafes and ctrl.modes.id == ModeId.FAILSAFE
    assert ctrl.set_mode(ModeId.HOLD) == "" and ctrl.set_mode(ModeId.DEPTH_HOLD) == ""


def test_nan_pressure_in_depth_hold_is_ignored_until_the_reject_time() -> None:
    pool = holding()
    invalid = pool.ctrl.depth.filter.invalid
    pool.frames(0.5, pressure=-3.0)  # a broken reading each frame: counted, ignored
    assert pool.ctrl.depth.filter.invalid == invalid + 25
    assert pool.ctrl.modes.id == ModeId.DEPTH_HOLD
    pool.frames(0.6, pressure=-3.0)
    assert pool.ctrl.modes.id == ModeId.FAILSAFE


def test_deeper_than_the_depth_fence_stops_and_surfaces() -> None:
    pool = holding()
    ctrl = pool.ctrl
    pool.frames(1.7, w_mps=0.1)  # sinking at 0.1 m/s to 0.37 m: inside FENCE_DPT_MAX 0.38
    assert ctrl.failsafes == {} and ctrl.modes.id == ModeId.DEPTH_HOLD
    pool.frames(0.3, w_mps=0.1)  # and on, below it
    assert FailsafeKind.DEPTH_FENCE in ctrl.failsafes and ctrl.modes.id == ModeId.HOLD
    assert "refused" in ctrl.set_mode(ModeId.DEPTH_HOLD)
    pool.frames(1.0, w_mps=-0.1)  # floating up
    assert FailsafeKind.DEPTH_FENCE not in ctrl.failsafes
    assert ctrl.set_mode(ModeId.DEPTH_HOLD) == ""


def test_the_depth_hold_parameters_are_in_the_table() -> None:
    store = new_param_store()
    for name in ("DPT_NOISE", "DPT_GATE", "DPT_REJ_TIME", "DPT_KP", "FENCE_DPT_MAX"):
        assert name in store
    assert store["FENCE_DPT_MAX"] < 0.45  # inside the paper's pool


def test_a_3d_mission_flies_the_dive_planes_by_alos3d_and_needs_the_sensor() -> None:
    path = WaypointPath(np.array([[5.0, 1.0], [10.0, 1.0], [15.0, 1.0]]), depth_m=[0.1, 0.35, 0.1])
    pool = Pool()
    pool.frames(0.5, pressure=math.nan)
    pool.ctrl.set_mission(path)
    assert pool.ctrl.arm() == ""
    assert "depth sensor" in pool.ctrl.start_mission()  # no reading: refused
    pool.depth_m = 0.1
    pool.frames(0.2)
    assert pool.ctrl.start_mission() == ""
    pool.frames(0.2)
    last = pool.ctrl.last
    assert last is not None and last.depth is not None
    # at 0.1 m at the start of the dive: ALOS3D pitches down, the flippers lead edge down
    assert last.depth.target_m == pytest.approx(0.1, abs=1e-3)
    assert last.depth.pitch_command_rad == pytest.approx(-math.atan2(0.25, 5.0), abs=0.01)
    assert pool.fins()[0] < 0.0 and pool.fins()[0] == pool.fins()[1]
    # a flat mission in AUTO keeps the fins at trim (test_the_fins_stay_at_trim_outside…)
