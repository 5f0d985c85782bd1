"""Mapping functions: heading error → CPG targets, eq. (14) and (15) of the paper.

Both take the heading *error* e = wrap(χ_d − ψ) [rad] (DESIGN.md: the paper's χ_d there is
the error, not the heading). A positive error asks for a turn to starboard, which a positive
yaw-joint offset produces (docs/interface.md). Which of the CPG's joints steer and which
propel is the vehicle's (its frame, firmware_py/frame.py): the paper's dolphin steers with
J1, J3, J4 and scales the fluke's J5–J7; an eel may steer and propel with every joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

Joints = tuple[float, ...]  # one value per gait joint (the dolphin's J1–J7) [rad]


@dataclass(frozen=True)
class MappingConfig:
    """Mapping tuning, SI units. Defaults: the paper's dolphin.

    k_per_rad : k, gradient of eq. (14) [1/rad]; tanh(k·e) reaches 0.76 at e = 1/k.
    yaw_max_rad : X_i of each steering joint [rad]; the paper uses 30° for J1, J3, J4.
    amp_max_rad : R_i of each gait joint [rad]; the paper swims with R5, R6, R7 = 20°, 40°,
        60° and the other joints still.
    amplitude_control : True applies eq. (15); False swims at the full amplitude R_i
        ("maximum amplitude" in the paper's Table II).
    gauss_b_rad, gauss_c_rad : b, c of eq. (15) [rad]; the paper uses b = 1.0, c = 0.0.
    steering : positions among the gait joints of the joints eq. (14) offsets (J1, J3, J4).
    propulsion : positions of the joints whose amplitude eq. (15) scales (J5, J6, J7).
    """

    k_per_rad: float = 1.0
    yaw_max_rad: tuple[float, ...] = (math.radians(30.0),) * 3
    amp_max_rad: tuple[float, ...] = tuple(
        math.radians(a) for a in (0.0, 0.0, 0.0, 0.0, 20.0, 40.0, 60.0)
    )
    amplitude_control: bool = True
    gauss_b_rad: float = 1.0
    gauss_c_rad: float = 0.0
    steering: tuple[int, ...] = (0, 2, 3)
    propulsion: tuple[int, ...] = (4, 5, 6)
    # per gait joint: does eq. (15) scale it? (derived once, for the tick)
    propelling: tuple[bool, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = len(self.amp_max_rad)
        if len(self.yaw_max_rad) != len(self.steering):
            raise ValueError(
                f"yaw_max_rad needs one value per steering joint ({len(self.steering)})"
            )
        if not all(0 <= k < n for k in (*self.steering, *self.propulsion)):
            raise ValueError(f"steering and propulsion positions must lie in 0..{n - 1}")
        if not self.gauss_b_rad > 0.0:
            raise ValueError(f"Gaussian width b must be positive, got {self.gauss_b_rad}")
        object.__setattr__(self, "propelling", tuple(k in self.propulsion for k in range(n)))


def yaw_offsets(heading_error_rad: float, cfg: MappingConfig) -> tuple[float, ...]:
    """Eq. (14): X̄_i = (e^{2k·e} − 1)/(e^{2k·e} + 1)·X_i = tanh(k·e)·X_i for each steering
    joint [rad]."""
    gain = math.tanh(cfg.k_per_rad * heading_error_rad)
    return tuple(gain * x for x in cfg.yaw_max_rad)


def fluke_gain(heading_error_rad: float, cfg: MappingConfig) -> float:
    """Eq. (15)'s factor exp(−½((e − c)/b)²) in (0, 1]; 1 when amplitude control is off."""
    if not cfg.amplitude_control:
        return 1.0
    z = (heading_error_rad - cfg.gauss_c_rad) / cfg.gauss_b_rad
    return math.exp(-0.5 * z * z)


def cpg_targets(
    heading_error_rad: float, cfg: MappingConfig, amplitude_error_rad: float | None = None
) -> tuple[Joints, Joints]:
    """Targets of the body CPG for one heading error: (R̄, X̄), one value per gait joint each
    [rad] (the dolphin's J1–J7).

    Amplitudes of the propelling joints (the fluke's J5–J7) follow eq. (15) and the other
    joints keep their configured amplitude; offsets of the steering joints (the yaw joints
    J1, J3, J4) follow eq. (14), the others are centred. Eq. 15 takes
    ``amplitude_error_rad`` when it is given (the bend ahead, firmware_py/steering.py), else
    the heading error as the paper does.
    """
    if not math.isfinite(heading_error_rad):
        raise ValueError(f"heading error must be finite, got {heading_error_rad}")
    amp_input = heading_error_rad if amplitude_error_rad is None else amplitude_error_rad
    if not math.isfinite(amp_input):
        raise ValueError(f"amplitude input must be finite, got {amp_input}")
    gain = fluke_gain(amp_input, cfg)
    amplitude = tuple(
        a * gain if scaled else a for a, scaled in zip(cfg.amp_max_rad, cfg.propelling, strict=True)
    )
    offset = [0.0] * len(cfg.amp_max_rad)
    for i, value in zip(cfg.steering, yaw_offsets(heading_error_rad, cfg), strict=True):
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
        a * gain if scaled else a for a, scaled in zip(cfg.amp_max_rad, cfg.propelling, strict=True)
    )
    shifted = list(offset)
    for i, limit in zip(cfg.steering, cfg.yaw_max_rad, strict=True):
        shifted[i] = min(max(offset[i] + residual.offset * limit, -limit), limit)
    return amplitude, tuple(shifted)
