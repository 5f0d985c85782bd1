"""Local NED [m] ↔ WGS84 latitude/longitude, flat-earth about the home position.

The one definition of the local frame: the firmware's telemetry and mission server and the
ground station (``groundstation``, which imports it: pure arithmetic, no I/O) use it alike.

The pool is a few metres across, so a local tangent-plane (equirectangular) projection about
home is exact to far below the sensor noise::

    north = (φ − φ0) · (R_N(φ0) + h0)
    east  = wrap(λ − λ0) · (R_E(φ0) + h0) · cos φ0

with the WGS84 meridian radius R_N = a(1 − e²)/(1 − e² sin² φ0)^(3/2) and prime-vertical radius
R_E = a/√(1 − e² sin² φ0). Both directions use the same scale factors, so a round trip is exact
to float64 rounding; the relative distortion at distance d is about (d/R)·tan φ0, 3·10⁻⁴ at
2 km and 47° (``MAX_RANGE_M`` bounds what the mission server accepts).

Home comes from parameters. MAVLink parameters are float32 on the wire, and a float32 holding
47.3977° has a step of 3.8·10⁻⁶° (0.4 m), so each coordinate is split into whole degrees (an
INT parameter, exact) and a fraction of a degree (a FLOAT parameter below 1 in magnitude, whose
float32 step is at most 6·10⁻⁸°, 7 mm): latitude = HOME_LAT_DEG + HOME_LAT_FRAC.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

WGS84_A_M = 6378137.0  # semi-major axis [m]
WGS84_F = 1.0 / 298.257223563  # flattening [-]
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)  # first eccentricity squared [-]
# The flat-earth scale factors degenerate towards the poles. (The HOME_* parameters keep
# the vehicle's own home within ±86°; a ground station may serve a vehicle nearer a pole.)
MAX_ABS_LAT_DEG = 89.0
MAX_RANGE_M = 2000.0  # farthest waypoint from home the mission server accepts [m]
E7 = 1e7  # MAVLink *_INT messages carry degrees × 1e7


def wrap_lon_deg(lon_deg: float) -> float:
    """Longitude wrapped to [−180, 180) [deg]."""
    return (lon_deg + 180.0) % 360.0 - 180.0


@dataclass(frozen=True)
class Home:
    """The origin of the local NED frame: WGS84 latitude/longitude [deg], altitude AMSL [m]."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0

    def __post_init__(self) -> None:
        values = (self.lat_deg, self.lon_deg, self.alt_m)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"home must be finite, got {values}")
        if abs(self.lat_deg) >= MAX_ABS_LAT_DEG:
            raise ValueError(f"home latitude {self.lat_deg}° too close to a pole")
        object.__setattr__(self, "lon_deg", wrap_lon_deg(self.lon_deg))

    @staticmethod
    def from_e7(lat_e7: int, lon_e7: int, alt_mm: int = 0) -> Home:
        """Home from HOME_POSITION / GLOBAL_POSITION_INT fields (deg × 1e7, mm)."""
        return Home(lat_e7 / E7, lon_e7 / E7, alt_mm / 1000.0)

    @staticmethod
    def parse(text: str) -> Home:
        """``"LAT,LON[,ALT]"`` in degrees and metres, e.g. ``"47.397742,8.545594,488"``."""
        parts = [p.strip() for p in text.split(",")]
        if len(parts) not in (2, 3):
            raise ValueError(f"{text!r}: expected LAT,LON[,ALT]")
        try:
            numbers = [float(p) for p in parts]
        except ValueError:
            raise ValueError(f"{text!r}: expected numbers LAT,LON[,ALT]") from None
        return Home(*numbers)

    @staticmethod
    def from_params(p: Mapping[str, float | int]) -> Home:
        """Home from the HOME_* parameters (see the module docstring for the split)."""
        return Home(
            lat_deg=float(p["HOME_LAT_DEG"]) + float(p["HOME_LAT_FRAC"]),
            lon_deg=float(p["HOME_LON_DEG"]) + float(p["HOME_LON_FRAC"]),
            alt_m=float(p["HOME_ALT"]),
        )

    @property
    def m_per_deg_lat(self) -> float:
        """Metres per degree of latitude at home [m/deg]."""
        s2 = math.sin(math.radians(self.lat_deg)) ** 2
        r_n = WGS84_A_M * (1.0 - WGS84_E2) / (1.0 - WGS84_E2 * s2) ** 1.5
        return math.radians(r_n + self.alt_m)

    @property
    def m_per_deg_lon(self) -> float:
        """Metres per degree of longitude at home [m/deg]."""
        phi = math.radians(self.lat_deg)
        r_e = WGS84_A_M / math.sqrt(1.0 - WGS84_E2 * math.sin(phi) ** 2)
        return math.radians(r_e + self.alt_m) * math.cos(phi)


def ned_to_global(home: Home, north_m: float, east_m: float) -> tuple[float, float]:
    """(latitude, longitude) [deg] of the NED point (north, east) [m]."""
    lat = home.lat_deg + north_m / home.m_per_deg_lat
    lon = wrap_lon_deg(home.lon_deg + east_m / home.m_per_deg_lon)
    return lat, lon


def global_to_ned(home: Home, lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """(north, east) [m] of the point (latitude, longitude) [deg]; longitude differences are
    wrapped, so a home near ±180° works."""
    north = (lat_deg - home.lat_deg) * home.m_per_deg_lat
    east = wrap_lon_deg(lon_deg - home.lon_deg) * home.m_per_deg_lon
    return north, east


def to_e7(deg: float) -> int:
    """Degrees → the int32 degrees × 1e7 of MAVLink *_INT messages (rounded)."""
    return round(deg * E7)


def from_e7(value: int) -> float:
    return value / E7


def ned_to_e7(home: Home, north_m: float, east_m: float) -> tuple[int, int]:
    """(lat, lon) [deg × 1e7, rounded] of a NED point: what MISSION_ITEM_INT carries."""
    lat, lon = ned_to_global(home, north_m, east_m)
    return to_e7(lat), to_e7(lon)


def e7_to_ned(home: Home, lat_e7: int, lon_e7: int) -> tuple[float, float]:
    """(north, east) [m] of a point given in deg × 1e7."""
    return global_to_ned(home, from_e7(lat_e7), from_e7(lon_e7))
