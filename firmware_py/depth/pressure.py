"""A pressure reading → a depth: d = (p − p_surface) / (ρ g), the hydrostatic law.

ArduSub does the same with its external Bar30 (TE MS5837-30BA): it takes the pressure at the
surface as zero depth and the water's density from a parameter (fresh or salt water). The
reading is plausible only inside the sensor's range, 0–30 bar absolute (the 30BA's, its
datasheet): NaN, infinities and anything outside are not readings — the filter counts them
and ignores them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

STANDARD_GRAVITY_MPS2 = 9.80665
SENSOR_MIN_HPA = 0.0  # MS5837-30BA range: 0–30 bar absolute
SENSOR_MAX_HPA = 30_000.0


@dataclass(frozen=True)
class PressureConfig:
    surface_hpa: float = 1013.25  # the pressure at zero depth [hPa] (DPT_P_SURF)
    rho_kgpm3: float = 998.2  # the water's density [kg/m³] (DPT_RHO; fresh water, 20 °C)

    def __post_init__(self) -> None:
        if not (self.rho_kgpm3 > 0.0 and plausible_pressure(self.surface_hpa)):
            raise ValueError(f"pressure configuration out of range: {self}")


def plausible_pressure(p_hpa: float) -> bool:
    """A finite pressure inside the sensor's range."""
    return math.isfinite(p_hpa) and SENSOR_MIN_HPA < p_hpa <= SENSOR_MAX_HPA


def depth_from_pressure(p_hpa: float, cfg: PressureConfig) -> float:
    """The depth [m] (+ down) of a reading ``p_hpa`` [hPa]; NaN when it is not plausible."""
    if not plausible_pressure(p_hpa):
        return math.nan
    return (p_hpa - cfg.surface_hpa) * 100.0 / (cfg.rho_kgpm3 * STANDARD_GRAVITY_MPS2)
