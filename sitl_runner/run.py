"""One complete simulated run of a mission, as ``dolphin-sitl run`` does it.

Both ways of running share the ground-station half exactly (``fly_mission``): connect,
read the vehicle's position and heading, generate the paper's sinusoidal mission there
(or load a QGC WPL file), upload it with the mission protocol, arm, start.

* **Processes** (default): dolphin-plant and dolphin-fw in lockstep over Zenoh, the ground
  station on UDP. The plant starts paused at t = 0 and is released once the mission has
  started, so the mission starts at the same simulated time on every run.
* **In-process** (``--inprocess``): the same firmware and plant objects stepped by one
  loop, the ground station over an in-memory transport. Same bytes, same trajectory
  (tests/integration/test_transport_identity.py), no process start-up.

The tracking error follows DESIGN.md: true position to the desired polyline at every
control tick from mission start until the last waypoint (see ``metrics``).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from firmware_py.comms.geo import Home
from firmware_py.guidance.path import (
    DEFAULT_POINTS,
    PAPER_AMPLITUDE_M,
    PAPER_LENGTH_M,
    PAPER_PERIODS,
)
from groundstation.client import VehicleClient
from groundstation.link import UdpTransport, read_signing_key
from groundstation.metrics import tracking_figures
from groundstation.mission import Waypoint, mission_xy, read_wpl, sine_mission
from sitl_plant.scenario import Scenario, Window
from sitl_runner.inprocess import InMemoryTransport, InProcessSim
from sitl_runner.launcher import SitlConfig, SitlProcesses, free_udp_port

FloatArray = npt.NDArray[np.float64]
CONNECT_TIMEOUT_S = 30.0


@dataclass(frozen=True)
class RunSpec:
    """What one run is: controller configuration, feedback, world and mission."""

    guidance: str = "alos"  # "los" (eq. 8) or "alos" (eq. 11–12)
    lookahead_L: float = 1.75  # Δ in body lengths
    amp_control: bool = True  # eq. 15 on; False = maximum amplitude
    feedback: str = "ekf"  # "ekf" on noisy sensors, or "truth" (ideal sensors, no filter)
    seed: int = 0
    current_n_mps: tuple[float, float] = (0.0, 0.0)
    gps_dropouts_s: tuple[Window, ...] = ()
    gps_outliers_s: tuple[Window, ...] = ()
    mission_file: Path | None = None  # QGC WPL 110 instead of the sine path
    timeout_s: float = 200.0  # simulated seconds before the run counts as not completed
    # the paper's path (eq. 16); n is not given by the paper
    amplitude_m: float = PAPER_AMPLITUDE_M
    periods: float = float(PAPER_PERIODS)
    length_m: float = PAPER_LENGTH_M
    n_points: int = DEFAULT_POINTS
    params: tuple[tuple[str, float], ...] = ()  # further firmware parameters, NAME → value

    def __post_init__(self) -> None:
        if self.guidance not in ("los", "alos"):
            raise ValueError(f"guidance must be los or alos, got {self.guidance!r}")
        if self.feedback not in ("ekf", "truth"):
            raise ValueError(f"feedback must be ekf or truth, got {self.feedback!r}")
        if not (math.isfinite(self.lookahead_L) and self.lookahead_L > 0):
            raise ValueError(f"look-ahead must be positive, got {self.lookahead_L}")
        if not (math.isfinite(self.timeout_s) and self.timeout_s > 0):
            raise ValueError(f"timeout must be positive, got {self.timeout_s}")

    def firmware_params(self) -> dict[str, float]:
        return {
            "LOS_ADAPTIVE": 1.0 if self.guidance == "alos" else 0.0,
            "LOS_DELTA_L": self.lookahead_L,
            "MAP_AMP_CTRL": 1.0 if self.amp_control else 0.0,
            "EST_TYPE": 1.0 if self.feedback == "ekf" else 0.0,
            **dict(self.params),
        }

    def scenario(self) -> Scenario:
        return Scenario(
            loop_hz=int(dict(self.params).get("SCHED_LOOP_HZ", Scenario.loop_hz)),
            seed=self.seed,
            current_n_mps=self.current_n_mps,
            ideal_sensors=self.feedback == "truth",
            gps_dropouts_s=self.gps_dropouts_s,
            gps_outliers_s=self.gps_outliers_s,
        )

    def label(self) -> str:
        amp = "amp-control" if self.amp_control else "max-amplitude"
        return f"{self.guidance.upper()} {amp} Δ={self.lookahead_L:g}L {self.feedback}"


@dataclass
class RunResult:
    spec: RunSpec
    transport: str  # "inprocess" or "zenoh-lockstep"
    rmse_m: float
    mae_m: float
    max_error_m: float
    completed: bool  # the last waypoint was reached before the timeout
    sim_s: float  # simulated time of the whole run [s]
    mission_s: float  # mission start to its last waypoint (or to the timeout) [s]
    wall_s: float
    rtf: float  # simulated seconds per wall second
    est_rmse_m: float  # estimated vs true position over the same ticks
    overruns: int  # control loops that overran their period
    frames_dropped: int
    wall_contacts: int
    samples: int
    path_xy: FloatArray = field(repr=False)  # the desired path, NED [m]
    track_xy: FloatArray = field(repr=False)  # true positions over the mission, NED [m]

    def summary(self) -> dict[str, Any]:
        body = {k: v for k, v in asdict(self).items() if k not in ("path_xy", "track_xy")}
        spec = body.pop("spec")
        spec["mission_file"] = str(spec["mission_file"]) if spec["mission_file"] else None
        return {**body, "spec": spec}

    def to_json(self) -> str:
        return json.dumps(self.summary(), indent=1, default=float)


def mission_items(spec: RunSpec, client: VehicleClient, home: Home) -> list[Waypoint]:
    # Whatever the mission's source, wait for the firmware's estimate: arming needs it, and
    # in two processes the first sensor frame may come after the first heartbeat (item 12).
    x0, y0, heading = client.wait_pose(home, timeout_s=CONNECT_TIMEOUT_S)
    if spec.mission_file is not None:
        return read_wpl(spec.mission_file)
    return sine_mission(
        x0, y0, heading, home, spec.amplitude_m, spec.periods, spec.length_m, spec.n_points
    )


def fly_mission(spec: RunSpec, client: VehicleClient) -> tuple[FloatArray, int]:
    """Upload the mission and start it; the desired path (NED about the vehicle's home) and
    the seq of its last item."""
    client.wait_heartbeat(CONNECT_TIMEOUT_S)
    home = client.home_position(timeout_s=5.0)
    items = mission_items(spec, client, home)
    client.upload_mission(items)
    client.arm()
    client.start_mission()
    return mission_xy(items, home), len(items) - 1


def _result(
    spec: RunSpec,
    transport: str,
    path_xy: FloatArray,
    truth_t: npt.NDArray[np.int64],
    truth_xy: FloatArray,
    est_t: npt.NDArray[np.int64],
    est_xy: FloatArray,
    started_usec: int | None,
    completed_usec: int | None,
    sim_s: float,
    wall_s: float,
    overruns: int,
    frames_dropped: int,
    wall_contacts: int,
) -> RunResult:
    start = started_usec if started_usec is not None else int(truth_t[0])
    figures = tracking_figures(path_xy, truth_t, truth_xy, start, completed_usec, est_t, est_xy)
    end = completed_usec if completed_usec is not None else int(truth_t[-1])
    window = (truth_t >= start) & (truth_t <= end)
    return RunResult(
        spec=spec,
        transport=transport,
        rmse_m=figures.rmse_m,
        mae_m=figures.mae_m,
        max_error_m=figures.max_m,
        completed=completed_usec is not None,
        sim_s=sim_s,
        mission_s=(end - start) * 1e-6,
        wall_s=wall_s,
        rtf=sim_s / wall_s if wall_s > 0 else math.nan,
        est_rmse_m=figures.est_rmse_m,
        overruns=overruns,
        frames_dropped=frames_dropped,
        wall_contacts=wall_contacts,
        samples=figures.samples,
        path_xy=path_xy,
        track_xy=truth_xy[window],
    )


def run_inprocess(spec: RunSpec) -> RunResult:
    t0 = time.perf_counter()
    sim = InProcessSim(spec.scenario(), spec.firmware_params())
    sim.exchange()  # frame 0: the firmware sees the vehicle before the mission is made
    client = VehicleClient(InMemoryTransport(sim))
    path_xy, _ = fly_mission(spec, client)
    controller = sim.vehicle.controller
    period_s = sim.plant.config.control_period_s
    # As the plant process does with --duration: frames for t < timeout, none at it.
    while (
        controller.mission_completed_usec is None and sim.sim_s + period_s < spec.timeout_s - 1e-9
    ):
        sim.advance()
    wall_s = time.perf_counter() - t0
    arrays = sim.arrays()
    return _result(
        spec, "inprocess", path_xy,
        arrays["truth_t_usec"], arrays["truth_xy"], arrays["est_t_usec"], arrays["est_xy"],
        controller.mission_started_usec, controller.mission_completed_usec,
        sim.sim_s, wall_s, sim.vehicle.control.report().overruns,
        sim.vehicle.frames.dropped, sim.plant.state.wall_contacts,
    )  # fmt: skip


def run_end_s(completed_usec: int | None, plant_sim_s: float) -> float:
    """The simulated time a run ends [s]: its last waypoint's tick, as in-process; the plant
    goes on until the launcher, on the wall clock, sees the end and stops it, so its own
    clock is only the end of a run that timed out (issue 14, item 11)."""
    return completed_usec * 1e-6 if completed_usec is not None else plant_sim_s


def run_processes(
    spec: RunSpec,
    run_dir: Path,
    *,
    zenoh_router: str | None = None,
    zenoh_acl: bool = False,
    signing_key: Path | None = None,
) -> RunResult:
    """dolphin-plant and dolphin-fw in lockstep over Zenoh; returns when the last waypoint
    is reached or the simulated timeout has passed. ``zenoh_router``: both processes meet
    at that router; ``signing_key``: the firmware signs and the ground station too."""
    t0 = time.perf_counter()
    gcs_port = free_udp_port()
    config = SitlConfig(
        run_dir=run_dir,
        zenoh_port=0,  # a free one (SitlProcesses.start)
        gcs_url=f"udpout:127.0.0.1:{gcs_port}",
        scenario=spec.scenario(),
        fw_params=spec.firmware_params(),
        duration_s=spec.timeout_s,
        start_paused=True,
        zenoh_router=zenoh_router,
        zenoh_acl=zenoh_acl,
        signing_key=signing_key,
    )
    key = read_signing_key(signing_key) if signing_key is not None else None
    with (
        UdpTransport(f"udpin:127.0.0.1:{gcs_port}", signing_key=key) as link,
        SitlProcesses(config) as procs,
    ):
        client = VehicleClient(link)
        path_xy, last_seq = fly_mission(spec, client)
        procs.release()
        done = False
        while not done and not procs.plant_finished():
            procs.check_alive_firmware()
            msg = client.wait_message("MISSION_ITEM_REACHED", 0.5)
            done = msg is not None and int(msg.seq) == last_seq
        codes = procs.stop()
    wall_s = time.perf_counter() - t0
    if codes.get("dolphin-plant") not in (0, None) or codes.get("dolphin-fw") != 0:
        raise RuntimeError(f"a process failed: {codes}; logs in {run_dir}")
    fw = json.loads(config.fw_stats.read_text())
    plant = json.loads(config.plant_stats.read_text())
    truth = np.loadtxt(config.truth_log, delimiter=",", skiprows=1, ndmin=2)
    flight = np.genfromtxt(config.flight_log, delimiter=",", names=True)
    valid = flight["valid"] == 1
    return _result(
        spec, "zenoh-lockstep", path_xy,
        truth[:, 0].astype(np.int64), truth[:, 1:3],
        flight["time_usec"][valid].astype(np.int64),
        np.column_stack((flight["x_m"][valid], flight["y_m"][valid])),
        fw["mission_started_usec"], fw["mission_completed_usec"],
        run_end_s(fw["mission_completed_usec"], float(plant["sim_s"])), wall_s,
        int(fw["control_loop"]["overruns"]),
        int(plant["frames_dropped"]) + int(fw["frames_dropped"]), int(plant["wall_contacts"]),
    )  # fmt: skip
