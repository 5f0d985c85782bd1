"""The plant step alone: `plant.step` on the paper's open-loop gait, per call.

    python -m bench.plant_step [--model full|paper] [--steps 3000]

Steps the plant in the pool from rest (the paper's gait at a 15° yaw offset, so the body
turns), timing every call with `time.perf_counter_ns`, and prints the import time, the
first call (numba's cache load, sitl_plant/compiled.py) and the p50 / p99 of the rest [µs].
It needs nothing of the firmware, so it also runs against an older tree of the plant
(PYTHONPATH=that/tree python bench/plant_step.py) for a paired before/after.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.plant_step", description=__doc__)
    parser.add_argument("--model", choices=("full", "paper"), default="full")
    parser.add_argument("--steps", type=int, default=3000, help="control periods of 20 ms")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    from sitl_plant import Gait, PlantConfig, PlantState, gait_pwm_us, step

    import_s = time.perf_counter() - t0
    config = PlantConfig().with_model(args.model)
    gait = Gait(yaw_offset_deg=15.0)
    pulses = [gait_pwm_us(gait, 0.02 * k) for k in range(args.steps)]
    state = PlantState.initial(u_mps=0.1)
    t0 = time.perf_counter()
    state = step(state, pulses[0], 0.02, config)
    first_s = time.perf_counter() - t0
    ns = np.empty(args.steps - 1)
    for k in range(1, args.steps):
        t0_ns = time.perf_counter_ns()
        state = step(state, pulses[k], 0.02, config)
        ns[k - 1] = time.perf_counter_ns() - t0_ns
    us = ns / 1000.0
    print(
        f"plant step, {args.model} model: import {import_s:.2f} s, first call "
        f"{first_s * 1e3:.1f} ms, p50 {np.percentile(us, 50):.1f} µs, "
        f"p99 {np.percentile(us, 99):.1f} µs over {args.steps - 1} calls "
        f"(x = {state.eta[0]:.6f} m)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
