"""Reading a vehicle file: TOML → checked against the format (`check.py`) → a `Vehicle`
→ checked as a whole (`rules.py`). Every problem is collected (not just the first) and
reported with the path of the offending field and the rule it breaks; nothing is returned
from a file with a problem.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from vehicles.check import check
from vehicles.coefficients import bound_problems, bounds_of
from vehicles.model import (
    Control,
    Foil,
    Gait,
    Hull,
    Joint,
    Link,
    Reference,
    Section,
    Sensors,
    Servo,
    Trim,
    Vehicle,
)
from vehicles.rules import semantic_problems
from vehicles.spec import Problem


class VehicleFileError(ValueError):
    """A vehicle file that cannot be used, with every problem found in it."""

    def __init__(self, source: str, problems: Sequence[Problem]) -> None:
        self.source = source
        self.problems = tuple(problems)
        lines = "\n".join(f"  {p}" for p in self.problems)
        super().__init__(f"{source}: {len(self.problems)} problem(s) in the vehicle file:\n{lines}")


def load_file(path: Path | str, key: str = "") -> Vehicle:
    """Read, check and build the vehicle in ``path``; raises `VehicleFileError`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise VehicleFileError(
            str(path), [Problem("(file)", "read", f"cannot read it: {exc.strerror or exc}")]
        ) from exc
    return loads(text, source=path, key=key or path.stem)


def loads(text: str, source: Path | str = "<string>", key: str = "") -> Vehicle:
    """Check and build a vehicle from TOML text; raises `VehicleFileError`."""
    name = str(source)
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise VehicleFileError(name, [Problem("(file)", "toml", f"not valid TOML: {exc}")]) from exc
    return from_document(document, source, key)


def from_document(
    document: Mapping[str, Any], source: Path | str = "<string>", key: str = ""
) -> Vehicle:
    """Check and build a vehicle from a parsed file (identification builds its candidates
    so); raises `VehicleFileError`."""
    name = str(source)
    problems = check(document)
    if problems:
        raise VehicleFileError(name, problems)
    vehicle = _build(document, Path(source) if isinstance(source, Path) else None, key)
    problems = semantic_problems(vehicle) + bound_problems(document)
    if problems:
        raise VehicleFileError(name, problems)
    return vehicle


# -- building the dataclasses from a document the format has accepted ----------------------


def _vec3(v: Sequence[Any]) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _opt_float(d: Mapping[str, Any], name: str) -> float | None:
    return float(d[name]) if name in d else None


