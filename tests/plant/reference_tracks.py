"""Reference tracks of the plant: three 60 s open-loop runs, stored once, compared ever after.

The plant's physics is settled (issue 12); issue 19 only changes how fast `plant.step` runs.
These runs pin what it computes: each is the paper's gait (sitl_plant/gait.py) with the yaw
offset changed half way, so the body swims straight, then turns, meets walls or a current:

* ``pool_full``  — the default full model in the paper's pool, from (9, 0.7) m heading
  north at 0.1 m/s; offset 0° for 30 s — it reaches the north wall — then 30°: it turns
  along the wall (contacts counted in the track);
* ``pool_paper`` — the same in the paper model (eq. 1–5 as written);
* ``current``    — the full model in open water with a 0.1 m/s current from the south-west
  (north 0.06, east 0.08 m/s), from a 15° heading; offset −20° for 30 s, then +30°.

Each row of a track is taken every ``EVERY`` control periods: time [µs], η (3), ν (3),
θ (9), θ̇ (9), the foil states (12) and the wall contacts so far.

    python -m tests.plant.reference_tracks     # rewrite tests/plant/data/reference_tracks.npz

Rewrite it only when the physics is meant to change, and say so in the commit: the file is
what "the results did not drift" is measured against (tests/plant/test_reference_tracks.py).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from sitl_plant import Gait, PlantConfig, PlantState, gait_pwm_us, step
from sitl_plant.world import WorldConfig

FIXTURE = Path(__file__).parent / "data" / "reference_tracks.npz"
DURATION_S = 60.0
EVERY = 10  # one row per 0.2 s of the 20 ms control period
COLUMNS = (
    "time_usec",
    *("x_m", "y_m", "psi_rad"),
    *("u_mps", "v_mps", "r_radps"),
    *(f"theta{j}_rad" for j in range(1, 10)),
    *(f"theta_dot{j}_radps" for j in range(1, 10)),
    *(f"foil{j}" for j in range(12)),
    "wall_contacts",
)


def _gait_switching(first_deg: float, second_deg: float) -> Callable[[float], np.ndarray]:
    """The paper's gait at offset `first_deg`, then `second_deg` from half way on."""
    first, second = Gait(yaw_offset_deg=first_deg), Gait(yaw_offset_deg=second_deg)

    def pwm(t_s: float) -> np.ndarray:
        return gait_pwm_us(first if t_s < 0.5 * DURATION_S else second, t_s)

    return pwm


def scenarios() -> dict[str, tuple[PlantConfig, PlantState, Callable[[float], np.ndarray]]]:
    """Name → (config, initial state, pulses as a function of time)."""
    pool = PlantConfig()
    current = replace(pool, world=WorldConfig.open_water(current_n_mps=(0.06, 0.08)))
    near_wall = PlantState.initial(x_m=9.0, y_m=0.7, u_mps=0.1)
    return {
        "pool_full": (pool, near_wall, _gait_switching(0.0, 30.0)),
        "pool_paper": (pool.with_model("paper"), near_wall, _gait_switching(0.0, 30.0)),
        "current": (
            current,
            PlantState.initial(x_m=0.0, y_m=0.0, psi_rad=np.radians(15.0)),
            _gait_switching(-20.0, 30.0),
        ),
    }


def row(state: PlantState) -> np.ndarray:
    """One track row (the COLUMNS) of a state."""
    return np.concatenate(
        (
            [float(state.time_usec)],
            state.eta,
            state.nu,
            state.theta_rad,
            state.theta_dot_radps,
            state.foil_states,
            [float(state.wall_contacts)],
        )
    )


def run(name: str) -> np.ndarray:
    """The track of scenario `name`, (rows, len(COLUMNS)), the initial state first."""
    config, state, pwm = scenarios()[name]
    dt = config.control_period_s
    n = round(DURATION_S / dt)
    rows = [row(state)]
    for k in range(n):
        state = step(state, pwm(k * dt), dt, config)
        if (k + 1) % EVERY == 0:
            rows.append(row(state))
    return np.array(rows)


def main() -> int:
    FIXTURE.parent.mkdir(parents=True, exist_ok=True)
    tracks = {name: run(name) for name in scenarios()}
    np.savez_compressed(FIXTURE, columns=np.array(COLUMNS), **tracks)
    for name, track in tracks.items():
        print(
            f"{name}: {track.shape[0]} rows, final x, y = {track[-1, 1]:.4f}, "
            f"{track[-1, 2]:.4f} m, wall contacts {int(track[-1, -1])}"
        )
    print(f"wrote {FIXTURE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
