"""The body the ground station draws is the body the plant simulates.

groundstation/body.py computes the links from what the vehicle reports (the VEH_* and SRVn_*
parameters, the pulses of SERVO_OUTPUT_RAW); sitl_plant/kinematics.py is the physics. They
share no code: this test compares them, for several joint-angle sets, and checks that the
firmware's reported defaults are the plant's dimensions."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

import groundstation
import vehicles
from firmware_py.config import controller_config, new_param_store
from firmware_py.frame import load_frame
from firmware_py.servo import ServoChannel, ServoConfig, ServoState, servo_step
from groundstation.body import (
    BODY_PARAMS,
    BodyGeometry,
    ServoMapping,
    body_points,
    drawing,
    to_ned,
)
from sitl_plant.geometry import Axis, default_geometry, geometry_of
from sitl_plant.kinematics import build_kinematic_model, link_kinematics

DEG = math.pi / 180.0
JOINT_SETS_DEG = {
    "straight": [0.0] * 9,
    "yaw only": [20.0, 0.0, -15.0, 30.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    "pitch only": [0.0, 10.0, 0.0, 0.0, 20.0, -40.0, 60.0, 0.0, 0.0],
    "swimming, turning": [25.0, -5.0, 30.0, 28.0, 18.0, 35.0, -55.0, 10.0, -10.0],
    "at the servo limits": [-70.0, 70.0, 70.0, -70.0, -70.0, 70.0, 70.0, 0.0, 0.0],
}


def reported_geometry(vehicle: str = "dolphin") -> BodyGeometry:
    """What the firmware reports by default, read as the ground station reads it."""
    return BodyGeometry.from_params(new_param_store(load_frame(vehicle)).values())


def test_the_firmware_reports_the_plants_dimensions() -> None:
    plant, reported = default_geometry(), reported_geometry()
    assert reported.length_m == plant.length_m
    assert reported.width_m == plant.width_m
    assert reported.antenna_station_m == plant.antenna_station_m
    assert reported.joint_stations_m == plant.joint_station_m
    assert reported.yaw == tuple(a == Axis.YAW for a in plant.body_joint_axes)
    fluke = plant.tail_foil
    assert fluke is not None
    assert reported.fluke_le_m == fluke.le_station_m
    assert (reported.fluke_span_m, reported.fluke_chord_m) == (fluke.span_m, fluke.chord_m)
    flipper = plant.foils[1]
    assert (reported.flipper_le_m, reported.flipper_span_m, reported.flipper_chord_m) == (
        flipper.le_station_m,
        flipper.span_m,
        flipper.chord_m,
    )
    for station in (0.25, 0.3, 0.45):  # the reported widths are the hull's at the joints
        assert reported.half_width_m(station) == pytest.approx(
            plant.hull_half_width_m(station), abs=2e-3
        )
    assert set(BODY_PARAMS) <= set(new_param_store().values())


def _plant_points(vehicle: str, theta: np.ndarray) -> tuple[np.ndarray, ...]:
    """The plant's joints, tail tip, nose and foil points, moved to the reported position
    (the antenna, on the head) as the ground station measures them."""
    geom = geometry_of(vehicle)
    km = build_kinematic_model(geom)
    kin = link_kinematics(theta[None, :], np.zeros((1, len(theta))), km)
    back = np.array([geom.antenna_x_b_m, 0.0, 0.0])
    return kin.p_joint_b[0] - back, kin.tail_b[0] - back, km.nose_b - back, kin.p_b[0] - back


@pytest.mark.parametrize("name", list(JOINT_SETS_DEG))
def test_drawn_links_are_the_plants_links(name: str) -> None:
    theta = np.array(JOINT_SETS_DEG[name]) * DEG
    joints, tail, nose, points = _plant_points("dolphin", theta)
    drawn = body_points(theta, reported_geometry())
    np.testing.assert_allclose(drawn.joints, joints, atol=1e-12)
    np.testing.assert_allclose(drawn.tail, tail, atol=1e-12)
    np.testing.assert_allclose(drawn.nose, nose, atol=1e-12)
    np.testing.assert_allclose(drawn.fluke_qc, points[8], atol=1e-12)  # the fluke's point
    # flippers: the plant's force points (left, right) seen from above
    np.testing.assert_allclose(drawn.flipper_qc[:, :2], points[9:11, :2], atol=1e-12)
    # the fluke's span is perpendicular to the last link and as wide as reported
    span = drawn.fluke_tips[1] - drawn.fluke_tips[0]
    assert np.linalg.norm(span) == pytest.approx(0.16)
    assert abs(float(span @ (drawn.tail - drawn.joints[-1]))) < 1e-12


@pytest.mark.parametrize("vehicle", ["fish", "eel"])
def test_any_vehicle_is_drawn_from_its_parameters_as_the_plant_moves_it(vehicle: str) -> None:
    v = vehicles.load(vehicle)
    rng = np.random.default_rng(5)
    theta = np.radians(rng.uniform(-25.0, 25.0, v.n_joints))
    joints, tail, nose, points = _plant_points(vehicle, theta)
    drawn = body_points(theta, reported_geometry(vehicle))
    np.testing.assert_allclose(drawn.joints, joints, atol=1e-12)
    np.testing.assert_allclose(drawn.tail, tail, atol=1e-12)
    np.testing.assert_allclose(drawn.nose, nose, atol=1e-12)
    tail_fin = len(geometry_of(vehicle).links)  # the first foil's point follows the segments
    np.testing.assert_allclose(drawn.fluke_qc, points[tail_fin], atol=1e-12)
    picture = drawing(np.degrees(theta), reported_geometry(vehicle), 5.0, 1.0, 0.3)
    assert len(picture["spine"]) == v.n_joints + 2 and picture["flippers"] == []
    assert len(picture["fluke"]) == 3  # a caudal fin: its chord, seen from above


def test_yaw_bends_in_the_top_view_and_pitch_foreshortens() -> None:
    geom = reported_geometry()
    straight = body_points(np.zeros(9), geom)
    yawed = body_points(np.radians([0, 0, 0, 30, 0, 0, 0, 0, 0]), geom)
    pitched = body_points(np.radians([0, 0, 0, 0, 0, 0, 60, 0, 0]), geom)
    assert yawed.tail[1] > 0.05 and abs(yawed.tail[2]) < 1e-12  # to starboard, level
    assert pitched.tail[2] > 0.05 and abs(pitched.tail[1]) < 1e-12  # down, no sideways bend
    tail_link = geom.length_m - geom.joint_stations_m[-1]
    top_view_length = np.linalg.norm(pitched.tail[:2] - pitched.joints[-1][:2])
    assert top_view_length == pytest.approx(tail_link * math.cos(math.radians(60)))
    assert np.allclose(straight.spine[:, 1:], 0.0)


def test_pulses_become_the_angles_the_firmware_commanded() -> None:
    # a vehicle with its own calibration: another trim and a reversed channel
    store = new_param_store()
    for name, value in (("SRV2_TRIM", 1450), ("SRV3_REV", 1), ("SRV_US_PER_DEG", 12.0)):
        assert store.set(name, value).ok
    values = store.values()
    servo: ServoConfig = controller_config(values).servo
    angles = np.radians([12.0, -20.0, 31.0, 0.0, 18.5, -40.0, 55.0, 9.0, -9.0])
    _, pulses = servo_step(ServoState.initial(), angles, 0.02, servo)
    read = ServoMapping.from_params(values).joint_deg(pulses)
    # a pulse is a whole µs: 1/12 ° at 12 µs/°
    np.testing.assert_allclose(read, np.degrees(angles), atol=0.5 / 12.0 + 1e-9)
    assert ServoMapping().joint_deg([0.0] * 9) == [0.0] * 9  # not driven: drawn straight
    assert ServoChannel().trim_us == ServoMapping().trim_us[0]


def test_to_ned_follows_the_heading() -> None:
    nose = np.array([[0.379, 0.0, 0.0], [0.0, 0.1, 0.0]])  # the nose, a point to starboard
    east = to_ned(nose, 5.0, 1.0, math.pi / 2)  # heading east
    np.testing.assert_allclose(east, [[5.0, 1.379], [4.9, 1.0]], atol=1e-12)


def test_drawing_is_json_lines_in_ned_and_in_the_side_view() -> None:
    d = drawing([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 30.0, 0.0, 0.0], reported_geometry(), 2.0, 1.0, 0.0)
    assert len(d["spine"]) == 9 and len(d["side"]) == 9
    assert d["spine"][0] == [2.12, 1.0]  # the nose, 0.12 m ahead of the position (the antenna)
    outline = np.array(d["outline"])
    n = len(outline) // 2
    assert len(outline) == 2 * (8 * 4 + 1)  # 8 links, 4 samples each, and the tail tip
    widths = outline[:n, 1] - outline[::-1][:n, 1]  # heading north: starboard is east
    assert widths[0] == 0.0 and widths[-1] == 0.0 and np.all(widths >= 0.0)
    assert max(widths) == pytest.approx(0.132, rel=0.01)  # the hull width W, mid-body
    widest = outline[int(np.argmax(widths)), 0]
    assert widest == pytest.approx(2.12 - 0.379, abs=0.04)  # ... near mid-length, L/2
    assert d["side"][-1][1] > 0.0  # the fluke heaves down in the side view
    assert len(d["fluke"]) == 3 and len(d["flippers"]) == 2


def test_the_ground_station_never_imports_the_plant() -> None:
    sources = sorted(Path(groundstation.__file__).parent.rglob("*.py"))
    assert len(sources) >= 20
    for src in sources:
        tree = ast.parse(src.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            modules = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            bad = [m for m in modules if m.split(".")[0] == "sitl_plant"]
            assert not bad, f"{src} imports {bad}"
