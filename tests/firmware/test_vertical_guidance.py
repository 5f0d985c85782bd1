"""The vertical half of ALOS3D (Fossen & Aguiar 2024) as MSS's ALOS3D.m writes it."""

import math

import pytest

from firmware_py.guidance.vertical import VerticalConfig, alos3d_vertical, projection

CFG = VerticalConfig(lookahead_m=1.0, gamma=0.001, alpha_max_rad=math.radians(20.0))


def test_on_a_level_path_the_pitch_is_the_los_angle_to_it() -> None:
    # level path at 0.2 m, vehicle 0.1 m below it: z_e = 0.1, θ = atan(0.1 / 1) nose up
    _, out = alos3d_vertical((0.0, 0.0, 0.2), (10.0, 0.0, 0.2), (3.0, 0.5, 0.3), 0.0, 0.02, CFG)
    assert out.vertical_track_m == pytest.approx(0.1)
    assert out.pitch_rad == pytest.approx(math.atan(0.1))
    assert out.path_pitch_rad == 0.0 and out.path_depth_m == pytest.approx(0.2)
    # above it: nose down
    _, out = alos3d_vertical((0.0, 0.0, 0.2), (10.0, 0.0, 0.2), (3.0, 0.0, 0.1), 0.0, 0.02, CFG)
    assert out.pitch_rad == pytest.approx(-math.atan(0.1))


def test_on_a_diving_path_the_pitch_follows_its_elevation() -> None:
    # from 0.1 m to 0.35 m over 5 m: π_v = −atan(0.25 / 5) (diving: nose down)
    p0, p1 = (0.0, 0.0, 0.1), (3.0, 4.0, 0.35)
    on_path = (1.5, 2.0, 0.225)  # half-way, on the line
    _, out = alos3d_vertical(p0, p1, on_path, 0.0, 0.02, CFG)
    assert out.path_pitch_rad == pytest.approx(-math.atan2(0.25, 5.0))
    assert out.vertical_track_m == pytest.approx(0.0, abs=1e-12)
    assert out.pitch_rad == pytest.approx(out.path_pitch_rad)
    assert out.path_depth_m == pytest.approx(0.225)
    # z_e is measured across the inclined line: (0, 0, 0.1) below it gives 0.1 cos π_v
    _, out = alos3d_vertical(p0, p1, (1.5, 2.0, 0.325), 0.0, 0.02, CFG)
    assert out.vertical_track_m == pytest.approx(0.1 * math.cos(out.path_pitch_rad))


def test_the_adaptive_term_integrates_and_is_projected() -> None:
    p0, p1, below = (0.0, 0.0, 0.2), (10.0, 0.0, 0.2), (3.0, 0.0, 0.3)
    alpha, out = alos3d_vertical(p0, p1, below, 0.0, 0.5, CFG)
    assert out.alpha_hat_rad == 0.0
    assert alpha == pytest.approx(0.5 * 0.001 * 1.0 / math.sqrt(1.0 + 0.01) * 0.1)
    # the estimate enters the next pitch reference
    _, out = alos3d_vertical(p0, p1, below, alpha, 0.5, CFG)
    assert out.pitch_rad == pytest.approx(alpha + math.atan(0.1))
    # beyond M_θ, growing further is stopped; shrinking is not
    big = math.radians(25.0)
    assert alos3d_vertical(p0, p1, below, big, 0.5, CFG)[0] == big
    assert alos3d_vertical(p0, p1, (3.0, 0.0, 0.1), big, 0.5, CFG)[0] < big
    assert projection(0.1, 0.3, 0.2) == 0.3 and projection(-0.3, -1.0, 0.2) == 0.0


def test_a_bad_configuration_is_refused() -> None:
    with pytest.raises(ValueError):
        VerticalConfig(lookahead_m=0.0, gamma=0.001, alpha_max_rad=0.3)
