"""The depth trials of issue 25, in-process on the 6-DOF plant with EKF feedback:

* **hold**: DEPTH_HOLD at 0.20 m while the paper's sine path is flown (the mission uploaded
  and started, then DEPTH_HOLD entered and the depth commanded: ArduSub's ALT_HOLD keeps
  the mission going); the depth RMSE is taken once the vehicle is first within 0.02 m of
  the target (the hold, not the dive from the surface to it), to the mission's end;
* **step**: DEPTH_HOLD without a mission (the heading kept), 0.10 m held for ``SETTLE_S``,
  then 0.30 m commanded; the step's overshoot and its settling time into ± 0.02 m.

The 3-D mission is `dolphin-sitl run --model 6dof --mission examples/dive.waypoints`.
docs/tuning.md ("Depth gains") tunes DPT_* on these trials; the README gives the figures::

    .venv/bin/python -m sitl_runner.depth_trials hold --seeds 1,2,3,4,5
    .venv/bin/python -m sitl_runner.depth_trials step --seeds 1,2,3,4,5
    .venv/bin/python -m sitl_runner.depth_trials tune    # the grid on seeds 11-13
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from firmware_py.modes import ModeId
from sitl_runner.inprocess import InMemoryTransport, InProcessSim
from sitl_runner.run import RunSpec, fly_mission

HOLD_DEPTH_M = 0.20
STEP_FROM_M, STEP_TO_M = 0.10, 0.30
SETTLE_S = 25.0  # seconds at the first depth before the step
STEP_WINDOW_S = 20.0  # seconds watched after the step
BAND_M = 0.02  # the settling band


@dataclass(frozen=True)
class HoldResult:
    seed: int
    completed: bool
    depth_rmse_m: float  # from the first arrival within BAND_M of the target to the end
    depth_max_error_m: float
    arrival_s: float  # when the vehicle first came within BAND_M of the target [s]
    horizontal_rmse_m: float
    final_mode: str


@dataclass(frozen=True)
class StepResult:
    seed: int
    overshoot_m: float  # deepest past STEP_TO_M after the step [m] (0: none)
    settling_s: float  # from the step to the last exit from ± BAND_M (inf: never settled)
    error_before_m: float  # RMS error at STEP_FROM_M over the last 5 s before the step
    final_mode: str
    error_late_m: float = math.nan  # RMS error at STEP_TO_M over the window's last 5 s
    mean_late_m: float = math.nan  # the mean depth over those 5 s [m]


def _spec(seed: int, params: Mapping[str, float]) -> RunSpec:
    return RunSpec(seed=seed, plant_model="6dof", params=tuple(params.items()))


def _sim(spec: RunSpec) -> InProcessSim:
    sim = InProcessSim(spec.scenario(), spec.firmware_params())
    sim.exchange()
    return sim


def _run_until(sim: InProcessSim, t_s: float, stop: object = None) -> None:
    period = sim.plant.config.control_period_s
    controller = sim.vehicle.controller
    while sim.sim_s + period < t_s - 1e-9:
        if stop == "mission" and controller.mission_completed_usec is not None:
            return
        sim.advance()


def _depth_hold(sim: InProcessSim, depth_m: float) -> None:
    controller = sim.vehicle.controller
    if controller.modes.id != ModeId.DEPTH_HOLD:
        reason = controller.set_mode(ModeId.DEPTH_HOLD)
        if reason:
            raise RuntimeError(f"DEPTH_HOLD refused: {reason}")
    reason = controller.command_depth(depth_m)
    if reason:
        raise RuntimeError(f"depth {depth_m} refused: {reason}")


def hold(
    seed: int, params: Mapping[str, float] | None = None, timeout_s: float = 200.0
) -> HoldResult:
    """The paper's path flown in DEPTH_HOLD at HOLD_DEPTH_M."""
    from groundstation.client import VehicleClient
    from groundstation.metrics import distance_to_polyline

    spec = _spec(seed, params or {})
    sim = _sim(spec)
    mission = fly_mission(spec, VehicleClient(InMemoryTransport(sim)))
    _depth_hold(sim, HOLD_DEPTH_M)
    _run_until(sim, timeout_s, stop="mission")
    a = sim.arrays()
    controller = sim.vehicle.controller
    t = a["depth_t_usec"] * 1e-6
    error = a["depth_m"] - HOLD_DEPTH_M
    inside = np.nonzero(np.abs(error) <= BAND_M)[0]
    arrival = float(t[inside[0]]) if inside.size else math.inf
    held = error[t >= arrival] if inside.size else error[:0]
    started = (controller.mission_started_usec or 0) * 1e-6
    xy = a["truth_xy"][a["truth_t_usec"] * 1e-6 >= started]
    horizontal = distance_to_polyline(mission.path_xy, xy)
    return HoldResult(
        seed=seed,
        completed=controller.mission_completed_usec is not None,
        depth_rmse_m=float(np.sqrt(np.mean(held**2))) if held.size else math.nan,
        depth_max_error_m=float(np.max(np.abs(held))) if held.size else math.nan,
        arrival_s=arrival - started,
        horizontal_rmse_m=float(np.sqrt(np.mean(horizontal**2))),
        final_mode=controller.modes.id.name,
    )


@dataclass(frozen=True)
class SteadyResult:
    arrival_s: float  # first within BAND_M of the target [s from the command]
    depth_rmse_m: float  # after the arrival
    depth_max_error_m: float
    final_mode: str


