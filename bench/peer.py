"""Our plant step beside a peer's, in one process: Fossen's PythonVehicleSimulator REMUS 100.

    python -m bench.peer [--pairs 15] [--block 200] [--vehicle dolphin] [--json FILE]

The peer is T. I. Fossen's Python Vehicle Simulator (an unmodified copy in
``../shared/peers/PythonVehicleSimulator``, found beside the repository's parent or under
``$ROBODOLPHIN_PEERS``; imported from there by path at run time, never copied into the
project, and skipped — exit status 3, saying why — when it is absent). Its REMUS 100 step is
the one its own ``lib/mainLoop.simulate`` runs, at our control period (20 ms):

    u_control = depthHeadingAutopilot(eta, nu, h)
    nu, u_actual = dynamics(eta, nu, u_actual, u_control, h)
    eta = attitudeEuler(eta, nu, h)

— a 6-DOF rigid body (one Euler step) with its depth and heading autopilots, in numpy. Ours
is ``sitl_plant.step`` of the vehicle (default the dolphin: 3 RK4 substeps of a 9-joint
articulated body with its servos, per-link forces and unsteady foils; compiled) on its
open-loop gait at a 15° steering offset, as ``bench.plant_step`` flies it.

The two run in alternating blocks (ours, the peer's, ours, …; ``--block`` steps each), every
call timed with ``time.perf_counter_ns`` and every block's CPU with ``time.process_time``;
each pair of blocks gives one ratio of the medians (ours ÷ the peer's), so that a change in
the machine's speed during the run moves both sides of a ratio alike. It prints the median
ratio with its range over the pairs, the absolute medians beside it, and the load average;
``--json`` writes the same figures (``peer_step_ratio``, ``plant_step_us_p50``,
``peer_step_us_p50``, their CPU per step, ``load_avg``).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

PEER_NAME = "PythonVehicleSimulator"
CONTROL_PERIOD_S = 0.02
# The REMUS 100 as its README constructs it: depth 30 m, heading 50°, 1525 rpm, current
# 0.5 m/s from 170°
REMUS_ARGS = ("depthHeadingAutopilot", 30, 50, 1525, 0.5, 170)
SKIPPED = 3  # exit status when the peer is not on this machine


def peer_root() -> Path | None:
    """The peer's folder: ``$ROBODOLPHIN_PEERS/PythonVehicleSimulator`` or
    ``../shared/peers/PythonVehicleSimulator`` beside the repository's parent."""
    env = os.environ.get("ROBODOLPHIN_PEERS")
    repo = Path(__file__).resolve().parent.parent
    candidates = [Path(env)] if env else []
    candidates += [repo.parent / "shared" / "peers", repo.parent.parent / "shared" / "peers"]
    for base in candidates:
        root = base / PEER_NAME
        if (root / "python_vehicle_simulator" / "vehicles" / "remus100.py").exists():
            return root
    return None


