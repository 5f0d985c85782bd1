"""The vehicle file: every shipped file loads; every bad file is refused with the path of the
offending field and the rule it breaks, never with a traceback (issue 24)."""

from __future__ import annotations

import copy
import json
import tomllib
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import vehicles
from vehicles import VehicleFileError, loads
from vehicles.check import check

REPO = Path(__file__).resolve().parents[2]
DOLPHIN_TEXT = (vehicles.DATA_DIR / "dolphin.toml").read_text()
DOLPHIN = tomllib.loads(DOLPHIN_TEXT)


def dumps(doc: dict[str, Any]) -> str:
    """TOML text of a document (tests only: tables, arrays of tables, inline servo tables)."""
    lines: list[str] = []

    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    def table(prefix: str, body: dict[str, Any], array: bool = False) -> None:
        lines.append(f"[[{prefix}]]" if array else f"[{prefix}]")
        for k, v in body.items():
            lines.append(f"{k} = {value(v)}")
        lines.append("")

    for k, v in doc.items():
        plain_list = isinstance(v, list) and v and not isinstance(v[0], dict)
        if not isinstance(v, dict | list) or plain_list:
            lines.append(f"{k} = {value(v)}")
    for k, v in doc.items():
        if isinstance(v, dict):
            table(k, v)
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                table(k, item, array=True)
    return "\n".join(lines) + "\n"


def problems_of(doc: dict[str, Any]) -> list[tuple[str, str]]:
    with pytest.raises(VehicleFileError) as info:
        loads(dumps(doc))
    return [(p.path, p.rule) for p in info.value.problems]


def edited(**changes: Any) -> dict[str, Any]:
    doc = copy.deepcopy(DOLPHIN)
    for path, new in changes.items():
        *parents, last = path.split("__")
        node: Any = doc
        for part in parents:
            node = node[int(part)] if part.isdigit() else node[part]
        if new is DELETE:
            del node[int(last) if last.isdigit() else last]
        elif last.isdigit():
            node[int(last)] = new
        else:
            node[last] = new
    return doc


DELETE = object()


@pytest.mark.parametrize("name", vehicles.shipped())
def test_every_shipped_vehicle_loads(name: str) -> None:
    v = vehicles.load(name)
    assert v.key == name and v.length_m > 0 and v.references
    assert len(vehicles.shipped()) >= 3
    for ref in v.references:
        assert ref.citation.strip()


def test_the_round_trip_of_the_test_writer_is_the_dolphin() -> None:
    assert loads(dumps(DOLPHIN)) == loads(DOLPHIN_TEXT)


@pytest.mark.parametrize(
    ("changes", "path", "rule"),
    [
        ({"vehicle__colour": "grey"}, "vehicle.colour", "unknown"),
        ({"vehicle__mass_kg": DELETE}, "vehicle.mass_kg", "missing"),
        ({"vehicle__mass_kg": "6 kg"}, "vehicle.mass_kg", "type"),
        ({"vehicle__length_m": -0.758}, "vehicle.length_m", "positive"),
        ({"hull__width_m": 0.0}, "hull.width_m", "positive"),
        ({"joints__2__lower_deg": 95.0}, "joints[2] (J3).lower_deg", "limits"),
        ({"joints__0__servo__channel": 17}, "joints[0] (J1).servo.channel", "range"),
        ({"joints__1__servo__channel": 1}, "joints[1] (J2).servo.channel", "unique"),
        ({"gait__joints": ["J1", "J2", "J3", "J4", "J5", "J6", "J10"]}, "gait.joints[6]", "exists"),
        ({"control__steering_joints": ["J1", "J3", "J99"]}, "control.steering_joints[2]", "exists"),
        ({"control__propulsion_joints": ["J8"]}, "control.propulsion_joints[0]", "role"),
        ({"joints__3__axis": "roll"}, "joints[3] (J4).axis", "choice"),
        ({"format": 2}, "format", "range"),
        ({"vehicle__displaced_volume_m3": 0.009}, "vehicle.displaced_volume_m3", "volume"),
        ({"joints__4__station_m": 0.30}, "joints[4] (J5).station_m", "order"),
        ({"references__0__unit": "m/s"}, "references[0].unit", "unit"),
        ({"foils__0__link": "tail"}, "foils[0] (fluke).link", "exists"),
    ],
)
def test_a_bad_field_is_refused_with_its_path_and_rule(
    changes: dict[str, Any], path: str, rule: str
) -> None:
    assert (path, rule) in problems_of(edited(**changes))


def test_a_wrong_unit_names_the_key_the_format_takes() -> None:
    doc = edited(vehicle__length_m=DELETE)
    doc["vehicle"]["length_mm"] = 758
    with pytest.raises(VehicleFileError) as info:
        loads(dumps(doc))
    text = str(info.value)
    assert "vehicle.length_mm: wrong unit: this format takes metres as 'length_m'" in text
    assert "vehicle.length_m: missing" in text


