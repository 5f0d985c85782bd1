"""One episode: a mission flown on the in-process SITL, tick by tick.

The vehicle is the firmware's ``Vehicle`` with its ``Controller`` and the plant is
``sitl_plant``'s, stepped in lockstep by ``sitl_runner.inprocess.InProcessSim`` exactly as
``dolphin-sitl run --inprocess`` steps them. The mission is given as a ground station gives
it — through the MAVLink client over the in-memory link: wait for the vehicle, read home
and its pose, upload the path made there, arm, start — so an episode whose agent holds the
firmware's defaults flies the run ``run_inprocess`` flies, tick for tick
(tests/gym/test_envs.py). The environments read what the firmware knows from the
controller's last ``TickReport`` and its mission; the plant's truth is read only to score
(the tracking error of DESIGN.md) and to draw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

import vehicles
from firmware_py.controller import Controller
from firmware_py.guidance.los import GuidanceOutput
from firmware_py.modes import ModeId
from firmware_py.tick_types import TickReport
from groundstation.client import VehicleClient
from groundstation.metrics import distance_to_polyline
from groundstation.mission import mission_xy, waypoints_from_ned
from robodolphin_gym.missions import path_points
from sitl_runner.inprocess import InMemoryTransport, InProcessSim
from sitl_runner.run import CONNECT_TIMEOUT_S, RunSpec

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Outcome:
    """How an episode stands after a tick."""

    completed: bool  # the last waypoint was reached
    failsafe: str  # why the vehicle stopped following ("" while it follows or completed)

    @property
    def over(self) -> bool:
        return self.completed or bool(self.failsafe)


class Episode:
    """The mission of ``spec`` (controller, feedback, world, sensor seed) along a ``path``
    ("sine" | "random", ``robodolphin_gym.missions``; ``path_rng`` draws a random one)."""

    def __init__(self, spec: RunSpec, path: str, path_rng: np.random.Generator) -> None:
        self.sim = InProcessSim(spec.scenario(), spec.firmware_params())
        self.sim.exchange()  # frame 0: the vehicle knows where it is before the mission is made
        client = VehicleClient(InMemoryTransport(self.sim))
        client.wait_heartbeat(CONNECT_TIMEOUT_S)
        home = client.home_position(timeout_s=5.0)
        x0, y0, heading = client.wait_pose(home, timeout_s=CONNECT_TIMEOUT_S)
        body = vehicles.load(spec.vehicle).length_m  # the paths in this vehicle's lengths
        points = path_points(path, x0, y0, heading, path_rng, body_length_m=body)
        items = waypoints_from_ned(home, points)
        client.upload_mission(items)
        client.arm()
        client.start_mission()
        self.path_xy: FloatArray = mission_xy(items, home)  # the scored path, NED [m]
        self.controller: Controller = self.sim.vehicle.controller
        self.period_s = self.sim.plant.config.control_period_s
        self._error_sq_sum = 0.0
        self._samples = 0
        self.guidance: GuidanceOutput | None = None  # the last tick's that followed
        self.tick()  # the mission's first tick (AUTO from here on)

    def tick(self) -> float:
        """One control period: the plant steps, the firmware ticks on the new frame.
        Returns the tracking error [m] of the true position at this tick."""
        self.sim.advance()
        report = self.report
        if report.guidance is not None:
            self.guidance = report.guidance
        _, x, y, _ = self.sim.truth[-1]
        error = float(distance_to_polyline(self.path_xy, np.array([[x, y]]))[0])
        self._error_sq_sum += error * error
        self._samples += 1
        return error

    @property
    def report(self) -> TickReport:
        report = self.controller.last
        assert report is not None, "the vehicle has ticked"
        return report

    def outcome(self) -> Outcome:
        c = self.controller
        if c.mission_completed_usec is not None:
            return Outcome(True, "")
        if c.failsafes:
            return Outcome(False, c.failsafe_reason)
        if c.modes.id != ModeId.AUTO:
            return Outcome(False, f"left AUTO for {c.modes.id.name}")
        return Outcome(False, "")

    @property
    def mission_s(self) -> float:
        """Simulated time since the mission started [s]."""
        started = self.controller.mission_started_usec or 0
        return (self.report.time_usec - started) * 1e-6

    @property
    def rmse_m(self) -> float:
        """RMS tracking error [m] over the mission's ticks so far (DESIGN.md's, as
        ``run_inprocess`` reports it once the mission is over)."""
        return math.sqrt(self._error_sq_sum / self._samples) if self._samples else math.nan
