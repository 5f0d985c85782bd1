"""The EKF in the closed loop, on the plant's own sensor models with fixed seeds: the
paper's mission steered on the estimate, with and without GPS faults."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pytest

from groundstation.client import VehicleClient
from groundstation.metrics import TrackingFigures, tracking_figures
from sitl_plant.scenario import Scenario
from sitl_runner.inprocess import InMemoryTransport, InProcessSim
from sitl_runner.run import RunSpec, fly_mission, run_inprocess

SPEC = RunSpec(seed=0, feedback="ekf", guidance="alos", amp_control=True)
GPS_SIGMA_M = 0.1  # per axis: a fix is 0.14 m from the truth, RMS


@dataclass
class Flight:
    sim: InProcessSim
    figures: TrackingFigures
    truth_xy: np.ndarray
    est_t_usec: np.ndarray
    est_error_m: np.ndarray  # |estimate − truth| at every tick

    def est_error_at(self, t_s: float) -> float:
        return float(self.est_error_m[np.searchsorted(self.est_t_usec, round(t_s * 1e6))])

    @property
    def completed(self) -> bool:
        return self.sim.vehicle.controller.mission_completed_usec is not None


def fly(scenario: Scenario) -> Flight:
    sim = InProcessSim(scenario, SPEC.firmware_params())
    sim.exchange()
    path = fly_mission(SPEC, VehicleClient(InMemoryTransport(sim))).path_xy
    ctrl = sim.vehicle.controller
    while ctrl.mission_completed_usec is None and sim.sim_s < SPEC.timeout_s:
        sim.advance()
    a = sim.arrays()
    row = {int(t): i for i, t in enumerate(a["truth_t_usec"])}
    truth_at_est = a["truth_xy"][[row[int(t)] for t in a["est_t_usec"]]]
    figures = tracking_figures(
        path, a["truth_t_usec"], a["truth_xy"], ctrl.mission_started_usec,
        ctrl.mission_completed_usec, a["est_t_usec"], a["est_xy"],
    )  # fmt: skip
    error = np.hypot(*(truth_at_est - a["est_xy"]).T)
    return Flight(sim, figures, a["truth_xy"], a["est_t_usec"], error)


@pytest.fixture(scope="module")
def nominal() -> Flight:
    return fly(SPEC.scenario())


def test_the_estimate_is_well_inside_the_gps_noise(nominal: Flight) -> None:
    assert nominal.completed
    print(f"estimate RMS error {nominal.figures.est_rmse_m:.4f} m (GPS {GPS_SIGMA_M} m/axis)")
    assert nominal.figures.est_rmse_m < 0.6 * GPS_SIGMA_M * np.sqrt(2)
    health = nominal.sim.vehicle.controller.estimator.health  # type: ignore[attr-defined]
    assert health.healthy and health.psi_sigma_rad < np.radians(5)


def test_a_ten_second_dropout_is_dead_reckoned_and_the_filter_reconverges(
    nominal: Flight,
) -> None:
    flight = fly(replace(SPEC.scenario(), gps_dropouts_s=((30.0, 40.0),)))
    assert flight.completed  # kept following the path through the dropout
    before, end = flight.est_error_at(29.9), flight.est_error_at(39.99)
    after_5_fixes = flight.est_error_at(41.0)
    print(
        f"dropout 30–40 s: estimate error {before:.3f} m before, {end:.3f} m at its end, "
        f"{after_5_fixes:.3f} m five fixes later; tracking RMSE {flight.figures.rmse_m:.4f} m "
        f"(no dropout {nominal.figures.rmse_m:.4f} m)"
    )
    assert end > before  # dead reckoning drifts …
    assert end < 1.0  # … but stays useful
    assert after_5_fixes < 0.08  # back within the normal error after a few fixes
    # the drift is felt (~0.3 m at its end) but the mission stays within the paper's own
    # tracking error (ALOS, 0.089 m); relative to the tuned nominal (~0.03 m) it is ~2.5×
    assert flight.figures.rmse_m < 0.1


def test_outliers_are_rejected_and_barely_move_the_track(nominal: Flight) -> None:
    # 1 fix in 20 is an outlier (Poisson bursts of one fix, 3 m sigma)
    flight = fly(replace(SPEC.scenario(), gps_outlier_rate_hz=0.256))
    health = flight.sim.vehicle.controller.estimator.health  # type: ignore[attr-defined]
    n = min(len(flight.truth_xy), len(nominal.truth_xy))
    moved = np.hypot(*(flight.truth_xy[:n] - nominal.truth_xy[:n]).T)
    print(
        f"outliers: {health.gps.rejected} of {health.gps.accepted + health.gps.rejected} "
        f"fixes rejected; true track moved {np.sqrt(np.mean(moved**2)):.3f} m RMS, "
        f"{moved.max():.3f} m at most; estimate RMS error {flight.figures.est_rmse_m:.4f} m"
    )
    assert flight.completed and health.healthy
    assert health.gps.rejected >= 10
    # A rejected fix is a missing fix: the estimate differs by millimetres, and the closed
    # loop carries that difference along the mission as a few centimetres of track (with the
    # tuned gains, k = 4.7, a stiffer loop: 0.07 m RMS, 0.15 m at most).
    assert np.sqrt(np.mean(moved**2)) < 0.08 and moved.max() < 0.2
    assert flight.figures.est_rmse_m < 1.2 * nominal.figures.est_rmse_m


def test_ekf_feedback_is_not_much_worse_than_truth_feedback(nominal: Flight) -> None:
    truth = run_inprocess(replace(SPEC, feedback="truth"))
    print(f"tracking RMSE: EKF {nominal.figures.rmse_m:.4f} m, truth {truth.rmse_m:.4f} m")
    assert truth.completed and truth.est_rmse_m < 0.01  # ideal sensors, 1e-7° quantised
    assert nominal.figures.rmse_m < 1.3 * truth.rmse_m
