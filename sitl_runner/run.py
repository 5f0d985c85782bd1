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
control tick from mission start until the last waypoint (see ``metrics``). With a run-up
(``--run-up S``) the mission begins with a straight lead-in of about S seconds of swimming
along the vehicle's heading, and the sine path starts where it ends: the error is then
measured on the sine path from the moment the vehicle reaches its origin, so that the robot
meets the first bend at speed. Every run reports its RMSE over the whole (scored) mission
and after the path's first sine period, where a start from rest dominates.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

import vehicles
from firmware_py.comms.geo import Home
from firmware_py.frame import Frame
from firmware_py.guidance.path import DEFAULT_POINTS, PAPER_PERIODS, paper_path_for
from firmware_py.learned.mlp import load_policy
from firmware_py.param_table import paper_settings
from groundstation.client import VehicleClient
from groundstation.link import UdpTransport, read_signing_key
from groundstation.metrics import distance_to_polyline, tracking_figures
from groundstation.mission import Waypoint, mission_xy, read_wpl, sine_mission
from sitl_plant.rigid_body import SIX_DOF
from sitl_plant.scenario import Scenario, Window
from sitl_runner.inprocess import InMemoryTransport, InProcessSim
from sitl_runner.launcher import SitlConfig, SitlProcesses, free_udp_port

FloatArray = npt.NDArray[np.float64]
CONNECT_TIMEOUT_S = 30.0
# The lead-in is this long per second of run-up [m/s]: the full plant's straight speed at the
# paper's gait (docs/validation.md), so that S seconds of run-up are about S seconds.
RUN_UP_SPEED_MPS = 0.23
STEER_ON = ("heading", "course")  # LOS_FEEDBACK 0 (the paper), 1
AMP_MODES = ("paper", "preview")  # MAP_AMP_MODE 0 (the paper), 1
# What the controller steers on (docs/tuning.md, "Truth feedback and ideal sensors"):
#   ekf   the EKF on the plant's noisy sensors (EST_TYPE 1)
#   truth ideal sensors — an exact fix and velocity over ground every period, exact compass
#         and gyro — taken as they come (EST_TYPE 0): the true state, no filter
#   ideal the same ideal sensors through the EKF: what the sensors' noise costs, alone
FEEDBACKS = ("ekf", "truth", "ideal")


def paper_steering(frame: Frame) -> tuple[str, str, tuple[tuple[str, float], ...]]:
    """The paper's controller as a run takes it (``--paper-settings``): what it steers on
    (heading), what amplitude control takes (eq. 15 on the heading error now) and the rest
    of firmware_py.param_table's PAPER_SETTINGS as parameters (k, X on the vehicle's own
    steering joints, b, R)."""
    paper = paper_settings(frame)
    steer_on = STEER_ON[int(paper.pop("LOS_FEEDBACK"))]
    amp_mode = AMP_MODES[int(paper.pop("MAP_AMP_MODE"))]
    return steer_on, amp_mode, tuple(paper.items())