def test_a_joint_tree_with_a_cycle_or_two_roots_is_refused() -> None:
    # J1 moves link1 from the head; make the head a child of link7: a cycle
    cycle = copy.deepcopy(DOLPHIN)
    extra = {**cycle["joints"][0], "name": "J10", "parent": "link7", "child": "head"}
    cycle["joints"].append(extra)
    cycle["joints"][-1]["servo"] = {**cycle["joints"][0]["servo"], "channel": 10}
    assert ("joints", "tree") in problems_of(cycle)
    two_roots = copy.deepcopy(DOLPHIN)
    two_roots["links"].append({"name": "spare", "hull": True})
    assert ("joints", "tree") in problems_of(two_roots)


def test_given_masses_must_add_up_and_inertias_be_positive_definite() -> None:
    doc = copy.deepcopy(DOLPHIN)
    doc["hull"]["mass_distribution"] = "given"
    hull_links = [ln for ln in doc["links"] if ln["hull"]]
    for ln in hull_links:
        ln["mass_kg"] = 0.7  # 8 × 0.7 = 5.6 kg, not 6.0
    assert ("links", "mass") in problems_of(doc)
    for ln in hull_links:
        ln["mass_kg"] = 0.75  # 6.0 kg: accepted
    loads(dumps(doc))
    hull_links[1]["com_m"] = [-0.03, 0.0, 0.0]
    hull_links[1]["inertia_kg_m2"] = [[1e-3, 0.0, 0.0], [0.0, -2e-3, 0.0], [0.0, 0.0, 2e-3]]
    assert ("links[1] (link1).inertia_kg_m2", "inertia") in problems_of(doc)


def test_more_than_sixteen_servo_channels_are_refused() -> None:
    doc = copy.deepcopy(DOLPHIN)
    fins = doc["joints"][7:]
    body = doc["joints"][:7]
    links = doc["links"][:8]
    for k in range(8, 17):  # ten more body joints: 17 + 2 fins
        links.append({"name": f"link{k}", "hull": True})
        body.append(
            {
                **body[-1],
                "name": f"J{k}",
                "parent": f"link{k - 1}",
                "child": f"link{k}",
                "station_m": round(0.630 + 0.004 * (k - 7), 3),
                "servo": {**body[-1]["servo"], "channel": k},
            }
        )
    doc["links"] = links + doc["links"][8:]
    doc["joints"] = body + [{**f, "servo": {**f["servo"], "channel": 1}} for f in fins]
    found = problems_of(doc)
    assert ("joints", "channels") in found


def test_toml_syntax_and_an_unreadable_file_are_refused_plainly(tmp_path: Path) -> None:
    with pytest.raises(VehicleFileError, match="not valid TOML"):
        loads("[vehicle\nname = ")
    with pytest.raises(VehicleFileError, match="cannot read it"):
        vehicles.load(tmp_path / "missing.toml")
    with pytest.raises(VehicleFileError, match="no shipped vehicle 'whale'"):
        vehicles.load("whale")


def test_the_json_schema_in_docs_is_the_format() -> None:
    stored = json.loads((REPO / "docs" / "vehicle.schema.json").read_text())
    assert stored == json.loads(json.dumps(vehicles.json_schema())), (
        "run: python -m vehicles schema > docs/vehicle.schema.json"
    )


def test_the_schema_and_the_checker_agree_on_the_shipped_files() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    schema = vehicles.json_schema()
    for name in vehicles.shipped():
        doc = tomllib.loads((vehicles.DATA_DIR / f"{name}.toml").read_text())
        assert check(doc) == []
        jsonschema.validate(doc, schema)


# -- mutations: a valid vehicle or a clear error, never a traceback ------------------------


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


PATHS = _paths(DOLPHIN)
REPLACEMENTS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-20, 20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.floats(-1, 1), max_size=4),
    st.just({}),
    st.just("J99"),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(PATHS), REPLACEMENTS), min_size=1, max_size=3))
def test_a_mutated_file_is_a_vehicle_or_a_clear_error(
    mutations: list[tuple[tuple[Any, ...], Any]],
) -> None:
    doc = copy.deepcopy(DOLPHIN)
    for path, new in mutations:
        node: Any = doc
        try:
            for part in path[:-1]:
                node = node[part]
            if new is None:
                del node[path[-1]]
            else:
                node[path[-1]] = new
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed this path
    try:
        text = dumps(doc)
    except Exception:  # the test's writer cannot write it (not the loader's concern)
        return
    try:
        vehicle = loads(text)
    except VehicleFileError as exc:
        assert exc.problems and all(p.path and p.rule and p.message for p in exc.problems)
        return
    assert vehicle.n_joints >= 1
