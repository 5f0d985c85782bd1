import math

from hypothesis import given
from hypothesis import strategies as st

from firmware_py.angles import wrap_pi

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)


@given(finite)
def test_wrap_lands_in_half_open_interval(a: float) -> None:
    w = wrap_pi(a)
    assert -math.pi < w <= math.pi


@given(finite)
def test_wrap_keeps_the_direction(a: float) -> None:
    w = wrap_pi(a)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9 * max(1.0, abs(a)))
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9 * max(1.0, abs(a)))


def test_wrap_edges() -> None:
    assert wrap_pi(math.pi) == math.pi
    assert wrap_pi(-math.pi) == math.pi
    assert wrap_pi(3 * math.pi) == math.pi
    assert wrap_pi(0.0) == 0.0
    assert math.isnan(wrap_pi(math.nan))
