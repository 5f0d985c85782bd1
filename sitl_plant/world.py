"""Stage 5 — world: water, current and the pool walls.

The paper's pool (§IV-A) is 15 m × 2 m × 0.45 m; in NED it spans x ∈ [0, 15] m (north),
y ∈ [0, 2] m (east) (docs/interface.md). The 3-DOF model has no depth, so the 0.45 m is
recorded but does not act. The current is uniform and constant in NED, zero by default.

Walls are a position constraint applied after every integration substep: the body is
translated back by the deepest penetration of any hull outline point (nose, joints, tail
tip, flipper tips) and the velocity component into that wall is removed (inelastic,
frictionless contact). Because the pool is a convex box and the correction is computed from
positions, not from a swept test, no speed and no step size can carry the robot through a
wall (no tunnelling). Each new contact (rising edge) is counted.

Maneuvering trials need open water (a turning circle does not fit in 2 m):
`WorldConfig.open_water()` disables the walls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from sitl_plant.compiled import jit, jit_inline


@dataclass(frozen=True)
class WorldConfig:
    """Water and pool."""

    rho_kg_m3: float = 1000.0  # water density [kg/m³]; paper §II-B (0: vacuum, for tests)
    walls: bool = True  # False = open water (maneuvering trials)
    x_min_m: float = 0.0  # pool wall, south [m] NED; paper §IV-A / interface.md
    x_max_m: float = 15.0  # pool wall, north [m]; paper §IV-A (15 m long)
    y_min_m: float = 0.0  # pool wall, west [m]
    y_max_m: float = 2.0  # pool wall, east [m]; paper §IV-A (2 m wide)
    depth_m: float = 0.45  # pool depth [m]; paper §IV-A; not used by the 3-DOF model
    current_n_mps: tuple[float, float] = (0.0, 0.0)  # uniform current [north, east] [m/s]

    def __post_init__(self) -> None:
        if self.walls and not (self.x_min_m < self.x_max_m and self.y_min_m < self.y_max_m):
            raise ValueError("pool bounds must satisfy min < max")
        if not self.rho_kg_m3 >= 0.0:  # 0: vacuum, for the momentum-conservation tests
            raise ValueError("water density must be ≥ 0")

    @classmethod
    def open_water(cls, current_n_mps: tuple[float, float] = (0.0, 0.0)) -> WorldConfig:
        """Unbounded water (no walls), e.g. for maneuvering trials."""
        return replace(cls(), walls=False, current_n_mps=current_n_mps)


class WorldModel(NamedTuple):
    """The constants of `WorldConfig` as the compiled step takes them."""

    walls: bool
    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float
    current_n_mps: tuple[float, float]  # [north, east] [m/s]
    has_current: bool  # current_n_mps ≠ (0, 0)


def build_world_model(cfg: WorldConfig) -> WorldModel:
    """The pool and current of `cfg` (ρ goes into the hydrodynamic and inertia models)."""
    current = (float(cfg.current_n_mps[0]), float(cfg.current_n_mps[1]))
    return WorldModel(
        cfg.walls,
        cfg.x_min_m,
        cfg.x_max_m,
        cfg.y_min_m,
        cfg.y_max_m,
        current,
        current != (0.0, 0.0),
    )


@jit_inline
def current_b(psi_rad: float, world: WorldModel) -> tuple[float, float]:
    """The uniform NED current in {b}, (u_c, v_c) [m/s]: v_c^b = R(ψ)ᵀ v_c^n."""
    cn, ce = world.current_n_mps
    c = math.cos(psi_rad)
    s = math.sin(psi_rad)
    return (c * cn + s * ce, -s * cn + c * ce)


class WallResult(NamedTuple):
    """Outcome of `enforce_walls`."""

    eta: np.ndarray  # (3,) corrected pose [m, m, rad]
    nu: np.ndarray  # (3,) corrected velocity [m/s, m/s, rad/s]
    contact: bool  # True if any outline point touched or crossed a wall


@jit
def may_touch(eta: np.ndarray, reach_m: float, world: WorldModel) -> bool:
    """False if no point within reach_m of the body origin can touch a wall (cheap test)."""
    if not world.walls:
        return False
    x, y = eta[0], eta[1]
    return not (
        world.x_min_m + reach_m < x < world.x_max_m - reach_m
        and world.y_min_m + reach_m < y < world.y_max_m - reach_m
    )


@jit
def enforce_walls(
    eta: np.ndarray, nu: np.ndarray, hull_b: np.ndarray, world: WorldModel
) -> WallResult:
    """Project the body back inside the pool; remove the velocity into the wall.

    hull_b: (n, 3) outline points in {b} [m] (only x, y are used).
    """
    if not world.walls:
        return WallResult(eta, nu, False)
    c = math.cos(eta[2])
    s = math.sin(eta[2])
    px_min = py_min = math.inf
    px_max = py_max = -math.inf
    for i in range(hull_b.shape[0]):
        px = eta[0] + c * hull_b[i, 0] - s * hull_b[i, 1]
        py = eta[1] + s * hull_b[i, 0] + c * hull_b[i, 1]
        px_min, px_max = min(px_min, px), max(px_max, px)
        py_min, py_max = min(py_min, py), max(py_max, py)
    dx = max(0.0, world.x_min_m - px_min) - max(0.0, px_max - world.x_max_m)
    dy = max(0.0, world.y_min_m - py_min) - max(0.0, py_max - world.y_max_m)
    if dx == 0.0 and dy == 0.0:
        return WallResult(eta, nu, False)
    vn = c * nu[0] - s * nu[1]
    ve = s * nu[0] + c * nu[1]
    if (dx > 0.0 and vn < 0.0) or (dx < 0.0 and vn > 0.0):
        vn = 0.0
    if (dy > 0.0 and ve < 0.0) or (dy < 0.0 and ve > 0.0):
        ve = 0.0
    eta_c = np.array((eta[0] + dx, eta[1] + dy, eta[2]))
    nu_c = np.array((c * vn + s * ve, -s * vn + c * ve, nu[2]))
    return WallResult(eta_c, nu_c, True)
