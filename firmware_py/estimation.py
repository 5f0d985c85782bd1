"""Estimators turn sensor frames into a ``NavState``.

``DirectFeedback`` takes the measurements as they come — the latest position fix, the
compass heading and the gyro — with no filtering; it is what "truth feedback" runs use
when the frames carry exact positions, and the stand-in until the EKF (its own module)
is selected.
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
    def __init__(self) -> None:
        self._x_m = math.nan
        self._y_m = math.nan

    def reset(self) -> None:
        self._x_m = self._y_m = math.nan

    def update(self, frame: SensorFrame, dt_s: float) -> NavState:
        if frame.fix is not None and math.isfinite(frame.fix.x_m) and math.isfinite(frame.fix.y_m):
            self._x_m, self._y_m = frame.fix.x_m, frame.fix.y_m
        psi = frame.heading_rad
        valid = math.isfinite(self._x_m) and math.isfinite(psi)
        return NavState(
            time_usec=frame.time_usec,
            x_m=self._x_m,
            y_m=self._y_m,
            psi_rad=wrap_pi(psi) if math.isfinite(psi) else math.nan,
            r_radps=frame.gyro_z_radps,
            valid=valid,
        )
