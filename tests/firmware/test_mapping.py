import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from firmware_py.mapping import MappingConfig, cpg_targets, fluke_gain, yaw_offsets

errors = st.floats(-math.pi, math.pi)


def test_eq_14_is_the_papers_exponential_form() -> None:
    cfg = MappingConfig(k_per_rad=1.7)
    e = 0.4
    paper = (math.exp(2 * 1.7 * e) - 1) / (math.exp(2 * 1.7 * e) + 1) * math.radians(30)
    assert yaw_offsets(e, cfg) == pytest.approx((paper,) * 3)


@given(errors)
def test_yaw_offsets_are_odd_and_bounded(e: float) -> None:
    cfg = MappingConfig()
    pos, neg = yaw_offsets(e, cfg), yaw_offsets(-e, cfg)
    for p, n, limit in zip(pos, neg, cfg.yaw_max_rad, strict=True):
        assert p == pytest.approx(-n)
        assert abs(p) <= limit
        assert p * e >= 0.0  # a starboard error asks for a starboard offset


def test_eq_15_gaussian_values() -> None:
    cfg = MappingConfig()  # b = 1, c = 0
    assert fluke_gain(0.0, cfg) == 1.0
    assert fluke_gain(1.0, cfg) == pytest.approx(math.exp(-0.5))
    assert fluke_gain(-2.0, cfg) == pytest.approx(math.exp(-2.0))
    shifted = MappingConfig(gauss_b_rad=0.5, gauss_c_rad=0.2)
    assert fluke_gain(0.7, shifted) == pytest.approx(math.exp(-0.5))


@given(errors)
def test_maximum_amplitude_mode_bypasses_eq_15(e: float) -> None:
    cfg = MappingConfig(amplitude_control=False)
    amplitude, _ = cpg_targets(e, cfg)
    np.testing.assert_allclose(amplitude, cfg.amp_max_rad)


def test_targets_land_on_the_papers_joints() -> None:
    cfg = MappingConfig()
    amplitude, offset = cpg_targets(1.0, cfg)
    g = math.exp(-0.5)
    np.testing.assert_allclose(
        np.degrees(amplitude), [0, 0, 0, 0, 20 * g, 40 * g, 60 * g], atol=1e-9
    )
    t = math.tanh(1.0) * 30.0
    np.testing.assert_allclose(np.degrees(offset), [t, 0, t, t, 0, 0, 0], atol=1e-9)


def test_non_finite_error_is_refused() -> None:
    with pytest.raises(ValueError, match="finite"):
        cpg_targets(math.nan, MappingConfig())
    with pytest.raises(ValueError, match="width"):
        MappingConfig(gauss_b_rad=0.0)
