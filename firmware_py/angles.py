"""Angle helpers shared by every stage of the controller."""

from __future__ import annotations

import math

TWO_PI = 2.0 * math.pi


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to (−π, π] [rad].

    ``math.remainder`` is exact, so wrapping never adds rounding error; it returns −π for odd
    multiples of −π, which is moved to +π so that the interval is half-open on the left.
    NaN stays NaN (the caller decides what an invalid angle means).
    """
    wrapped = math.remainder(angle_rad, TWO_PI)
    if wrapped <= -math.pi:
        wrapped += TWO_PI
    return wrapped
