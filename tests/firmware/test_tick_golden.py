"""The control tick's numbers, pinned: a refactor of the controller or the EKF must not
change a single bit of what they compute.

A closed loop around a kinematic stand-in for the plant (pure integer and float arithmetic,
no numpy, no libm noise generator) with deterministic pseudo-noise on every sensor, a GPS
dropout and an outlier, runs the paper's mission for 40 s on the EKF and on direct feedback,
and a mission towards the pool's east wall, which the fence stops (HOLD, circling away).
Every tick's pulses, estimate, guidance output and heading error go, as ``repr`` text, into
one SHA-256 per run; the digests below were recorded before the tick and the EKF were split
into named stages (issue 16) and must stay as they are.

If a change of the controller's arithmetic is intended (a new law, a retuned default), the
digests change with it: print the new ones with ``python -m tests.firmware.test_tick_golden``
and say why in the commit. numpy's matrix products go through the machine's BLAS, so another
CPU family may round differently in the last bit; these digests are those of the project's
development machines.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest

from firmware_py.controller import Controller
from firmware_py.guidance.path import WaypointPath, sine_path
from firmware_py.messages import PositionFix, SensorFrame

DT_US = 20_000  # 50 Hz
FIX_EVERY = 10  # 5 Hz fixes
SECONDS = 45.0
SPEED_MPS = 0.3
TURN_GAIN = 1.0  # [rad/s per rad of mean yaw-joint angle]
DROPOUT_US = (12_000_000, 16_000_000)  # no fix in this window
OUTLIER_US = 20_000_000  # this fix is 3 m off

GOLDEN = {
    "ekf": "c41f18dd404c4c786f5694f43aa88422cfcee3cee35d3b0763cf42f6beea95d8",
    "direct": "cd993606a671e8f07a72ee29f675298cf15747c5808607429350d0ed29239401",
    "fence": "852b25339b445f03473e4afab9638f549c050f9e6ce4906ffa4d1f8ae523ae9f",
}


class Noise:
    """Uniform pseudo-noise in [−1, 1) from a 64-bit LCG (Knuth's MMIX constants): the same
    numbers on every machine and every Python."""

    def __init__(self, seed: int) -> None:
        self.state = seed

    def __call__(self) -> float:
        self.state = (6364136223846793005 * self.state + 1442695040888963407) % 2**64
        return (self.state >> 11) / 2**52 - 1.0


class StandIn:
    """Swims at a constant speed while the fluke moves, turns at a rate proportional to the
    mean yaw-joint angle read back from the pulses (10 µs per degree about 1500 µs)."""

    def __init__(self) -> None:
        self.x, self.y, self.psi, self.r = 1.0, 1.0, 0.0, 0.0
        self.t_us = 0
        self.last_fluke = 1500
        self.noise = Noise(16)

    def frame(self, tick: int) -> SensorFrame:
        n = self.noise
        gyro = self.r + 0.003 * n()
        heading = math.remainder(self.psi + 0.02 * n(), 2 * math.pi)
        fix = None
        in_dropout = DROPOUT_US[0] <= self.t_us < DROPOUT_US[1]
        if tick % FIX_EVERY == 0 and not in_dropout:
            off = 3.0 if self.t_us == OUTLIER_US else 0.0
            fix = PositionFix(self.t_us, self.x + off + 0.15 * n(), self.y + 0.15 * n())
        return SensorFrame(self.t_us, gyro, heading, fix)

    def step(self, pwm: tuple[int, ...]) -> None:
        yaw_deg = sum(pwm[j] - 1500 for j in (0, 2, 3)) / 30.0
        swimming = pwm[6] != self.last_fluke
        self.last_fluke = pwm[6]
        self.r = TURN_GAIN * math.radians(yaw_deg)
        u = SPEED_MPS if swimming else 0.0
        dt = DT_US * 1e-6
        self.psi += self.r * dt
        self.x += u * math.cos(self.psi) * dt
        self.y += u * math.sin(self.psi) * dt
        self.t_us += DT_US


def _text(value: object) -> str:
    if isinstance(value, float | np.floating):
        return repr(float(value))
    if isinstance(value, tuple | list | np.ndarray):
        return "[" + ",".join(_text(v) for v in value) + "]"
    return repr(value)


def fly(run: str) -> tuple[str, Controller]:
    """The digest of ``run`` ("ekf", "direct": the paper's mission; "fence": on the EKF,
    due east into the wall), and the controller after it."""
    ctrl = Controller()
    assert ctrl.params.set("EST_TYPE", 0 if run == "direct" else 1).ok
    if run == "fence":
        ctrl.set_mission(WaypointPath(np.array([[1.0, 1.0], [1.5, 6.0]])))
    else:
        ctrl.set_mission(WaypointPath(sine_path(0.5, 3, 10.0, 31, x0_m=1.0, y0_m=1.0)))
    plant = StandIn()
    digest = hashlib.sha256()
    for tick in range(round(SECONDS * 1e6 / DT_US)):
        if tick == 5:
            assert ctrl.arm() == "" and ctrl.start_mission() == ""
        out = ctrl.tick(plant.frame(tick))
        plant.step(out.pwm_us)
        last = ctrl.last
        assert last is not None
        nav, g = last.nav, last.guidance
        fields: list[object] = [
            out.time_usec, out.pwm_us, last.mode, last.heading_error_rad,
            nav.x_m, nav.y_m, nav.psi_rad, nav.r_radps, nav.vn_mps, nav.ve_mps, nav.valid,
            last.joint_angles_rad,
        ]  # fmt: skip
        if g is not None:
            fields += [g.course_rad, g.cross_track_m, g.along_track_m, g.segment, g.beta_hat_rad]
        digest.update((";".join(_text(f) for f in fields) + "\n").encode())
    return digest.hexdigest(), ctrl


@pytest.mark.parametrize("run", list(GOLDEN))
def test_the_tick_computes_what_it_computed_before(run: str) -> None:
    # Given the same frames, when the closed loop runs, then every tick is bit for bit the same
    digest, ctrl = fly(run)
    # (each run is a real one: the paper's mission completes, the EKF fuses and rejects
    # fixes, the fence stops the mission to the wall)
    if run == "fence":
        assert ctrl.failsafe_count == 1 and ctrl.mission_completed_usec is None
    else:
        assert ctrl.mission_completed_usec is not None and ctrl.failsafe_count == 0
    if run != "direct":
        health = ctrl.estimator.health  # type: ignore[attr-defined]
        assert health.gps.accepted > 50 and health.gps.rejected >= 1
    assert digest == GOLDEN[run]


if __name__ == "__main__":
    for name in GOLDEN:
        print(f'    "{name}": "{fly(name)[0]}",')
