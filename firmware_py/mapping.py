"""Mapping functions: heading error → CPG targets, eq. (14) and (15) of the paper.

Both take the heading *error* e = wrap(χ_d − ψ) [rad] (DESIGN.md: the paper's χ_d there is
the error, not the heading). A positive error asks for a turn to starboard, which a positive
yaw-joint offset produces (docs/interface.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from firmware_py.joints import FLUKE_JOINTS, N_BODY_JOINTS, YAW_JOINTS, index

Joints = tuple[float, ...]  # one value per body joint J1–J7 [rad]
_FLUKE = tuple(j in FLUKE_JOINTS for j in range(1, N_BODY_JOINTS + 1))  # eq. (15) scales these
_YAW = tuple(index(j) for j in YAW_JOINTS)  # where eq. (14)'s three offsets go


@dataclass(frozen=True)
class MappingConfig:
    """Mapping tuning, SI units.

    k_per_rad : k, gradient of eq. (14) [1/rad]; tanh(k·e) reaches 0.76 at e = 1/k.
    yaw_max_rad : X_i for J1, J3, J4 [rad]; the paper uses 30° each.
    amp_max_rad : R_i for J1…J7 [rad]; the paper swims with R5, R6, R7 = 20°, 40°, 60° and
        the other joints still.
    amplitude_control : True applies eq. (15); False swims at the full amplitude R_i
        ("maximum amplitude" in the paper's Table II).
    gauss_b_rad, gauss_c_rad : b, c of eq. (15) [rad]; the paper uses b = 1.0, c = 0.0.
    """

    k_per_rad: float = 1.0
    yaw_max_rad: tuple[float, float, float] = (math.radians(30.0),) * 3
    amp_max_rad: tuple[float, ...] = tuple(
        math.radians(a) for a in (0.0, 0.0, 0.0, 0.0, 20.0, 40.0, 60.0)
    )
    amplitude_control: bool = True
    gauss_b_rad: float = 1.0
    gauss_c_rad: float = 0.0

    def __post_init__(self) -> None:
        if len(self.amp_max_rad) != N_BODY_JOINTS:
            raise ValueError(f"amp_max_rad needs {N_BODY_JOINTS} values")
        if not self.gauss_b_rad > 0.0:
            raise ValueError(f"Gaussian width b must be positive, got {self.gauss_b_rad}")


def yaw_offsets(heading_error_rad: float, cfg: MappingConfig) -> tuple[float, float, float]:
    """Eq. (14): X̄_i = (e^{2k·e} − 1)/(e^{2k·e} + 1)·X_i = tanh(k·e)·X_i for J1, J3, J4 [rad]."""
    gain = math.tanh(cfg.k_per_rad * heading_error_rad)
    return (gain * cfg.yaw_max_rad[0], gain * cfg.yaw_max_rad[1], gain * cfg.yaw_max_rad[2])


def fluke_gain(heading_error_rad: float, cfg: MappingConfig) -> float:
    """Eq. (15)'s factor exp(−½((e − c)/b)²) in (0, 1]; 1 when amplitude control is off."""
    if not cfg.amplitude_control:
        return 1.0
    z = (heading_error_rad - cfg.gauss_c_rad) / cfg.gauss_b_rad
    return math.exp(-0.5 * z * z)


def cpg_targets(
    heading_error_rad: float, cfg: MappingConfig, amplitude_error_rad: float | None = None
) -> tuple[Joints, Joints]:
    """Targets of the body CPG for one heading error: (R̄, X̄), 7 values each [rad].

    Amplitudes of the fluke joints J5–J7 follow eq. (15) and the other joints keep their
    configured amplitude; offsets of the yaw joints J1, J3, J4 follow eq. (14), the pitch
    joints are centred. Eq. 15 takes ``amplitude_error_rad`` when it is given (the bend
    ahead, firmware_py/steering.py), else the heading error as the paper does.
    """
    if not math.isfinite(heading_error_rad):
        raise ValueError(f"heading error must be finite, got {heading_error_rad}")
    amp_input = heading_error_rad if amplitude_error_rad is None else amplitude_error_rad
    if not math.isfinite(amp_input):
        raise ValueError(f"amplitude input must be finite, got {amp_input}")
    gain = fluke_gain(amp_input, cfg)
    amplitude = tuple(
        a * gain if fluke else a for a, fluke in zip(cfg.amp_max_rad, _FLUKE, strict=True)
    )
    offset = [0.0] * N_BODY_JOINTS
    for i, value in zip(_YAW, yaw_offsets(heading_error_rad, cfg), strict=True):
        offset[i] = value
    return amplitude, tuple(offset)


@dataclass(frozen=True)
class MappingResidual:
    """A residual on eq. 14–15 — a learned mapping function's, or a learning agent's
    (``robodolphin_gym``'s Mapping-v0): the yaw offsets become X̄_i + ``offset``·X_i,
    within ±X_i, and the fluke factor of eq. 15 becomes g + ``gain``, within [0, 1]. Zero
    for both is the paper's mapping exactly."""

    offset: float = 0.0  # [-], a fraction of each X_i; + turns to starboard
    gain: float = 0.0  # [-], added to eq. 15's factor exp(−½((e − c)/b)²)


def residual_targets(
    heading_error_rad: float,
    cfg: MappingConfig,
    amplitude_error_rad: float | None,
    residual: MappingResidual,
) -> tuple[Joints, Joints]:
    """``cpg_targets`` with ``residual`` added (the class docstring)."""
    amplitude, offset = cpg_targets(heading_error_rad, cfg, amplitude_error_rad)
    if residual.offset == 0.0 and residual.gain == 0.0:
        return amplitude, offset
    amp_input = heading_error_rad if amplitude_error_rad is None else amplitude_error_rad
    gain = min(max(fluke_gain(amp_input, cfg) + residual.gain, 0.0), 1.0)
    amplitude = tuple(
        a * gain if fluke else a for a, fluke in zip(cfg.amp_max_rad, _FLUKE, strict=True)
    )
    shifted = list(offset)
    for i, limit in zip(_YAW, cfg.yaw_max_rad, strict=True):
        shifted[i] = min(max(offset[i] + residual.offset * limit, -limit), limit)
    return amplitude, tuple(shifted)