@dataclass(frozen=True)
class RunSpec:
    """What one run is: controller configuration, feedback, world and mission."""

    guidance: str = "alos"  # "los" (eq. 8) or "alos" (eq. 11–12)
    lookahead_L: float = 1.75  # Δ in body lengths
    amp_control: bool = True  # eq. 15 on; False = maximum amplitude
    feedback: str = "ekf"  # one of FEEDBACKS: "ekf" (noisy sensors), "truth", "ideal"
    seed: int = 0
    current_n_mps: tuple[float, float] = (0.0, 0.0)
    gps_dropouts_s: tuple[Window, ...] = ()
    gps_outliers_s: tuple[Window, ...] = ()
    mission_file: Path | None = None  # QGC WPL 110 instead of the sine path
    timeout_s: float = 200.0  # simulated seconds before the run counts as not completed
    # the paper's path (eq. 16; n is not given by the paper); amplitude and length None: the
    # paper's scaled to the vehicle's body length (the dolphin's: the paper's 0.5 m, 10 m)
    amplitude_m: float | None = None
    periods: float = float(PAPER_PERIODS)
    length_m: float | None = None
    n_points: int = DEFAULT_POINTS
    params: tuple[tuple[str, float], ...] = ()  # further firmware parameters, NAME → value
    plant_model: str = "full"  # the plant's rigid-body model: "full" | "paper" (issue 12)
    steer_on: str = "course"  # LOS_FEEDBACK: "course" χ (the default) | "heading" ψ (the paper)
    amp_mode: str = "preview"  # MAP_AMP_MODE: the bend ahead | "paper" (the heading error now)
    run_up_s: float = 0.0  # seconds of straight swimming before the sine path's origin
    vehicle: str = vehicles.DEFAULT  # a shipped vehicle or a vehicle file (docs/vehicles.md)
    policy_file: Path | None = None  # the firmware's learned look-ahead (dolphin-fw --policy)

    def __post_init__(self) -> None:
        if self.guidance not in ("los", "alos"):
            raise ValueError(f"guidance must be los or alos, got {self.guidance!r}")
        if self.feedback not in FEEDBACKS:
            raise ValueError(f"feedback must be one of {FEEDBACKS}, got {self.feedback!r}")
        if not (math.isfinite(self.lookahead_L) and self.lookahead_L > 0):
            raise ValueError(f"look-ahead must be positive, got {self.lookahead_L}")
        if not (math.isfinite(self.timeout_s) and self.timeout_s > 0):
            raise ValueError(f"timeout must be positive, got {self.timeout_s}")
        if self.steer_on not in STEER_ON:
            raise ValueError(f"steer on must be one of {STEER_ON}, got {self.steer_on!r}")
        if self.amp_mode not in AMP_MODES:
            raise ValueError(f"amplitude mode must be one of {AMP_MODES}, got {self.amp_mode!r}")
        if not (math.isfinite(self.run_up_s) and 0.0 <= self.run_up_s <= 30.0):
            raise ValueError(f"run-up must be 0–30 s (the pool is 15 m), got {self.run_up_s}")
        if self.run_up_s > 0.0 and self.mission_file is not None:
            raise ValueError("a run-up leads into the generated sine path, not a mission file")

    def firmware_params(self) -> dict[str, float]:
        return {
            "LOS_ADAPTIVE": 1.0 if self.guidance == "alos" else 0.0,
            "LOS_DELTA_L": self.lookahead_L,
            "MAP_AMP_CTRL": 1.0 if self.amp_control else 0.0,
            "EST_TYPE": 0.0 if self.feedback == "truth" else 1.0,
            "LOS_FEEDBACK": float(STEER_ON.index(self.steer_on)),
            "MAP_AMP_MODE": float(AMP_MODES.index(self.amp_mode)),
            # a policy given is a policy flown (LOS_DELTA_MODE 2), unless params say otherwise
            **({"LOS_DELTA_MODE": 2.0} if self.policy_file is not None else {}),
            # a body that rolls and pitches needs a tilt-compensated compass (firmware_py/hil)
            **({"EKF_TILT": 1.0} if self.plant_model == SIX_DOF else {}),
            **dict(self.params),
        }

    def scenario(self) -> Scenario:
        return Scenario(
            loop_hz=int(rate) if (rate := dict(self.params).get("SCHED_LOOP_HZ")) else None,
            vehicle=self.vehicle,
            seed=self.seed,
            current_n_mps=self.current_n_mps,
            ideal_sensors=self.feedback != "ekf",
            gps_dropouts_s=self.gps_dropouts_s,
            gps_outliers_s=self.gps_outliers_s,
            plant_model=self.plant_model,
        )

    def path_m(self) -> tuple[float, float]:
        """The sine path's amplitude and length [m]: as given, or the paper's path in the
        vehicle's body lengths (firmware_py.guidance.path.paper_path_for)."""
        amplitude, length = paper_path_for(vehicles.load(self.vehicle).length_m)
        return (
            amplitude if self.amplitude_m is None else self.amplitude_m,
            length if self.length_m is None else self.length_m,
        )

    def label(self) -> str:
        amp = f"amp-control ({self.amp_mode})" if self.amp_control else "max-amplitude"
        extra = f" run-up {self.run_up_s:g} s" if self.run_up_s > 0 else ""
        delta = f"Δ={self.lookahead_L:g}L"
        if self.policy_file is not None:
            flown = self.firmware_params()["LOS_DELTA_MODE"] == 2.0
            delta = f"Δ learned ({self.policy_file.name})" if flown else delta
            extra += "" if flown else f" ({self.policy_file.name} loaded, not flown)"
        current = (
            f" current {self.current_n_mps[0]:g},{self.current_n_mps[1]:g} m/s"
            if self.current_n_mps != (0.0, 0.0)
            else ""
        )
        vehicle = "" if self.vehicle == vehicles.DEFAULT else f"{self.vehicle}: "
        return (
            f"{vehicle}{self.guidance.upper()} {amp} {delta} {self.feedback}"
            f" on {self.steer_on}, {self.plant_model} plant{current}{extra}"
        )