def _build(doc: Mapping[str, Any], source: Path | None, key: str) -> Vehicle:
    v, h = doc["vehicle"], doc["hull"]
    hull = Hull(
        shape=h["shape"],
        width_m=float(h["width_m"]),
        height_m=float(h["height_m"]),
        end_station_m=float(h["end_station_m"]),
        origin_station_m=float(h["origin_station_m"]),
        cross_flow_cn=float(h["cross_flow_cn"]),
        form_factor=h["form_factor"]
        if isinstance(h["form_factor"], str)
        else float(h["form_factor"]),
        reactive_strips=bool(h["reactive_strips"]),
        mass_distribution=h["mass_distribution"],
        taper_start_station_m=_opt_float(h, "taper_start_station_m"),
        taper_end_width_m=_opt_float(h, "taper_end_width_m"),
        sections=tuple(
            Section(float(s["station_m"]), float(s["width_m"]), float(s["height_m"]))
            for s in h.get("sections", ())
        ),
    )
    links = tuple(
        Link(
            name=ln["name"],
            hull=bool(ln["hull"]),
            mass_kg=_opt_float(ln, "mass_kg"),
            com_m=_vec3(ln["com_m"]) if "com_m" in ln else None,
            inertia_kg_m2=tuple(_vec3(r) for r in ln["inertia_kg_m2"])
            if "inertia_kg_m2" in ln
            else None,
            cross_flow_cn=_opt_float(ln, "cross_flow_cn"),
            reactive_strips=bool(ln["reactive_strips"]) if "reactive_strips" in ln else None,
        )
        for ln in doc["links"]
    )
    joints = tuple(
        Joint(
            name=j["name"],
            parent=j["parent"],
            child=j["child"],
            axis=j["axis"],
            station_m=float(j["station_m"]),
            lower_deg=float(j["lower_deg"]),
            upper_deg=float(j["upper_deg"]),
            servo=Servo(
                channel=int(j["servo"]["channel"]),
                speed_limit_deg_s=float(j["servo"]["speed_limit_deg_s"]),
                bandwidth_radps=float(j["servo"]["bandwidth_radps"]),
                damping_ratio=float(j["servo"]["damping_ratio"]),
                centre_us=float(j["servo"]["centre_us"]),
                deg_per_us=float(j["servo"]["deg_per_us"]),
                min_us=int(j["servo"]["min_us"]),
                trim_us=int(j["servo"]["trim_us"]),
                max_us=int(j["servo"]["max_us"]),
                reversed=bool(j["servo"]["reversed"]),
                slew_deg_s=float(j["servo"]["slew_deg_s"]),
            ),
        )
        for j in doc["joints"]
    )
    foils = tuple(_foil(f) for f in doc.get("foils", ()))
    g, c, s = doc["gait"], doc["control"], doc["sensors"]
    return Vehicle(
        name=v["name"],
        family=v["family"],
        description=v["description"],
        length_m=float(v["length_m"]),
        mass_kg=float(v["mass_kg"]),
        displaced_volume_m3=float(v["displaced_volume_m3"]),
        centre_of_gravity_m=_vec3(v["centre_of_gravity_m"]),
        centre_of_buoyancy_m=_vec3(v["centre_of_buoyancy_m"]),
        hull=hull,
        links=links,
        joints=joints,
        foils=foils,
        gait=Gait(
            joints=tuple(g["joints"]),
            frequency_hz=float(g["frequency_hz"]),
            frequency_max_hz=float(g["frequency_max_hz"]),
            phase_lag_deg=float(g["phase_lag_deg"]),
            coupling_per_s=float(g["coupling_per_s"]),
            amplitude_gain_per_s=float(g["amplitude_gain_per_s"]),
            offset_gain_per_s=float(g["offset_gain_per_s"]),
            amplitude_deg=tuple(float(a) for a in g["amplitude_deg"]),
            amplitude_max_deg=float(g["amplitude_max_deg"]),
            validation_frequencies_hz=tuple(float(f) for f in g["validation_frequencies_hz"]),
            validation_fit_range_hz=(
                float(g["validation_fit_range_hz"][0]),
                float(g["validation_fit_range_hz"][1]),
            ),
        ),
        control=Control(
            steering_joints=tuple(c["steering_joints"]),
            steering_offset_deg=tuple(float(x) for x in c["steering_offset_deg"]),
            steering_offset_max_deg=float(c["steering_offset_max_deg"]),
            propulsion_joints=tuple(c["propulsion_joints"]),
            lookahead_body_lengths=float(c["lookahead_body_lengths"]),
            control_rate_hz=int(c["control_rate_hz"]),
        ),
        sensors=Sensors(
            gps_antenna_link=s["gps_antenna_link"],
            gps_antenna_station_m=float(s["gps_antenna_station_m"]),
            imu_link=s["imu_link"],
            imu_station_m=float(s["imu_station_m"]),
        ),
        references=tuple(
            Reference(
                quantity=r["quantity"],
                unit=r["unit"],
                citation=r["citation"],
                value=_opt_float(r, "value"),
                range=(float(r["range"][0]), float(r["range"][1])) if "range" in r else None,
                frequency_hz=_opt_float(r, "frequency_hz"),
                tolerance_pct=_opt_float(r, "tolerance_pct"),
                note=r.get("note", ""),
            )
            for r in doc["references"]
        ),
        parameters={str(k): float(x) for k, x in doc.get("parameters", {}).items()},
        bounds=bounds_of(doc),
        trim=(
            Trim(float(doc["trim"]["buoyancy_margin"]), float(doc["trim"]["ballast_below_m"]))
            if "trim" in doc
            else None
        ),
        source=source,
        key=key,
    )


def _foil(f: Mapping[str, Any]) -> Foil:
    span = float(f["span_m"])
    chord = float(f["chord_m"]) if "chord_m" in f else float(f.get("area_m2", math.nan)) / span
    slope = f["lift_slope_per_rad"]
    actuated = f["actuated_by"]
    return Foil(
        name=f["name"],
        kind=f["kind"],
        link=f["link"],
        orientation=f["orientation"],
        side=f["side"],
        leading_edge_station_m=float(f["leading_edge_station_m"]),
        span_m=span,
        chord_m=chord,
        z_m=float(f.get("z_m", 0.0)),
        lift_slope_per_rad=slope if isinstance(slope, str) else float(slope),
        stall_deg=float(f["stall_deg"]),
        stall_blend_per_rad=float(f["stall_blend_per_rad"]),
        zero_lift_drag=float(f["zero_lift_drag"]),
        span_efficiency=float(f["span_efficiency"]),
        normal_force_90=float(f["normal_force_90"]),
        actuated_by=None if actuated == "none" else actuated,
    )
