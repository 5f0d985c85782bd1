"""The plant step alone: `plant.step` on a vehicle's open-loop gait, per call.

    python -m bench.plant_step [--model full|paper] [--steps 3000] [--vehicle NAME]

Steps the plant in the pool from rest (the vehicle's gait at a 15° steering offset, so the
body turns), timing every call with `time.perf_counter_ns`, and prints the import time, the
first call (numba's cache load, sitl_plant/compiled.py), the p50 / p99 of the rest [µs] and
the CPU time per step. The default, the paper's dolphin, needs nothing of the firmware nor
of the vehicle files, so it also runs against an older tree of the plant
(PYTHONPATH=that/tree python bench/plant_step.py) for a paired before/after.

``vehicle_costs`` is `make bench`'s figure: the dolphin's, the fish's and the eel's steps in
alternating blocks in one process (``plant_step_gait_us_p50_<vehicle>``).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

VEHICLES = ("dolphin", "fish", "eel")
YAW_OFFSET_DEG = 15.0


def setup(vehicle: str, model: str, steps: int) -> tuple[Any, list[np.ndarray], Any]:
    """(config, the pulses of ``steps`` periods, the initial state) of ``vehicle``."""
    from sitl_plant import Gait, PlantConfig, PlantState, gait_pwm_us

    if vehicle == "dolphin":  # as before the vehicle files: runs on an older tree too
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.plant_step", description=__doc__)
    parser.add_argument("--model", choices=("full", "paper"), default="full")
    parser.add_argument("--steps", type=int, default=3000, help="control periods")
    parser.add_argument("--vehicle", default="dolphin", help="a shipped vehicle or a file")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    import sitl_plant  # noqa: F401  (the import, timed)

    import_s = time.perf_counter() - t0
    config, pulses, state = setup(args.vehicle, args.model, args.steps)
    t0 = time.perf_counter()
    _, state = time_steps(config, pulses[:1], state)
    first_s = time.perf_counter() - t0
    c0 = time.process_time()
    us, state = time_steps(config, pulses[1:], state)
    cpu_us = (time.process_time() - c0) / len(us) * 1e6
    print(
        f"plant step, {args.vehicle}, {args.model} model: import {import_s:.2f} s, first call "
        f"{first_s * 1e3:.1f} ms, p50 {np.percentile(us, 50):.1f} µs, "
        f"p99 {np.percentile(us, 99):.1f} µs, CPU {cpu_us:.1f} µs per step over {len(us)} "
        f"calls (x = {state.eta[0]:.6f} m)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
