"""Paired comparisons over seeds, with bootstrap confidence intervals.

Two configurations run with the same seed see the same sensor noise, the same plant and
the same mission, so the difference of their errors is paired: the seed-to-seed spread,
which is larger than most differences between controllers, cancels. A claim such as
"ALOS has a smaller error than LOS at 1.75 L" becomes the mean of the per-seed relative
differences (ALOS − LOS)/LOS with a 95 % percentile-bootstrap interval over the seeds
(Efron & Tibshirani 1993, ch. 13), and gets a verdict only when the interval excludes 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

BOOTSTRAP_RESAMPLES = 10_000
CONFIDENCE = 0.95
MIN_SEEDS_FOR_VERDICT = 3


@dataclass(frozen=True)
class PairedDifference:
    """a − b over paired seeds, relative to b."""

    label: str  # what is compared, e.g. "ALOS vs LOS at 1.75 L (full, no current)"
    n: int  # seeds with both runs
    mean_rel: float  # mean of (a_i − b_i)/b_i [-]
    low_rel: float  # 95 % bootstrap interval of that mean [-]
    high_rel: float
    mean_a_m: float  # the two configurations' mean errors [m]
    mean_b_m: float

    @property
    def excludes_zero(self) -> bool:
        # a bootstrap over fewer than three seeds has too few distinct resamples to mean much
        return self.n >= MIN_SEEDS_FOR_VERDICT and (self.high_rel < 0.0 or self.low_rel > 0.0)

    @property
    def verdict(self) -> str:
        """'a smaller', 'a larger' or 'no difference shown' (the interval contains 0)."""
        if not self.excludes_zero:
            return "no difference shown"
        return "a smaller" if self.high_rel < 0.0 else "a larger"

    def shown(self) -> str:
        """ "−18 % [−24, −11]" — the mean relative difference and its interval, in %."""
        if self.n == 0 or not math.isfinite(self.mean_rel):
            return "n/a"
        return f"{_signed(self.mean_rel)} % [{_signed(self.low_rel)}, {_signed(self.high_rel)}]"


def _signed(fraction: float) -> str:
    """A fraction as a signed whole percentage with a true minus sign: −18, +5, 0."""
    value = round(100.0 * fraction)
    if value == 0:
        return "0"
    return f"{'+' if value > 0 else '−'}{abs(value)}"


def bootstrap_mean_interval(
    values: Sequence[float], seed: int = 0, resamples: int = BOOTSTRAP_RESAMPLES
) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of the mean of ``values`` (resampled with
    replacement); deterministic for a given seed. One value gives (x, x)."""
    data = np.asarray(values, dtype=np.float64)
    if data.size == 0:
        return math.nan, math.nan
    if data.size == 1:
        return float(data[0]), float(data[0])
    rng = np.random.default_rng(seed)
    means = data[rng.integers(0, data.size, size=(resamples, data.size))].mean(axis=1)
    alpha = (1.0 - CONFIDENCE) / 2.0
    low, high = np.quantile(means, [alpha, 1.0 - alpha])
    return float(low), float(high)


def paired_difference(
    label: str, a_by_seed: dict[int, float], b_by_seed: dict[int, float]
) -> PairedDifference:
    """Compare configuration a with b over the seeds both have (errors in m, > 0)."""
    seeds = sorted(set(a_by_seed) & set(b_by_seed))
    pairs = [
        (a_by_seed[s], b_by_seed[s])
        for s in seeds
        if math.isfinite(a_by_seed[s]) and math.isfinite(b_by_seed[s]) and b_by_seed[s] > 0.0
    ]
    if not pairs:
        return PairedDifference(label, 0, math.nan, math.nan, math.nan, math.nan, math.nan)
    rel = [(a - b) / b for a, b in pairs]
    low, high = bootstrap_mean_interval(rel)
    return PairedDifference(
        label=label,
        n=len(pairs),
        mean_rel=float(np.mean(rel)),
        low_rel=low,
        high_rel=high,
        mean_a_m=float(np.mean([a for a, _ in pairs])),
        mean_b_m=float(np.mean([b for _, b in pairs])),
    )