def hold_steady(
    seed: int, depth_m: float, seconds: float, params: Mapping[str, float] | None = None
) -> SteadyResult:
    """DEPTH_HOLD at ``depth_m`` without a mission (the heading kept) for ``seconds``."""
    from groundstation.client import VehicleClient

    sim = _sim(_spec(seed, params or {}))
    client = VehicleClient(InMemoryTransport(sim))
    client.wait_heartbeat(10.0)
    client.arm()
    t0 = sim.sim_s
    _depth_hold(sim, depth_m)
    _run_until(sim, t0 + seconds)
    a = sim.arrays()
    t = a["depth_t_usec"] * 1e-6
    error = (a["depth_m"] - depth_m)[t >= t0]
    t = t[t >= t0]
    inside = np.nonzero(np.abs(error) <= BAND_M)[0]
    if not inside.size:
        return SteadyResult(math.inf, math.nan, math.nan, sim.vehicle.controller.modes.id.name)
    held = error[inside[0] :]
    return SteadyResult(
        float(t[inside[0]] - t0),
        float(np.sqrt(np.mean(held**2))),
        float(np.max(np.abs(held))),
        sim.vehicle.controller.modes.id.name,
    )


def step(seed: int, params: Mapping[str, float] | None = None) -> StepResult:
    """DEPTH_HOLD on the heading: STEP_FROM_M, then a step to STEP_TO_M."""
    from groundstation.client import VehicleClient

    spec = _spec(seed, params or {})
    sim = _sim(spec)
    client = VehicleClient(InMemoryTransport(sim))
    client.wait_heartbeat(10.0)
    client.arm()
    _depth_hold(sim, STEP_FROM_M)
    _run_until(sim, SETTLE_S)
    t_step = sim.sim_s
    _depth_hold(sim, STEP_TO_M)
    _run_until(sim, t_step + STEP_WINDOW_S)
    a = sim.arrays()
    t = a["depth_t_usec"] * 1e-6
    d = a["depth_m"]
    before = d[(t >= t_step - 5.0) & (t < t_step)] - STEP_FROM_M
    after = t >= t_step
    outside = np.nonzero(after & (np.abs(d - STEP_TO_M) > BAND_M))[0]
    settled_at = float(t[outside[-1]]) if outside.size else t_step
    never = outside.size and outside[-1] == len(t) - 1
    late = t >= t[-1] - 5.0
    return StepResult(
        seed=seed,
        overshoot_m=max(0.0, float(np.max(d[after])) - STEP_TO_M),
        settling_s=math.inf if never else settled_at - t_step,
        error_before_m=float(np.sqrt(np.mean(before**2))) if before.size else math.nan,
        final_mode=sim.vehicle.controller.modes.id.name,
        error_late_m=float(np.sqrt(np.mean((d[late] - STEP_TO_M) ** 2))),
        mean_late_m=float(np.mean(d[late])),
    )


TRAIN_SEEDS = (11, 12, 13)  # the grid is scored on these; the figures come from 1-5
GRID = {"DPT_KP": (1.0, 2.0, 4.0), "DPT_KW": (0.5, 1.0, 2.0)}


def tune_cost(params: Mapping[str, float], seeds: tuple[int, ...] = TRAIN_SEEDS) -> float:
    """The grid's score of ``params``: the worst seed's error in a 0.10 → 0.30 m step
    (RMS after the step, so slow settling and overshoot both cost) [m]."""
    worst = 0.0
    for seed in seeds:
        spec = _spec(seed, params)
        sim = _sim(spec)
        from groundstation.client import VehicleClient

        client = VehicleClient(InMemoryTransport(sim))
        client.wait_heartbeat(10.0)
        client.arm()
        _depth_hold(sim, STEP_FROM_M)
        _run_until(sim, 15.0)
        t_step = sim.sim_s
        _depth_hold(sim, STEP_TO_M)
        _run_until(sim, t_step + 15.0)
        a = sim.arrays()
        after = a["depth_t_usec"] * 1e-6 >= t_step
        error = a["depth_m"][after] - STEP_TO_M
        worst = max(worst, float(np.sqrt(np.mean(error**2))))
    return worst


def tune() -> None:
    """Every point of GRID on the training seeds, one JSON line each, the best last."""
    import itertools

    names = list(GRID)
    best: tuple[float, dict[str, float]] | None = None
    for values in itertools.product(*(GRID[n] for n in names)):
        params = dict(zip(names, values, strict=True))
        cost = tune_cost(params)
        print(json.dumps({"params": params, "cost_m": cost}), flush=True)
        if best is None or cost < best[0]:
            best = (cost, params)
    print(json.dumps({"best": best[1] if best else None, "cost_m": best[0] if best else None}))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m sitl_runner.depth_trials",
        description="issue 25's depth trials on the 6-DOF plant, in-process, EKF feedback",
    )
    p.add_argument("trial", choices=("hold", "step", "tune"))
    p.add_argument("--seeds", default="1,2,3,4,5", help="comma-separated seeds")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE")
    args = p.parse_args(argv)
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
        params = {k: float(v) for k, v in (item.split("=", 1) for item in args.param)}
    except ValueError as exc:
        p.error(str(exc))
    if args.trial == "tune":
        tune()
        return 0
    trial = hold if args.trial == "hold" else step
    for seed in seeds:
        print(json.dumps(asdict(trial(seed, params)), default=float), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