def load_peer(root: Path) -> tuple[Any, Any]:
    """(remus100 class, attitudeEuler) imported from ``root`` by path. The package's own
    ``__init__`` imports its plotting module, hence matplotlib, without a display: Agg."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    sys.path.insert(0, str(root))
    try:
        vehicles = importlib.import_module("python_vehicle_simulator.vehicles.remus100")
        gnc = importlib.import_module("python_vehicle_simulator.lib.gnc")
    finally:
        sys.path.remove(str(root))
    return vehicles.remus100, gnc.attitudeEuler


class PeerStepper:
    """The REMUS 100 stepped as its ``mainLoop.simulate`` does, one control period a call."""

    def __init__(self, remus100: Any, attitude_euler: Callable[..., Any]) -> None:
        self.vehicle = remus100(*REMUS_ARGS)
        self.attitude_euler = attitude_euler
        self.eta = np.zeros(6)
        self.nu = self.vehicle.nu
        self.u_actual = self.vehicle.u_actual

    def __call__(self) -> None:
        h = CONTROL_PERIOD_S
        u_control = self.vehicle.depthHeadingAutopilot(self.eta, self.nu, h)
        self.nu, self.u_actual = self.vehicle.dynamics(
            self.eta, self.nu, self.u_actual, u_control, h
        )
        self.eta = self.attitude_euler(self.eta, self.nu, h)


class PlantStepper:
    """Our plant of ``vehicle`` on its open-loop gait (15° steering offset), from rest."""

    def __init__(self, vehicle: str, n_steps: int) -> None:
        import vehicles
        from sitl_plant import Gait, PlantConfig, gait_pwm_us, step

        v = vehicles.load(vehicle)
        self.config = PlantConfig.from_vehicle(v)
        gait = Gait.of(v, yaw_offset_deg=15.0)
        dt = self.config.control_period_s
        self.pulses = [gait_pwm_us(gait, dt * k) for k in range(n_steps + 1)]
        self.state = self.config.initial_state(u_mps=0.1)
        self.k = 0
        self._step = step
        self()  # the compiled step loaded from numba's cache, outside the timing

    def __call__(self) -> None:
        cfg = self.config
        self.state = self._step(self.state, self.pulses[self.k], cfg.control_period_s, cfg)
        self.k += 1


def time_block(step: Callable[[], None], n: int) -> tuple[float, float]:
    """(median wall µs per call, CPU µs per call) over ``n`` calls."""
    ns = np.empty(n)
    c0 = time.process_time()
    for i in range(n):
        t0 = time.perf_counter_ns()
        step()
        ns[i] = time.perf_counter_ns() - t0
    cpu = time.process_time() - c0
    return float(np.median(ns)) / 1000.0, cpu / n * 1e6


def compare(
    ours: Callable[[], None], peer: Callable[[], None], pairs: int, block: int
) -> dict[str, Any]:
    """Alternating blocks, one ratio per pair; the figures with their ranges."""
    for step in (ours, peer):  # one block each, not counted: caches, branch predictors
        time_block(step, block // 4 or 1)
    rows = []
    for _ in range(pairs):
        a, a_cpu = time_block(ours, block)
        b, b_cpu = time_block(peer, block)
        rows.append((a / b, a, b, a_cpu, b_cpu))

    def fig(i: int) -> dict[str, float]:
        values = [r[i] for r in rows]
        return {"median": statistics.median(values), "min": min(values), "max": max(values)}

    return {
        "peer_step_ratio": fig(0),
        "plant_step_us_p50": fig(1),
        "peer_step_us_p50": fig(2),
        "plant_step_cpu_us": fig(3),
        "peer_step_cpu_us": fig(4),
        "pairs": pairs,
        "block": block,
    }


def measure() -> Any:
    """`make bench`'s figures (bench.run's speed section): this module run in a process of
    its own, so that the peer's imports (numpy's, matplotlib's) stay out of the bench's."""
    import subprocess
    import tempfile

    from bench.common import Figures

    figures = Figures()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "peer.json"
        cmd = [sys.executable, "-m", "bench.peer", "--json", str(out)]
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            reason = done.stderr.strip().splitlines()[-1:] or [f"exit {done.returncode}"]
            for key in ("peer_step_ratio", "peer_step_us_p50", "peer_plant_step_us_p50"):
                figures.unmeasured(key, f"bench.peer: {reason[0]}")
            return figures
        r = json.loads(out.read_text())
    for key, name in (
        ("peer_step_ratio", "peer_step_ratio"),
        ("peer_step_us_p50", "peer_step_us_p50"),
        ("peer_plant_step_us_p50", "plant_step_us_p50"),
    ):
        fig = r[name]
        figures.values[key] = fig["median"]
        figures.spreads[key] = {"min": fig["min"], "max": fig["max"], "n": r["pairs"]}
    figures.notes["peer_step_ratio"] = (
        f"our {r['vehicle']} plant step ÷ {r['peer']}, {r['pairs']} alternating pairs of "
        f"{r['block']} steps, median of the pairs' ratios"
    )
    return figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m bench.peer",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--pairs", type=int, default=15, help="pairs of blocks (default 15)")
    parser.add_argument("--block", type=int, default=200, help="steps per block (default 200)")
    parser.add_argument("--vehicle", default="dolphin", help="our vehicle (default dolphin)")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    if args.pairs < 1 or args.block < 1:
        parser.error("--pairs and --block must be ≥ 1")
    root = peer_root()
    if root is None:
        print(f"bench.peer: skipped: {PEER_NAME} not found (../shared/peers/)", file=sys.stderr)
        return SKIPPED
    remus100, attitude_euler = load_peer(root)
    load_before = list(os.getloadavg())
    ours = PlantStepper(args.vehicle, args.pairs * args.block + args.block)
    figures = compare(ours, PeerStepper(remus100, attitude_euler), args.pairs, args.block)
    figures |= {
        "vehicle": args.vehicle,
        "peer": f"{PEER_NAME} remus100{REMUS_ARGS}",
        "load_avg": [load_before, list(os.getloadavg())],
    }
    r, a, b = figures["peer_step_ratio"], figures["plant_step_us_p50"], figures["peer_step_us_p50"]
    print(
        f"our {args.vehicle} plant step ÷ REMUS 100 step: {r['median']:.2f} "
        f"({r['min']:.2f}–{r['max']:.2f}, {args.pairs} pairs of {args.block} steps); "
        f"ours {a['median']:.1f} µs, REMUS 100 {b['median']:.1f} µs (medians of the blocks' "
        f"p50); CPU per step {figures['plant_step_cpu_us']['median']:.1f} / "
        f"{figures['peer_step_cpu_us']['median']:.1f} µs; load average "
        f"{load_before[0]:.1f} → {figures['load_avg'][1][0]:.1f}"
    )
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
