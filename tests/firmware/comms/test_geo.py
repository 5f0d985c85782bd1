import math
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from firmware_py.comms.geo import (
    MAX_RANGE_M,
    Home,
    e7_to_ned,
    from_e7,
    global_to_ned,
    ned_to_e7,
    ned_to_global,
    to_e7,
    wrap_lon_deg,
)
from firmware_py.config import new_param_store

homes = st.builds(
    Home,
    lat_deg=st.floats(-85.0, 85.0),
    lon_deg=st.floats(-180.0, 180.0),
    alt_m=st.floats(-100.0, 3000.0),
)
offsets = st.floats(-MAX_RANGE_M, MAX_RANGE_M)


def haversine_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    r = 6371008.8  # mean Earth radius [m]
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp, dl = p2 - p1, math.radians(lon2 - lon1)
    a = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * r * math.asin(math.sqrt(a))


@settings(derandomize=True)
@given(homes, offsets, offsets)
def test_ned_to_global_and_back_is_exact(home: Home, north: float, east: float) -> None:
    lat, lon = ned_to_global(home, north, east)
    n2, e2 = global_to_ned(home, lat, lon)
    assert n2 == pytest.approx(north, abs=1e-6)
    assert e2 == pytest.approx(east, abs=1e-6)


@settings(derandomize=True)
@given(homes, offsets, offsets)
def test_the_int32_e7_wire_format_costs_at_most_a_centimetre(
    home: Home, north: float, east: float
) -> None:
    lat, lon = ned_to_global(home, north, east)
    n2, e2 = global_to_ned(home, from_e7(to_e7(lat)), from_e7(to_e7(lon)))
    # 0.5e-7° of latitude is 5.6 mm; of longitude, less (× cos φ)
    assert math.hypot(n2 - north, e2 - east) < 0.01


@pytest.mark.parametrize(("north", "east"), [(15.0, 0.0), (0.0, 15.0), (10.0, -2.0)])
@pytest.mark.parametrize("lat0", [-60.0, 0.0, 47.4])
def test_pool_distances_agree_with_the_great_circle(lat0: float, north: float, east: float) -> None:
    home = Home(lat0, 8.5, 0.0)
    lat, lon = ned_to_global(home, north, east)
    # a sphere is not WGS84: the radii differ from the mean by up to 0.7 %
    assert haversine_m(lat0, 8.5, lat, lon) == pytest.approx(math.hypot(north, east), rel=1e-2)


@pytest.mark.parametrize("lat0", [0.0, 30.0, 45.0, 47.4, 60.0, -80.0])
def test_scale_factors_match_the_wgs84_degree_length_series(lat0: float) -> None:
    # Length of a degree on WGS84 (the standard series, good to about a centimetre)
    phi = math.radians(lat0)
    lat_series = 111132.954 - 559.822 * math.cos(2 * phi) + 1.175 * math.cos(4 * phi)
    lon_series = 111412.84 * math.cos(phi) - 93.5 * math.cos(3 * phi) + 0.118 * math.cos(5 * phi)
    home = Home(lat0, 0.0, 0.0)
    assert home.m_per_deg_lat == pytest.approx(lat_series, abs=0.05)
    assert home.m_per_deg_lon == pytest.approx(lon_series, abs=0.05)


def test_longitude_wraps_at_the_antimeridian() -> None:
    home = Home(-17.0, 179.9999, 0.0)
    lat, lon = ned_to_global(home, 0.0, 30.0)
    assert -180.0 <= lon < -179.99
    north, east = global_to_ned(home, lat, lon)
    assert (north, east) == (pytest.approx(0.0, abs=1e-6), pytest.approx(30.0, abs=1e-6))
    assert wrap_lon_deg(180.0) == -180.0


@pytest.mark.parametrize("bad", [(math.nan, 0.0), (0.0, math.inf), (89.0, 0.0), (-89.5, 0.0)])
def test_home_must_be_finite_and_away_from_the_poles(bad: tuple[float, float]) -> None:
    with pytest.raises(ValueError, match="home"):
        Home(*bad)


def test_a_ground_station_may_serve_a_vehicle_nearer_a_pole_than_our_parameters_allow() -> None:
    # (HOME_LAT_DEG keeps our own vehicle within ±86°; another vehicle may report 88°)
    home = Home.from_e7(880_000_000, 0)
    assert global_to_ned(home, *ned_to_global(home, 10.0, 1.5)) == pytest.approx((10.0, 1.5))


def test_e7_points_keep_centimetres() -> None:
    home = Home(47.397742, 8.545594, 488.0)
    lat_e7, lon_e7 = ned_to_e7(home, 10.0, 1.5)
    lat, lon = ned_to_global(home, 10.0, 1.5)
    assert (lat_e7, lon_e7) == (to_e7(lat), to_e7(lon))
    north, east = e7_to_ned(home, lat_e7, lon_e7)
    assert math.hypot(north - 10.0, east - 1.5) < 0.01


def test_home_from_e7_fields() -> None:
    # HOME_POSITION: degrees × 1e7 and altitude in millimetres
    assert Home.from_e7(473_977_420, 85_455_940, 488_000) == Home(47.397742, 8.545594, 488.0)


@pytest.mark.parametrize("text", ["47.1", "a,b", "1,2,3,4", "nan,1"])
def test_home_parse_refuses_bad_text(text: str) -> None:
    with pytest.raises(ValueError):
        Home.parse(text)


def test_home_parse() -> None:
    assert Home.parse("47.397742, 8.545594, 488") == Home(47.397742, 8.545594, 488.0)
    assert Home.parse("-16.5,179.99999") == Home(-16.5, 179.99999, 0.0)


def f32(x: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", x))[0])


def test_home_parameters_survive_float32_to_within_a_centimetre() -> None:
    # Given a surveyed home, set through float32 PARAM_SETs as a GCS would
    lat, lon = -35.3632621, 149.1652374
    store = new_param_store()
    for name, value in {
        "HOME_LAT_DEG": -35,
        "HOME_LAT_FRAC": f32(lat + 35),
        "HOME_LON_DEG": 149,
        "HOME_LON_FRAC": f32(lon - 149),
        "HOME_ALT": f32(584.0),
    }.items():
        assert store.set(name, value).ok
    home = Home.from_params(store.values())
    error = math.hypot(*global_to_ned(home, lat, lon))
    assert error < 0.01
    # while one float32 per coordinate is off by up to half its step: 1.9e-6° (0.2 m) here
    worst = 0.0
    for k in range(40):
        lat_k = lat + k * 1e-7
        single = Home(f32(lat_k), f32(lon))
        worst = max(worst, abs(global_to_ned(single, lat_k, lon)[0]))
    assert worst > 0.15


def test_default_home_is_the_parameter_table_default() -> None:
    home = Home.from_params(new_param_store().values())
    assert (home.lat_deg, home.lon_deg, home.alt_m) == pytest.approx((47.397742, 8.545594, 488))
