"""Ideal sensors against noisy ones, on the same seed (issue 28, item 1).

``truth`` feedback gives the controller what the EKF gives it — position, heading, yaw rate
and the velocity over ground — exactly: the ideal receiver's fix and velocity every period,
taken as they come (EST_TYPE 0). ``ideal`` puts the same ideal sensors through the EKF.

What holds on every configuration of the default grid (docs/tuning.md, "Truth feedback and
ideal sensors", has the full table and its command): the EKF flies better on ideal sensors
than on noisy ones (``ideal`` ≤ ``ekf``, 24 of 24 on seed 0). Truth feedback beats the EKF
in still water at maximum amplitude (6 of 6) and is worse elsewhere, for one reason that
``test_why_truth_feedback_loses_in_the_current`` measures: course feedback low-passes the
*angle* of the velocity it is given relative to the heading, and the head's true velocity
swings as far sideways as it goes forward within every tail beat (the head's recoil), so
the mean of that angle falls well short of the angle of the mean velocity — the drift of
the crab angle in a current is under-estimated and the steering is left with a steady
offset. The EKF's velocity state is nearly constant in the head frame (its process model),
so its angle does not swing and its mean is right. That is the controller's limitation
(the drift filter was tuned on the EKF), not the estimate's; a fix changes every EKF run.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from groundstation.client import VehicleClient
from sitl_runner.inprocess import InMemoryTransport, InProcessSim
from sitl_runner.run import FEEDBACKS, RunSpec, fly_mission, run_inprocess

CURRENT = (0.0, 0.05)
# (configuration, truth ≤ EKF?) — a representative subset of the 24 (the docs' table)
CASES = [
    (RunSpec(guidance="los", amp_control=False), True),  # truth 0.028 m, EKF 0.038 m
    (RunSpec(guidance="los", amp_control=True, current_n_mps=CURRENT), False),  # 0.158, 0.051
]


@pytest.mark.parametrize(("spec", "truth_holds"), CASES, ids=["los-max-still", "los-amp-current"])
def test_ideal_sensors_fly_no_worse_than_noisy_ones(spec: RunSpec, truth_holds: bool) -> None:
    ekf, truth, ideal = (run_inprocess(replace(spec, feedback=f)) for f in FEEDBACKS)
    print(f"\n{spec.label()}: EKF {ekf.rmse_m:.4f} m, truth {truth.rmse_m:.4f} m, "
          f"EKF on ideal sensors {ideal.rmse_m:.4f} m")  # fmt: skip
    assert ekf.completed and truth.completed and ideal.completed
    assert truth.est_rmse_m < 0.01  # the exact fix, quantised to 1e-7° on the wire
    assert ideal.est_rmse_m < 0.5 * ekf.est_rmse_m
    assert ideal.rmse_m <= ekf.rmse_m
    if truth_holds:
        assert truth.rmse_m <= ekf.rmse_m


def test_why_truth_feedback_loses_in_the_current() -> None:
    """The exception's mechanism, from the velocity each estimator hands the controller:
    the truth's angle swings so far that its mean is far from the mean velocity's angle;
    the EKF's does not."""

    def drift_angles(feedback: str) -> tuple[float, float, float]:
        spec = RunSpec(guidance="los", current_n_mps=CURRENT, feedback=feedback)
        sim = InProcessSim(spec.scenario(), spec.firmware_params())
        sim.exchange()
        fly_mission(spec, VehicleClient(InMemoryTransport(sim)))
        body: list[tuple[float, float]] = []
        while sim.sim_s < 60.0:
            sim.advance()
            report = sim.vehicle.controller.last
            assert report is not None
            nav = report.nav
            if sim.sim_s > 10.0 and math.isfinite(nav.vn_mps):  # under way
                c, s = math.cos(nav.psi_rad), math.sin(nav.psi_rad)
                body.append((nav.vn_mps * c + nav.ve_mps * s, -nav.vn_mps * s + nav.ve_mps * c))
        u, v = np.array(body).T  # head-frame surge and sway velocity [m/s]
        return float(np.mean(np.arctan2(v, u))), math.atan2(v.mean(), u.mean()), float(v.std())

    truth_mean_angle, truth_angle_of_mean, truth_sway = drift_angles("truth")
    ekf_mean_angle, ekf_angle_of_mean, ekf_sway = drift_angles("ekf")
    print(
        f"\ndrift: truth mean angle {truth_mean_angle:.3f} rad, angle of the mean "
        f"{truth_angle_of_mean:.3f} rad, sway σ {truth_sway:.3f} m/s; EKF {ekf_mean_angle:.3f}, "
        f"{ekf_angle_of_mean:.3f} rad, {ekf_sway:.3f} m/s"
    )
    assert truth_angle_of_mean > 0.1  # the current sets the vehicle east of its heading
    assert truth_sway > 3.0 * ekf_sway  # the head's recoil, which the EKF's model smooths out
    assert truth_mean_angle < 0.7 * truth_angle_of_mean  # the angle's mean falls short …
    assert ekf_mean_angle > 0.85 * ekf_angle_of_mean  # … the EKF's does not
