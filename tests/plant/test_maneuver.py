"""Maneuvering trials: straight speed, turning circle (sign, symmetry), zig-zag, CLI."""

import json
import math
from pathlib import Path

import pytest

from sitl_plant.cli import build_parser, main
from sitl_plant.geometry import default_geometry
from sitl_plant.maneuver import ManeuverSettings, run_straight, run_turning_circle, run_zigzag
from sitl_plant.plant import PlantConfig

L = default_geometry().length_m
FAST_TURN = ManeuverSettings(approach_s=30.0, speed_window_s=10.0, max_turns=3)


@pytest.fixture(scope="module")
def straight():
    return run_straight()


def test_paper_gait_swims_forward_steadily(straight) -> None:
    assert straight.speed_mps > 0.0
    # steady: the last window's two halves agree (run a shorter approach and compare)
    shorter = run_straight(ManeuverSettings(approach_s=50.0, speed_window_s=20.0))
    assert math.isclose(shorter.speed_mps, straight.speed_mps, rel_tol=0.01)


def test_the_paper_gait_swims_at_a_robot_fish_speed_and_stride(straight) -> None:
    """At 0.6 Hz the plant swims 0.3 L/s, 0.5 L per tail beat (docs/validation.md; the band of
    published robots' strides is 0.3–0.7 L, issue 12). The sweep over frequency and the other
    literature targets are tests/plant/test_validate.py."""
    stride = straight.speed_mps / (0.6 * L)
    assert 0.3 <= stride <= 0.7, stride
    assert 0.2 <= straight.speed_bl_s <= 0.5


def test_both_models_swim_straight_alike(straight) -> None:
    """Straight ahead the tail beats in the vertical plane: the horizontal recoil and the
    Coriolis terms have nothing to act on, so the models agree (they differ in turns)."""
    paper = run_straight(config=PlantConfig().with_model("paper"))
    assert math.isclose(paper.speed_mps, straight.speed_mps, rel_tol=0.01)


def test_positive_offset_turns_to_starboard_and_left_right_are_symmetric() -> None:
    stbd = run_turning_circle(FAST_TURN)
    port = run_turning_circle(ManeuverSettings(**{**FAST_TURN.__dict__, "yaw_offset_deg": -30.0}))
    assert stbd.turn_direction == "starboard" and port.turn_direction == "port"
    assert stbd.steady_yaw_rate_deg_s > 0 > port.steady_yaw_rate_deg_s
    for a, b in (
        (stbd.turning_diameter_m, port.turning_diameter_m),
        (stbd.advance_m, port.advance_m),
        (stbd.transfer_m, port.transfer_m),
    ):
        assert a is not None and b is not None and math.isclose(a, b, rel_tol=1e-6)
    assert 0.3 * L < stbd.turning_diameter_m < 5.0 * L  # finite, robot-fish-like


def test_zigzag_overshoots() -> None:
    r = run_zigzag(ManeuverSettings(approach_s=30.0, speed_window_s=10.0, zigzag_flips=2))
    assert r.overshoot_deg is not None and len(r.overshoot_deg) == 2
    assert all(0.0 < o < 60.0 for o in r.overshoot_deg)


def test_cli_maneuver_writes_json(tmp_path: Path, capsys) -> None:
    out = tmp_path / "straight.json"
    assert main(["maneuver", "straight", "--model", "paper", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    for key in ("speed_mps", "speed_bl_s", "turning_diameter_m", "advance_m", "transfer_m"):
        assert key in data
    assert data["world"].startswith("open water")
    assert math.isclose(data["speed_bl_s"], data["speed_mps"] / L)
    assert "L/s" in capsys.readouterr().out


def test_cli_help_and_bad_name() -> None:
    parser = build_parser()
    assert "zigzag" in parser.format_help() or "maneuver" in parser.format_help()
    with pytest.raises(SystemExit):
        main(["maneuver", "loop-the-loop"])
    with pytest.raises(SystemExit):
        main(["maneuver", "straight", "--model", "webots"])
