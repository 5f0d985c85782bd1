"""Guidance: waypoint paths and LOS / ALOS path following (paper eq. 7–12, 16)."""

from firmware_py.body import BODY_LENGTH_M
from firmware_py.guidance.los import (
    GuidanceConfig,
    GuidanceOutput,
    GuidanceState,
    LosGuidance,
    Switching,
    los_step,
)
from firmware_py.guidance.path import WaypointPath, sine_path

__all__ = [
    "BODY_LENGTH_M",
    "GuidanceConfig",
    "GuidanceOutput",
    "GuidanceState",
    "LosGuidance",
    "Switching",
    "WaypointPath",
    "los_step",
    "sine_path",
]