@dataclass(frozen=True)
class Failsafe:
    """A failsafe the firmware raised during a run."""

    time_s: float  # simulated time of the run [s]
    kind: str  # the firmware's FailsafeKind name: SENSOR, GCS, ESTIMATOR, RESET, FENCE
    reason: str

    def describe(self) -> str:
        return f"{self.kind} at {self.time_s:.1f} s ({self.reason})"


@dataclass
class RunResult:
    spec: RunSpec
    transport: str  # "inprocess", "zenoh-lockstep" or "zenoh-realtime-x<speed-up>"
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
    path_xy: FloatArray = field(repr=False)  # the desired (scored) path, NED [m]
    track_xy: FloatArray = field(repr=False)  # true positions over the mission, NED [m]
    rmse_first_period_m: float = math.nan  # over the path's first sine period (start from rest)
    rmse_after_first_period_m: float = math.nan  # over the rest of the path
    # how the run ended, from the firmware: its mode, each failsafe raised (time from the
    # start [s], kind, reason) and how often the fence steered clear of a wall in AUTO
    final_mode: str = ""
    failsafes: tuple[Failsafe, ...] = ()
    fence_clearances: int = 0
    # real time: the plant's pace (simulated s per wall s from the firmware's first answer)
    # and its waits for late answers (dolphin-plant --answer-wait-ms), count and wall time
    plant_pace: float = math.nan
    answer_waits: int = 0
    answer_wait_s: float = 0.0
    # true depth at the pressure port vs the firmware's target (the held depth, or a 3-D
    # mission's path depth where the vehicle is) over the mission's ticks with a target;
    # NaN when depth was never controlled (every planar run)
    depth_rmse_m: float = math.nan
    depth_max_error_m: float = math.nan

    def why_not_completed(self) -> str:
        """ "" for a completed run; else what stopped it, as the summary prints it."""
        if self.completed:
            return ""
        if not self.failsafes:
            return f"no failsafe; mode {self.final_mode} at the timeout"
        raised = "; ".join(f.describe() for f in self.failsafes)
        return f"mode {self.final_mode}; failsafes: {raised}"

    def summary(self) -> dict[str, Any]:
        body = {k: v for k, v in asdict(self).items() if k not in ("path_xy", "track_xy")}
        spec = body.pop("spec")
        spec["mission_file"] = str(spec["mission_file"]) if spec["mission_file"] else None
        spec["policy_file"] = str(spec["policy_file"]) if spec["policy_file"] else None
        return {**body, "spec": spec}

    def to_json(self) -> str:
        return json.dumps(self.summary(), indent=1, default=float)


@dataclass(frozen=True)
class Mission:
    """What is uploaded, and what of it is scored."""

    items: list[Waypoint]
    path_xy: FloatArray  # the scored path, NED [m]: the sine (or the whole file's path)
    lead_segments: int  # segments before the scored path (the run-up's lead-in): 0 or 1

    @property
    def last_seq(self) -> int:
        return len(self.items) - 1


def mission_items(spec: RunSpec, client: VehicleClient, home: Home) -> Mission:
    # Whatever the mission's source, wait for the firmware's estimate: arming needs it, and
    # in two processes the first sensor frame may come after the first heartbeat (item 12).
    x0, y0, heading = client.wait_pose(home, timeout_s=CONNECT_TIMEOUT_S)
    if spec.mission_file is not None:
        items = read_wpl(spec.mission_file)
        return Mission(items, mission_xy(items, home), 0)
    lead_m = spec.run_up_s * RUN_UP_SPEED_MPS
    xs, ys = x0 + lead_m * math.cos(heading), y0 + lead_m * math.sin(heading)
    amplitude_m, length_m = spec.path_m()
    sine = sine_mission(xs, ys, heading, home, amplitude_m, spec.periods, length_m, spec.n_points)
    if lead_m <= 0.0:
        return Mission(sine, mission_xy(sine, home), 0)
    start = sine_mission(x0, y0, heading, home, 0.0, 1.0, lead_m, 2)[:1]
    return Mission(start + sine, mission_xy(sine, home), 1)


def fly_mission(spec: RunSpec, client: VehicleClient) -> Mission:
    """Upload the mission and start it."""
    client.wait_heartbeat(CONNECT_TIMEOUT_S)
    home = client.home_position(timeout_s=5.0)
    mission = mission_items(spec, client, home)
    client.upload_mission(mission.items)
    client.arm()
    client.start_mission()
    return mission


