"""The ground station's own geo conversion: exact round trip, and the firmware's numbers."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from firmware_py.comms import geo as fw_geo
from groundstation.geo import Home, e7_to_ned, global_to_ned, ned_to_e7, ned_to_global

HOME = Home(47.397742, 8.545594, 488.0)


@given(
    st.floats(-2000, 2000),
    st.floats(-2000, 2000),
    st.floats(-80, 80),
    st.floats(-180, 180),
)
def test_round_trip_is_exact_to_rounding(north: float, east: float, lat: float, lon: float) -> None:
    home = Home(lat, lon, 10.0)
    back = global_to_ned(home, *ned_to_global(home, north, east))
    assert back == pytest.approx((north, east), abs=1e-6)


def test_agrees_with_the_firmware_conversion() -> None:
    fw_home = fw_geo.Home(HOME.lat_deg, HOME.lon_deg, HOME.alt_m)
    for north, east in [(0.0, 0.0), (15.0, 2.0), (-3.5, 120.0), (1500.0, -1800.0)]:
        assert ned_to_global(HOME, north, east) == pytest.approx(
            fw_geo.ned_to_global(fw_home, north, east), abs=1e-12
        )


def test_one_metre_north_is_about_nine_microdegrees() -> None:
    lat, lon = ned_to_global(HOME, 1.0, 0.0)
    assert lat - HOME.lat_deg == pytest.approx(1 / 111_196, rel=2e-3)  # ~111.2 km per degree
    assert lon == HOME.lon_deg


def test_e7_rounding_keeps_centimetres() -> None:
    lat_e7, lon_e7 = ned_to_e7(HOME, 10.0, 1.5)
    north, east = e7_to_ned(HOME, lat_e7, lon_e7)
    assert math.hypot(north - 10.0, east - 1.5) < 0.01


def test_longitude_difference_wraps_at_the_antimeridian() -> None:
    home = Home(-16.5, 179.99999)
    lat, lon = ned_to_global(home, 0.0, 10.0)
    assert lon < -179.9  # wrapped to the other side
    assert global_to_ned(home, lat, lon)[1] == pytest.approx(10.0, abs=1e-6)


@pytest.mark.parametrize("text", ["47.1", "a,b", "1,2,3,4", "nan,1"])
def test_home_parse_refuses_bad_text(text: str) -> None:
    with pytest.raises(ValueError):
        Home.parse(text)


def test_home_parse() -> None:
    assert Home.parse("47.397742, 8.545594, 488") == HOME
