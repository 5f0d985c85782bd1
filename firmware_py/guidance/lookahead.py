"""How long the look-ahead Δ is: fixed (the paper), adaptive (Lekkas & Fossen), or learned.

``LOS_DELTA_MODE`` chooses:

* ``FIXED`` (0, the paper): Δ = ``LOS_DELTA_L`` · L at every tick.
* ``ADAPTIVE`` (1): the time-varying look-ahead of Lekkas & Fossen (2012, "A time-varying
  lookahead distance guidance law for path following", IFAC MCMC), short when the vehicle
  is far from the path (it turns towards it firmly) and long on it (it follows smoothly)::

      Δ(y_e) = (Δmax − Δmin) · exp(−γ_Δ · y_e²) + Δmin

  with Δmin, Δmax in body lengths (``LOS_DMIN_L``, ``LOS_DMAX_L``) and γ_Δ per square body
  length (``LOS_DGAMMA``), so that y_e/L enters: the same law fits any body.
* ``LEARNED`` (2): a policy's look-ahead (``firmware_py.learned.mlp``): every decision period
  its MLP maps the observation of ``firmware_py.learned.observation`` to an action a in
  [−1, 1], and Δ = base · ``scale_of_action(a)``.

An action becomes a look-ahead in one of two ways, both here so that the learning
environment and the firmware read an action alike:

* ``residual`` — Δ = base · ratio^a: a = 0 is the base law itself, bit for bit (ratio⁰ = 1),
  so that exploration starts from the controller that flies; a = ±1 multiplies it by
  ratio^±1.
* ``absolute`` — Δ/L = exp(ln lo + (a + 1)/2 · (ln hi − ln lo)): a spans [lo, hi] L evenly
  in log(Δ) (a factor of two costs the same action whatever Δ is).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum


class LookaheadMode(IntEnum):
    """Where Δ comes from (``LOS_DELTA_MODE``)."""

    FIXED = 0  # the paper: LOS_DELTA_L
    ADAPTIVE = 1  # Lekkas & Fossen (2012): Δ(y_e)
    LEARNED = 2  # a policy file (dolphin-fw --policy FILE)


@dataclass(frozen=True)
class AdaptiveLookahead:
    """Lekkas & Fossen's law in SI units: Δmin ≤ Δmax [m], γ_Δ ≥ 0 [1/m²]."""

    min_m: float
    max_m: float
    gamma_per_m2: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.min_m) and 0.0 < self.min_m <= self.max_m):
            raise ValueError(f"adaptive look-ahead needs 0 < Δmin ≤ Δmax, got {self}")
        if not (math.isfinite(self.max_m) and math.isfinite(self.gamma_per_m2)):
            raise ValueError(f"adaptive look-ahead needs finite values, got {self}")
        if self.gamma_per_m2 < 0.0:
            raise ValueError(f"γ_Δ must be ≥ 0, got {self.gamma_per_m2}")


def adaptive_lookahead(cross_track_m: float, law: AdaptiveLookahead) -> float:
    """Δ(y_e) = (Δmax − Δmin)·exp(−γ_Δ·y_e²) + Δmin [m] (Lekkas & Fossen 2012)."""
    return (law.max_m - law.min_m) * math.exp(
        -law.gamma_per_m2 * cross_track_m * cross_track_m
    ) + law.min_m


def residual_scale(action: float, ratio: float) -> float:
    """Δ / base for a residual action a ∈ [−1, 1]: ratio^a (exactly 1 at a = 0)."""
    return float(ratio**action)


def absolute_lookahead_L(action: float, low_L: float, high_L: float) -> float:
    """Δ/L for an absolute action a ∈ [−1, 1]: log-even over [low_L, high_L]."""
    a = min(max(action, -1.0), 1.0)
    log_low, log_high = math.log(low_L), math.log(high_L)
    return math.exp(log_low + 0.5 * (a + 1.0) * (log_high - log_low))