def scored_start_usec(
    mission: Mission, segment_t_usec: npt.NDArray[np.int64], segment: npt.NDArray[np.int64]
) -> int | None:
    """When the vehicle entered the scored path: the first tick on its first segment."""
    on_path = np.nonzero(segment >= mission.lead_segments)[0]
    return int(segment_t_usec[on_path[0]]) if on_path.size else None


def split_by_first_period(
    path_xy: FloatArray, track_xy: FloatArray, periods: float
) -> tuple[float, float]:
    """RMSE [m] over the path's first sine period and over the rest (by the along-path
    position of the true track)."""
    if len(track_xy) == 0 or len(path_xy) < 2:
        return math.nan, math.nan
    error = distance_to_polyline(path_xy, track_xy)
    base = path_xy[-1] - path_xy[0]
    along = (track_xy - path_xy[0]) @ (base / np.linalg.norm(base))
    first = along < np.linalg.norm(base) / max(periods, 1.0)
    parts = [error[first], error[~first]]
    rmse = [float(np.sqrt(np.mean(p**2))) if p.size else math.nan for p in parts]
    return rmse[0], rmse[1]


def depth_figures(
    t_usec: npt.NDArray[np.int64],
    depth_m: FloatArray,
    target_m: FloatArray,
    start_usec: int,
    end_usec: int,
) -> tuple[float, float]:
    """(RMSE, max |error|) [m] of the true depth against the target over [start, end], on
    the ticks that have a target; NaN, NaN when none has."""
    keep = (t_usec >= start_usec) & (t_usec <= end_usec) & np.isfinite(target_m)
    if not keep.any():
        return math.nan, math.nan
    error = depth_m[keep] - target_m[keep]
    return float(np.sqrt(np.mean(error**2))), float(np.max(np.abs(error)))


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
    ending: Ending,
    depth: tuple[npt.NDArray[np.int64], FloatArray, FloatArray] | None = None,
) -> RunResult:
    start = started_usec if started_usec is not None else int(truth_t[0])
    figures = tracking_figures(path_xy, truth_t, truth_xy, start, completed_usec, est_t, est_xy)
    end = completed_usec if completed_usec is not None else int(truth_t[-1])
    window = (truth_t >= start) & (truth_t <= end)
    first, rest = split_by_first_period(path_xy, truth_xy[window], spec.periods)
    depth_rmse = depth_max = math.nan
    if depth is not None:
        depth_rmse, depth_max = depth_figures(*depth, start, end)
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
        rmse_first_period_m=first,
        rmse_after_first_period_m=rest,
        path_xy=path_xy,
        track_xy=truth_xy[window],
        final_mode=ending.mode,
        failsafes=ending.failsafes,
        fence_clearances=ending.fence_clearances,
        depth_rmse_m=depth_rmse,
        depth_max_error_m=depth_max,
    )


@dataclass(frozen=True)
class Ending:
    """How the firmware saw the run end (its stats, or the in-process controller)."""

    mode: str
    failsafes: tuple[Failsafe, ...]
    fence_clearances: int

    @staticmethod
    def from_stats(fw: dict[str, Any]) -> Ending:
        """From dolphin-fw's --stats-json."""
        events = tuple(
            Failsafe(int(e["time_usec"]) * 1e-6, str(e["kind"]), str(e["reason"]))
            for e in fw.get("failsafe_log", [])
        )
        return Ending(str(fw.get("mode", "")), events, int(fw.get("fence_clearances", 0)))


