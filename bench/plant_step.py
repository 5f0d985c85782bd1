"""The plant step alone: `plant.step` on a vehicle's open-loop gait, per call.

    python -m bench.plant_step [--model full|paper|6dof] [--submerged] [--steps 3000]
                               [--vehicle NAME]
    python -m bench.plant_step --six-dof-ratio [--pairs 8] [--block 100]

Steps the plant in the pool from rest (the vehicle's gait at a 15° steering offset, so the
body turns), timing every call with `time.perf_counter_ns`, and prints the import time, the
first call (numba's cache load, sitl_plant/compiled.py), the p50 / p99 of the rest [µs] and
the CPU time per step. The default, the paper's dolphin, needs nothing of the firmware nor
of the vehicle files, so it also runs against an older tree of the plant
(PYTHONPATH=that/tree python bench/plant_step.py) for a paired before/after.

``vehicle_costs`` is `make bench`'s figure: the dolphin's, the fish's and the eel's steps in
alternating blocks in one process (``plant_step_gait_us_p50_<vehicle>``).

``six_dof_costs`` (``--six-dof-ratio``; `make bench`'s speed section) sets the 6-DOF step
beside the planar one (issue 25: goal ≤ 2×), the dolphin on the same gait in alternating
blocks: ``plant_step_6dof_us`` under water — the trimmed dolphin (`six_dof.neutral_trim`,
BG 10 mm, as the validation rows) from 0.20 m, the depth of issue 25's depth-hold target,
every hull segment wholly wet — ``plant_step_6dof_surface_us`` the file's dolphin floating
at the surface (its back out of the water: the buoyancy summed slice by slice), and
``plant_step_planar_us`` the planar full model's; ``six_dof_over_planar_step`` is the median
of the pairs' ratios under water ÷ planar, ``six_dof_surface_over_planar_step`` at the
surface. ``--model 6dof`` alone steps the floating dolphin, ``--submerged`` the trimmed one.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

VEHICLES = ("dolphin", "fish", "eel")
YAW_OFFSET_DEG = 15.0


SUBMERGED_DEPTH_M = 0.20  # issue 25's depth-hold target depth
SUBMERGED_BG_M = 0.01  # the validation rows' trim (sitl_plant/validate_six_dof.py)


def setup(
    vehicle: str, model: str, steps: int, submerged: bool = False
) -> tuple[Any, list[np.ndarray], Any]:
    """(config, the pulses of ``steps`` periods, the initial state) of ``vehicle``; with
    ``submerged`` (6-DOF only) trimmed neutral and at `SUBMERGED_DEPTH_M`."""
    from sitl_plant import Gait, PlantConfig, PlantState, gait_pwm_us

    if submerged:
        from sitl_plant.six_dof import neutral_trim
        from sitl_plant.six_dof_state import SixDofState

        if vehicle != "dolphin" or model != "6dof":
            raise ValueError("--submerged is for the 6-DOF dolphin")
        config = neutral_trim(PlantConfig().with_model(model), SUBMERGED_BG_M)
        gait = Gait(yaw_offset_deg=YAW_OFFSET_DEG)
        state: PlantState = SixDofState.at(
            (1.0, 1.0, SUBMERGED_DEPTH_M), nu6=(0.1, 0.0, 0.0, 0.0, 0.0, 0.0)
        )
    elif vehicle == "dolphin":  # as before the vehicle files: runs on an older tree too
        config = PlantConfig().with_model(model)
        gait = Gait(yaw_offset_deg=YAW_OFFSET_DEG)
        state = PlantState.initial(u_mps=0.1)
    else:
        import vehicles

        v = vehicles.load(vehicle)
        config = PlantConfig.from_vehicle(v).with_model(model)
        gait = Gait.of(v, yaw_offset_deg=YAW_OFFSET_DEG)
        state = config.initial_state(u_mps=0.1)
    dt = config.control_period_s
    return config, [gait_pwm_us(gait, dt * k) for k in range(steps)], state


def time_steps(config: Any, pulses: list[np.ndarray], state: Any) -> tuple[np.ndarray, Any]:
    """The wall time of each step [µs] over ``pulses``, and the state after them."""
    from sitl_plant import step

    dt = config.control_period_s
    ns = np.empty(len(pulses))
    for k, pwm in enumerate(pulses):
        t0_ns = time.perf_counter_ns()
        state = step(state, pwm, dt, config)
        ns[k] = time.perf_counter_ns() - t0_ns
    return ns / 1000.0, state


def vehicle_costs(repeat: int, blocks: int = 5, block: int = 200) -> Any:
    """``plant_step_gait_us_p50_<vehicle>`` for every shipped vehicle: ``blocks`` rounds of
    ``block`` steps each, the vehicles in turn (so that the machine's drift moves them
    alike), after one step each outside the timing (the cache load)."""
    from bench.common import Figures

    figures = Figures()
    rows = []
    for _ in range(repeat):
        runs = {v: setup(v, "full", blocks * block + 1) for v in VEHICLES}
        states = {}
        for v, (config, pulses, state) in runs.items():
            states[v] = time_steps(config, pulses[:1], state)[1]
        times: dict[str, list[np.ndarray]] = {v: [] for v in VEHICLES}
        for b in range(blocks):
            for v, (config, pulses, _) in runs.items():
                us, states[v] = time_steps(
                    config, pulses[1 + b * block : 1 + (b + 1) * block], states[v]
                )
                times[v].append(us)
        rows.append(
            {
                f"plant_step_gait_us_p50_{v}": float(np.percentile(np.concatenate(t), 50))
                for v, t in times.items()
            }
        )
    figures.add_repeats(rows)
    return figures


SIX_DOF_RUNS = {  # key suffix: (model, submerged)
    "planar": ("full", False),
    "6dof": ("6dof", True),
    "6dof_surface": ("6dof", False),
}


def six_dof_costs(repeat: int, pairs: int = 8, block: int = 100) -> Any:
    """``plant_step_<planar|6dof|6dof_surface>_us`` (each the median of its blocks' p50)
    and the ratios ``six_dof_over_planar_step``, ``six_dof_surface_over_planar_step`` (the
    median of the pairs' ratios): ``pairs`` rounds of ``block`` steps of each run in turn,
    so that the machine's drift moves them alike, after one step each outside the timing."""
    from bench.common import Figures

    figures = Figures()
    p50: dict[str, list[float]] = {k: [] for k in SIX_DOF_RUNS}
    ratios: dict[str, list[float]] = {"6dof": [], "6dof_surface": []}
    for _ in range(repeat):
        runs = {
            k: setup("dolphin", model, pairs * block + 1, submerged)
            for k, (model, submerged) in SIX_DOF_RUNS.items()
        }
        states = {k: time_steps(c, p[:1], s)[1] for k, (c, p, s) in runs.items()}
        for b in range(pairs):
            block_p50 = {}
            for k, (config, pulses, _) in runs.items():
                us, states[k] = time_steps(
                    config, pulses[1 + b * block : 1 + (b + 1) * block], states[k]
                )
                block_p50[k] = float(np.percentile(us, 50))
                p50[k].append(block_p50[k])
            for k in ratios:
                ratios[k].append(block_p50[k] / block_p50["planar"])
    how = f"{pairs} alternating blocks of {block} steps × {repeat}, the dolphin's gait"
    for k, values in p50.items():
        figures.add(f"plant_step_{k}_us", values, f"median of the blocks' p50; {how}")
    figures.add("six_dof_over_planar_step", ratios["6dof"], f"median of the pairs; {how}")
    figures.add(
        "six_dof_surface_over_planar_step", ratios["6dof_surface"], f"median of the pairs; {how}"
    )
    return figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m bench.plant_step",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--model", choices=("full", "paper", "6dof"), default="full")
    parser.add_argument(
        "--submerged", action="store_true", help="6dof: the trimmed dolphin from 0.20 m deep"
    )
    parser.add_argument("--steps", type=int, default=3000, help="control periods")
    parser.add_argument("--vehicle", default="dolphin", help="a shipped vehicle or a file")
    parser.add_argument(
        "--six-dof-ratio", action="store_true", help="the 6-DOF step beside the planar one"
    )
    parser.add_argument("--pairs", type=int, default=8, help="--six-dof-ratio: blocks of each")
    parser.add_argument("--block", type=int, default=100, help="--six-dof-ratio: steps a block")
    args = parser.parse_args(argv)
    if args.submerged and (args.model != "6dof" or args.vehicle != "dolphin"):
        parser.error("--submerged needs --model 6dof and the dolphin")
    if min(args.steps, args.pairs, args.block) < 1:
        parser.error("--steps, --pairs and --block must be ≥ 1")
    if args.six_dof_ratio:
        fig = six_dof_costs(1, args.pairs, args.block).values
        print(
            f"plant step, dolphin, p50 (median of {args.pairs} alternating blocks of "
            f"{args.block}): planar full {fig['plant_step_planar_us']:.1f} µs, 6-DOF under "
            f"water {fig['plant_step_6dof_us']:.1f} µs (×{fig['six_dof_over_planar_step']:.2f}),"
            f" 6-DOF at the surface {fig['plant_step_6dof_surface_us']:.1f} µs "
            f"(×{fig['six_dof_surface_over_planar_step']:.2f})"
        )
        return 0
    t0 = time.perf_counter()
    import sitl_plant  # noqa: F401  (the import, timed)

    import_s = time.perf_counter() - t0
    config, pulses, state = setup(args.vehicle, args.model, args.steps, args.submerged)
    t0 = time.perf_counter()
    _, state = time_steps(config, pulses[:1], state)
    first_s = time.perf_counter() - t0
    c0 = time.process_time()
    us, state = time_steps(config, pulses[1:], state)
    cpu_us = (time.process_time() - c0) / len(us) * 1e6
    print(
        f"plant step, {args.vehicle}, {args.model} model"
        f"{' (trimmed, from 0.20 m)' if args.submerged else ''}: import {import_s:.2f} s, "
        f"first call {first_s * 1e3:.1f} ms, p50 {np.percentile(us, 50):.1f} µs, "
        f"p99 {np.percentile(us, 99):.1f} µs, CPU {cpu_us:.1f} µs per step over {len(us)} "
        f"calls (x = {state.eta[0]:.6f} m)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
