"""Estimators turn sensor frames into a ``NavState``.

``DirectFeedback`` takes the measurements as they come — the latest position fix and the
velocity over ground it carries, the compass heading and the gyro — with no filtering. It
is what "truth feedback" runs use (``EST_TYPE`` = 0): their ideal receiver gives an exact
fix and velocity every period, so the controller gets everything the EKF gives it —
position, heading, yaw rate and velocity — without the EKF's error. A receiver that gives
no velocity leaves it NaN, as the EKF does before its velocity is known.
"""

from __future__ import annotations

import math
from typing import Protocol

from firmware_py.angles import wrap_pi
from firmware_py.messages import NavState, SensorFrame


class Estimator(Protocol):
    def update(self, frame: SensorFrame, dt_s: float) -> NavState: ...

    def reset(self) -> None: ...


class DirectFeedback:
    """The latest fix (position and velocity, held until the next one), heading and gyro."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self._x_m = self._y_m = math.nan
        self._vn_mps = self._ve_mps = math.nan

    def update(self, frame: SensorFrame, dt_s: float) -> NavState:
        fix = frame.fix
        if fix is not None and math.isfinite(fix.x_m) and math.isfinite(fix.y_m):
            self._x_m, self._y_m = fix.x_m, fix.y_m
            self._vn_mps, self._ve_mps = fix.vn_mps, fix.ve_mps
        psi = frame.heading_rad
        valid = math.isfinite(self._x_m) and math.isfinite(psi)
        return NavState(
            time_usec=frame.time_usec,
            x_m=self._x_m,
            y_m=self._y_m,
            psi_rad=wrap_pi(psi) if math.isfinite(psi) else math.nan,
            r_radps=frame.gyro_z_radps,
            valid=valid,
            vn_mps=self._vn_mps,
            ve_mps=self._ve_mps,
        )
