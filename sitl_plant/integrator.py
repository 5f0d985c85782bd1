"""The ONE integrator of the plant: classic fixed-step 4th-order Runge–Kutta.

    k1 = f(x, u₁), k2 = f(x + h/2 k1, u₂), k3 = f(x + h/2 k2, u₃), k4 = f(x + h k3, u₄)
    x⁺ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)

`rk4_step` holds the input constant (u₁ = … = u₄ = u: zero-order hold of the PWM).
`rk4_step_staged` takes one input per stage: the plant uses it for the body, driven by the
servos' own RK4 stage values (recorded by `rk4_stages`). Because the servos do not depend
on the body, this cascade is exactly the coupled RK4 step of [η, ν, θ] (a test checks it);
it lets the joint-only kinematics of all four stages be computed as one batch.

Compiled (compiled.py): each form is made for one right-hand side f(x, u) -> ẋ, itself a
compiled function, and compiled with it (`rk4_step_for(f)` …), so that f is called
directly. (A compiled function handed another as an argument value could not be cached.)
They are not cached themselves: the functions that call them are, with them inside.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import numba
import numpy as np

U = TypeVar("U")
Rhs = Callable[[np.ndarray, Any], np.ndarray]


def rk4_step_staged_for(f: Rhs) -> Callable[[np.ndarray, Sequence[Any], float], np.ndarray]:
    """rk4_step_staged(x, u_stages, h_s): one RK4 step of ẋ = f(x, u) with input
    u_stages[i] at stage i (i = 0..3), h_s [s]; returns a new array."""

    @numba.njit
    def rk4_step_staged(x: np.ndarray, u_stages: Sequence[Any], h_s: float) -> np.ndarray:
        k1 = f(x, u_stages[0])
        k2 = f(x + (0.5 * h_s) * k1, u_stages[1])
        k3 = f(x + (0.5 * h_s) * k2, u_stages[2])
        k4 = f(x + h_s * k3, u_stages[3])
        x_next: np.ndarray = x + (h_s / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        return x_next

    return rk4_step_staged


def rk4_step_for(f: Rhs) -> Callable[[np.ndarray, Any, float], np.ndarray]:
    """rk4_step(x, u, h_s): one RK4 step of ẋ = f(x, u) with u held; returns a new array."""
    staged = rk4_step_staged_for(f)

    @numba.njit
    def rk4_step(x: np.ndarray, u: Any, h_s: float) -> np.ndarray:
        return staged(x, (u, u, u, u), h_s)

    return rk4_step


def rk4_stages_for(
    f: Rhs,
) -> Callable[[np.ndarray, Any, float], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """rk4_stages(x, u, h_s): `rk4_step` that also returns its stage states and slopes,
    each (4, n): (x⁺, [x, x + h/2 k1, x + h/2 k2, x + h k3], [k1, k2, k3, k4])."""

    @numba.njit
    def rk4_stages(x: np.ndarray, u: Any, h_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        xs = np.empty((4, x.shape[0]))
        ks = np.empty((4, x.shape[0]))
        xs[0] = x
        ks[0] = f(x, u)
        xs[1] = x + (0.5 * h_s) * ks[0]
        ks[1] = f(xs[1], u)
        xs[2] = x + (0.5 * h_s) * ks[1]
        ks[2] = f(xs[2], u)
        xs[3] = x + h_s * ks[2]
        ks[3] = f(xs[3], u)
        return x + (h_s / 6.0) * (ks[0] + 2.0 * (ks[1] + ks[2]) + ks[3]), xs, ks

    return rk4_stages
