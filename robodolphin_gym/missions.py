"""The missions an episode flies: the paper's sine (eq. 16), or a random smooth path.

Both are made as the ground station makes the paper's mission (``sitl_runner.run``): from
the vehicle's estimated position and heading when the episode starts, along that heading,
as ``n_points`` waypoints over ``length_m``. The random paths stay inside the paper's
envelope, so that every one fits the 15 × 2 m pool from the default start (1 m into its
south end, on its centre line, facing north) and none bends more sharply than the paper's:

    offset(s) = a · Σ_i w_i [sin(2π s/λ_i + φ_i) − sin φ_i],   s ∈ [0, length]

three components with wavelengths λ_i ∈ [2.5, 10] m, weights w_i ∈ [0.2, 1] and phases
φ_i ∈ [0, 2π) drawn from the seed, scaled by a so that the largest offset is
A ∈ [0.2, 0.5] m (also drawn) and the largest curvature at most the paper's sine's,
A(2πN/L)² = 1.78 m⁻¹. The path starts on the vehicle (offset 0) at an angle to its heading,
as the paper's does (43° there).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from firmware_py.guidance.path import (
    DEFAULT_POINTS,
    PAPER_AMPLITUDE_M,
    PAPER_BODY_LENGTH_M,
    PAPER_LENGTH_M,
    PAPER_PERIODS,
    paper_path_for,
    sine_path,
)

FloatArray = npt.NDArray[np.float64]

PATHS = ("sine", "random")
# the paper's sine at its sharpest: A (2πN/L)² [1/m]
PAPER_MAX_CURVATURE_PER_M = (
    PAPER_AMPLITUDE_M * (2.0 * math.pi * PAPER_PERIODS / PAPER_LENGTH_M) ** 2
)
RANDOM_COMPONENTS = 3
RANDOM_WAVELENGTH_M = (2.5, 10.0)
RANDOM_WEIGHT = (0.2, 1.0)
RANDOM_AMPLITUDE_M = (0.2, PAPER_AMPLITUDE_M)
_FINE = 2001  # samples of the offset along the path, to bound its amplitude and curvature


def random_offsets(rng: np.random.Generator, s_m: FloatArray, length_m: float) -> FloatArray:
    """Cross-path offsets [m] at along-path distances ``s_m`` of one random smooth path
    (module docstring) over ``length_m`` [m], drawn from ``rng``."""
    wavelength = rng.uniform(*RANDOM_WAVELENGTH_M, RANDOM_COMPONENTS)
    weight = rng.uniform(*RANDOM_WEIGHT, RANDOM_COMPONENTS)
    phase = rng.uniform(0.0, 2.0 * math.pi, RANDOM_COMPONENTS)
    amplitude = rng.uniform(*RANDOM_AMPLITUDE_M)

    def shape(s: FloatArray) -> FloatArray:
        arg = 2.0 * math.pi * s[:, None] / wavelength[None, :] + phase[None, :]
        return np.asarray(np.sum(weight * (np.sin(arg) - np.sin(phase)), axis=1))

    fine = np.linspace(0.0, length_m, _FINE)
    y = shape(fine)
    d2y = np.gradient(np.gradient(y, fine), fine)
    scale = amplitude / max(float(np.max(np.abs(y))), 1e-9)
    # the scaled path's curvature a·y''/(1 + a²y'²)^1.5 is at most a·|y''| (equal at a crest)
    scale = min(scale, PAPER_MAX_CURVATURE_PER_M / max(float(np.max(np.abs(d2y))), 1e-9))
    return scale * shape(s_m)


def path_points(
    kind: str,
    x0_m: float,
    y0_m: float,
    heading_rad: float,
    rng: np.random.Generator,
    length_m: float | None = None,
    n_points: int = DEFAULT_POINTS,
    body_length_m: float = PAPER_BODY_LENGTH_M,
) -> FloatArray:
    """Waypoints (n, 2), NED [m], of a ``kind`` path ("sine": eq. 16 with the paper's
    A, N, L; "random": ``random_offsets``) from (x0, y0) along ``heading_rad`` — in the
    body lengths of a vehicle ``body_length_m`` long (the paper's, in metres, for its
    0.758 m dolphin; firmware_py.guidance.path.paper_path_for). ``length_m`` None: the
    paper's length in those body lengths."""
    amplitude, paper_length = paper_path_for(body_length_m)
    length = paper_length if length_m is None else length_m
    if kind == "sine":
        return sine_path(amplitude, PAPER_PERIODS, length, n_points, x0_m, y0_m, heading_rad)
    if kind != "random":
        raise ValueError(f"path must be one of {PATHS}, got {kind!r}")
    scale = amplitude / PAPER_AMPLITUDE_M  # 1 for the paper's dolphin
    s = np.linspace(0.0, length, n_points)
    across = random_offsets(rng, s / scale, length / scale) * scale
    c, si = math.cos(heading_rad), math.sin(heading_rad)
    return np.column_stack((x0_m + s * c - across * si, y0_m + s * si + across * c))
