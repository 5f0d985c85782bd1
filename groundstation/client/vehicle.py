"""``VehicleClient``: one vehicle seen from the ground station, every protocol together."""

from __future__ import annotations

from firmware_py.comms.geo import Home
from firmware_py.guidance.path import (
    DEFAULT_POINTS,
    PAPER_AMPLITUDE_M,
    PAPER_LENGTH_M,
    PAPER_PERIODS,
)
from groundstation.client.commands import CommandProtocol
from groundstation.client.missions import MissionProtocol
from groundstation.client.params import ParamProtocol
from groundstation.client.telemetry import TelemetryView
from groundstation.mission import Waypoint, sine_mission


class VehicleClient(MissionProtocol, ParamProtocol, CommandProtocol, TelemetryView):
    """One vehicle, seen from the ground station: the receive loop (``ClientCore``, whose
    parameters it takes), telemetry, commands, parameters and missions.
    """

    def sine_mission_here(
        self,
        home: Home,
        *,
        amplitude_m: float = PAPER_AMPLITUDE_M,
        periods: float = PAPER_PERIODS,
        length_m: float = PAPER_LENGTH_M,
        n_points: int = DEFAULT_POINTS,
        radius_m: float = 0.0,
        timeout_s: float = 5.0,
    ) -> list[Waypoint]:
        """The paper's mission from the vehicle's reported position and heading."""
        x0, y0, heading = self.wait_pose(home, timeout_s)
        return sine_mission(
            x0,
            y0,
            heading,
            home,
            amplitude_m=amplitude_m,
            periods=periods,
            length_m=length_m,
            n_points=n_points,
            radius_m=radius_m,
        )
