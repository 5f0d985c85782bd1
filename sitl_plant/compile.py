"""`python -m sitl_plant.compile`: compile the plant ahead of its first run, into numba's cache.

numba compiles a function the first time it is called with new argument types (about half
a minute for the whole plant step on the 2-core development machine) and caches the machine
code (sitl_plant/compiled.py). This command makes those calls once — one control period of
each rigid-body model in the pool and in a current (the 6-DOF one in the pool), and the
diagnostics and stage functions as validation and the tests call them from Python — so
that no run, test or benchmark pays
the compilation in its timing. The Makefile runs it before `make test`, `make run` and
`make bench` (a second time it only loads the cache, ≈ 1 s). It prints how long it took and
where the cache is; ``--json FILE`` writes the same. It also deletes the caches of earlier
versions of the sources beside the current one (each is a directory of ≈ 5 MB).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from sitl_plant.compiled import CACHE_DIR


def warm_up() -> None:
    """Call every compiled function with the argument types the project uses."""
    from sitl_plant.diagnostics import step_diagnostics
    from sitl_plant.forces import dropped_wrench, link_forces, point_forces_b
    from sitl_plant.gait import Gait, gait_pwm_us
    from sitl_plant.inertia import chain_momentum_terms
    from sitl_plant.kinematics import hull_points_b, joint_frames, link_kinematics
    from sitl_plant.plant import PlantConfig, plant_model, step
    from sitl_plant.state import PlantState, wrap_pi
    from sitl_plant.world import WorldConfig

    pool = PlantConfig()
    current = replace(pool, world=WorldConfig.open_water(current_n_mps=(0.05, 0.02)))
    for config in (pool, pool.with_model("paper"), current):
        state = PlantState.initial(u_mps=0.3)
        for k in range(3):
            state = step(state, gait_pwm_us(Gait(yaw_offset_deg=30.0), 0.02 * k), 0.02, config)
        step_diagnostics(state, config)
    m = plant_model(pool)
    theta = np.array([np.radians([10, 5, -20, 15, 30, -10, 40, 5, -5])])
    kin = link_kinematics(theta, np.full((1, 9), 0.5), m.km)
    joint_frames(theta, m.km)
    hull_points_b(kin, 0, m.km)
    nu_r = np.array((0.3, 0.01, 0.1))
    link_forces(kin, 0, nu_r, np.array((0.0, 0.0, 0.0, 1.0) * 3), m.hm)
    point_forces_b(kin, 0, nu_r, m.hm)
    dropped_wrench(kin, 0, nu_r, m.hm)
    chain_momentum_terms(kin, m.chain.inertia, m.chain.frame_point)
    wrap_pi(4.0)
    six = pool.with_model("6dof")  # the 6-DOF kernel (six_dof_kernel.py), in the pool
    state6 = step(PlantState.initial(u_mps=0.3), gait_pwm_us(Gait(), 0.0), 0.02, six)
    step(state6, gait_pwm_us(Gait(), 0.02), 0.02, six)


def prune_stale_caches() -> list[Path]:
    """Delete the sibling cache directories of other source versions (compiled.py)."""
    stale = [p for p in CACHE_DIR.parent.glob("numba-*") if p.is_dir() and p != CACHE_DIR]
    for path in stale:
        shutil.rmtree(path, ignore_errors=True)
    return stale


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sitl_plant.compile", description=__doc__)
    parser.add_argument("--json", type=Path, help="write {compile_s, cache_dir} here")
    args = parser.parse_args(argv)
    prune_stale_caches()
    t0 = time.perf_counter()
    warm_up()
    seconds = time.perf_counter() - t0
    print(f"sitl_plant: compiled plant ready in {seconds:.1f} s (cache {CACHE_DIR})")
    if args.json is not None:
        args.json.write_text(json.dumps({"compile_s": seconds, "cache_dir": str(CACHE_DIR)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