def run_inprocess(spec: RunSpec, make_sim: Callable[..., InProcessSim] = InProcessSim) -> RunResult:
    """``spec`` flown in-process; ``make_sim`` builds the simulation (an ``InProcessSim``
    whose plant applies the answers otherwise, bench/servo_latency.py)."""
    t0 = time.perf_counter()
    policy = load_policy(spec.policy_file) if spec.policy_file is not None else None
    sim = make_sim(spec.scenario(), spec.firmware_params(), policy=policy)
    sim.exchange()  # frame 0: the firmware sees the vehicle before the mission is made
    client = VehicleClient(InMemoryTransport(sim))
    mission = fly_mission(spec, client)
    controller = sim.vehicle.controller
    period_s = sim.plant.config.control_period_s
    # As the plant process does with --duration: frames for t < timeout, none at it.
    while (
        controller.mission_completed_usec is None and sim.sim_s + period_s < spec.timeout_s - 1e-9
    ):
        sim.advance()
    wall_s = time.perf_counter() - t0
    arrays = sim.arrays()
    started = controller.mission_started_usec
    if mission.lead_segments:
        started = scored_start_usec(mission, arrays["segment_t_usec"], arrays["segment"])
    return _result(
        spec, "inprocess", mission.path_xy,
        arrays["truth_t_usec"], arrays["truth_xy"], arrays["est_t_usec"], arrays["est_xy"],
        started, controller.mission_completed_usec,
        sim.sim_s, wall_s, sim.vehicle.control.report().overruns,
        sim.vehicle.frames.dropped, sim.plant.state.wall_contacts,
        Ending.from_stats(sim.vehicle.stats()),
        (arrays["depth_t_usec"], arrays["depth_m"], arrays["depth_target_m"]),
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
    speedup: float | None = None,
    answer_wait_ms: float | None = None,
) -> RunResult:
    """dolphin-plant and dolphin-fw in lockstep over Zenoh (or, with ``speedup``, in real
    time at that speed-up); returns when the last waypoint is reached or the simulated
    timeout has passed. ``zenoh_router``: both processes meet at that router;
    ``signing_key``: the firmware signs and the ground station too; ``answer_wait_ms``:
    the plant's bound on waiting for a late answer in real time (None: its default)."""
    t0 = time.perf_counter()
    gcs_port = free_udp_port()
    config = SitlConfig(
        run_dir=run_dir,
        zenoh_port=0,  # a free one (SitlProcesses.start)
        gcs_urls=(f"udpout:127.0.0.1:{gcs_port}",),
        scenario=spec.scenario(),
        fw_params=spec.firmware_params(),
        duration_s=spec.timeout_s,
        realtime=speedup is not None,
        speedup=speedup if speedup is not None else 1.0,
        answer_wait_ms=answer_wait_ms,
        start_paused=speedup is None,  # lockstep holds t = 0 until the mission is up
        zenoh_router=zenoh_router,
        zenoh_acl=zenoh_acl,
        signing_key=signing_key,
        policy_file=spec.policy_file,
    )
    key = read_signing_key(signing_key) if signing_key is not None else None
    with (
        UdpTransport(f"udpin:127.0.0.1:{gcs_port}", signing_key=key) as link,
        SitlProcesses(config) as procs,
    ):
        client = VehicleClient(link)
        mission = fly_mission(spec, client)
        last_seq = mission.last_seq
        if speedup is None:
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
    started = fw["mission_started_usec"]
    if mission.lead_segments:
        started = scored_start_usec(
            mission, flight["time_usec"].astype(np.int64), flight["segment"].astype(np.int64)
        )
    transport = "zenoh-lockstep" if speedup is None else f"zenoh-realtime-x{speedup:g}"
    result = _result(
        spec, transport, mission.path_xy,
        truth[:, 0].astype(np.int64), truth[:, 1:3],
        flight["time_usec"][valid].astype(np.int64),
        np.column_stack((flight["x_m"][valid], flight["y_m"][valid])),
        started, fw["mission_completed_usec"],
        run_end_s(fw["mission_completed_usec"], float(plant["sim_s"])), wall_s,
        int(fw["control_loop"]["overruns"]),
        int(plant["frames_dropped"]) + int(fw["frames_dropped"]), int(plant["wall_contacts"]),
        Ending.from_stats(fw),
        lockstep_depth(truth, flight),
    )  # fmt: skip
    if speedup is None:
        return result
    return replace(
        result, plant_pace=float(plant["pace"]), answer_waits=int(plant["answer_waits"]),
        answer_wait_s=float(plant["answer_wait_s"]),
    )  # fmt: skip


def lockstep_depth(
    truth: FloatArray, flight: Any
) -> tuple[npt.NDArray[np.int64], FloatArray, FloatArray] | None:
    """(t, true depth, target) on the ticks both logs have (the plant's truth.csv depth
    column, the firmware's flight log's target); None when either log lacks its column."""
    if truth.shape[1] < 9 or "depth_target_m" not in (flight.dtype.names or ()):
        return None
    t_truth = truth[:, 0].astype(np.int64)
    t_flight = flight["time_usec"].astype(np.int64)
    common, i_truth, i_flight = np.intersect1d(t_truth, t_flight, return_indices=True)
    return common, truth[i_truth, 8], flight["depth_target_m"][i_flight].astype(np.float64)
