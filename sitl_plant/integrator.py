"""The ONE integrator of the plant: classic fixed-step 4th-order Runge–Kutta.

    k1 = f(x, u₁), k2 = f(x + h/2 k1, u₂), k3 = f(x + h/2 k2, u₃), k4 = f(x + h k3, u₄)
    x⁺ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)

`rk4_step` holds the input constant (u₁ = … = u₄ = u: zero-order hold of the PWM).
`rk4_step_staged` takes one input per stage: the plant uses it for the body, driven by the
servos' own RK4 stage values (recorded with `record=True`). Because the servos do not depend
on the body, this cascade is exactly the coupled RK4 step of [η, ν, θ] (a test checks it);
it lets the joint-only kinematics of all four stages be computed as one batch.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TypeVar

import numpy as np

U = TypeVar("U")


def rk4_step(
    f: Callable[[np.ndarray, U], np.ndarray], x: np.ndarray, u: U, h_s: float
) -> np.ndarray:
    """Advance ẋ = f(x, u) by one step h_s [s] with u held; returns a new array."""
    return rk4_step_staged(f, x, (u, u, u, u), h_s)


def rk4_step_staged(
    f: Callable[[np.ndarray, U], np.ndarray],
    x: np.ndarray,
    u_stages: Sequence[U],
    h_s: float,
) -> np.ndarray:
    """One RK4 step with input u_stages[i] at stage i (i = 0..3); returns a new array."""
    k1 = f(x, u_stages[0])
    k2 = f(x + (0.5 * h_s) * k1, u_stages[1])
    k3 = f(x + (0.5 * h_s) * k2, u_stages[2])
    k4 = f(x + h_s * k3, u_stages[3])
    x_next: np.ndarray = x + (h_s / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    return x_next


def rk4_stages(
    f: Callable[[np.ndarray, U], np.ndarray], x: np.ndarray, u: U, h_s: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`rk4_step` that also returns its stage states and slopes, each (4, n).

    Returns (x⁺, [x, x + h/2 k1, x + h/2 k2, x + h k3], [k1, k2, k3, k4]).
    """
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
