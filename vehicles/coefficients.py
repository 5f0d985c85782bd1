"""Coefficients of a vehicle file by name, as identification addresses them.

A name is a path into the file: ``hull.cross_flow_cn``, ``hull.form_factor``,
``links.<link>.cross_flow_cn``, ``foils.<foil>.<key>``, ``joints.<joint>.servo.<key>``; a
``*`` for the foil or joint addresses every one of them at once (one value for all:
``joints.*.servo.bandwidth_radps``, every servo the same, as the dolphin's are). Only the
hydrodynamic and servo coefficients can be named — the numbers a model takes from
measurements it cannot make itself (not the geometry or the mass, which a ruler and a
balance give). The names work on the parsed TOML document (a dict, or a tomlkit document,
so that a fitted file keeps its comments), not on the frozen `Vehicle`.

    coefficient_value(doc, "hull.cross_flow_cn")     # 1.1
    set_coefficient(doc, "joints.*.servo.bandwidth_radps", 30.0)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, MutableMapping
from typing import Any

from vehicles.spec import Problem

# what each table of the file lets a fit move
HULL_KEYS = ("cross_flow_cn", "form_factor")
LINK_KEYS = ("cross_flow_cn",)
FOIL_KEYS = (
    "lift_slope_per_rad",
    "stall_deg",
    "stall_blend_per_rad",
    "zero_lift_drag",
    "span_efficiency",
    "normal_force_90",
)
SERVO_KEYS = ("bandwidth_radps", "damping_ratio", "speed_limit_deg_s", "deg_per_us", "centre_us")


class CoefficientError(ValueError):
    """A name that addresses no coefficient of the file."""


def coefficient_names(doc: Mapping[str, Any]) -> tuple[str, ...]:
    """Every name the file answers to (without the ``*`` forms)."""
    names = [f"hull.{k}" for k in HULL_KEYS]
    names += [
        f"links.{ln['name']}.{k}"
        for ln in doc.get("links", ())
        if ln.get("hull")
        for k in LINK_KEYS
    ]
    names += [f"foils.{f['name']}.{k}" for f in doc.get("foils", ()) for k in FOIL_KEYS]
    names += [f"joints.{j['name']}.servo.{k}" for j in doc.get("joints", ()) for k in SERVO_KEYS]
    return tuple(names)


def _named(items: Any, which: str, what: str, name: str) -> list[MutableMapping[str, Any]]:
    tables = list(items or ())
    if which == "*":
        if not tables:
            raise CoefficientError(f"{name!r}: the file has no {what}")
        return tables
    found = [t for t in tables if t.get("name") == which]
    if not found:
        have = ", ".join(str(t.get("name")) for t in tables) or "none"
        raise CoefficientError(f"{name!r}: no {what[:-1]} named {which!r} (the file's: {have})")
    return found


def locate(doc: Mapping[str, Any], name: str) -> list[tuple[MutableMapping[str, Any], str]]:
    """The (table, key) places a name addresses in the document; raises
    `CoefficientError` with what the file does answer to."""
    parts = name.split(".")
    head = parts[0]

    def refuse(keys: tuple[str, ...], form: str) -> CoefficientError:
        return CoefficientError(
            f"{name!r} is not a coefficient a fit can move: {form} takes "
            f"{', '.join(keys)} (docs/identification.md)"
        )

    if head == "hull" and len(parts) == 2:
        if parts[1] not in HULL_KEYS:
            raise refuse(HULL_KEYS, "hull.<key>")
        return [(doc["hull"], parts[1])]
    if head == "links" and len(parts) == 3:
        if parts[2] not in LINK_KEYS:
            raise refuse(LINK_KEYS, "links.<link>.<key>")
        links = [ln for ln in _named(doc.get("links"), parts[1], "links", name) if ln.get("hull")]
        if not links:
            raise CoefficientError(f"{name!r}: only a hull link has a cross-flow coefficient")
        return [(ln, parts[2]) for ln in links]
    if head == "foils" and len(parts) == 3:
        if parts[2] not in FOIL_KEYS:
            raise refuse(FOIL_KEYS, "foils.<foil>.<key>")
        return [(f, parts[2]) for f in _named(doc.get("foils"), parts[1], "foils", name)]
    if head == "joints" and len(parts) == 4 and parts[2] == "servo":
        if parts[3] not in SERVO_KEYS:
            raise refuse(SERVO_KEYS, "joints.<joint>.servo.<key>")
        joints = _named(doc.get("joints"), parts[1], "joints", name)
        return [(j["servo"], parts[3]) for j in joints]
    raise CoefficientError(
        f"{name!r} names no coefficient: the forms are hull.<key>, links.<link>.<key>, "
        "foils.<foil|*>.<key>, joints.<joint|*>.servo.<key> (docs/identification.md)"
    )


def coefficient_value(doc: Mapping[str, Any], name: str) -> float | str:
    """The file's value of a coefficient: a number, or the rule it names ('hoerner',
    'helmbold'). A link without its own cross-flow coefficient has the hull's; a ``*``
    name whose places differ is refused (fit each one by its own name)."""
    values = []
    for table, key in locate(doc, name):
        value = table.get(key, doc["hull"].get(key) if key == "cross_flow_cn" else None)
        values.append(value if isinstance(value, str) else float(value))
    if any(v != values[0] for v in values):
        raise CoefficientError(
            f"{name!r}: its places hold different values ({sorted(set(map(str, values)))}); "
            "name each one instead of '*'"
        )
    return values[0]


def set_coefficient(doc: Mapping[str, Any], name: str, value: float) -> None:
    """Give every place the name addresses the number ``value``."""
    for table, key in locate(doc, name):
        table[key] = float(value)


def bounds_of(doc: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
    """The [identification] bounds of the file, by coefficient name."""
    ident = doc.get("identification", {})
    return {
        str(c["name"]): (float(c["lower"]), float(c["upper"]))
        for c in ident.get("coefficients", ())
    }


def bound_problems(doc: Mapping[str, Any]) -> list[Problem]:
    """The [identification] section's own rules: each bound names a coefficient of the file,
    once, with lower < upper, and a numeric value of the file lies inside its bounds."""
    out: list[Problem] = []
    seen: set[str] = set()
    for i, c in enumerate(doc.get("identification", {}).get("coefficients", ())):
        name, lo, hi = str(c["name"]), float(c["lower"]), float(c["upper"])
        path = f"identification.coefficients[{i}] ({name})"
        if name in seen:
            out.append(Problem(path, "unique", f"{name!r} has bounds twice"))
        seen.add(name)
        try:
            value = coefficient_value(doc, name)
        except CoefficientError as exc:
            out.append(Problem(f"{path}.name", "exists", str(exc)))
            continue
        if not lo < hi:
            out.append(
                Problem(path, "order", f"lower must be < upper, got lower {lo:g} ≥ upper {hi:g}")
            )
        elif isinstance(value, float) and math.isfinite(value) and not lo <= value <= hi:
            out.append(
                Problem(
                    path,
                    "range",
                    f"the file's value {value:g} lies outside its bounds [{lo:g}, {hi:g}]",
                )
            )
    return out
