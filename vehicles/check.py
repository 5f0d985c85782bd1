"""Checking a parsed vehicle file against its format (`spec.FORMAT`), and the format as a
JSON Schema: one declaration, two uses, so they cannot disagree."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from vehicles.spec import FORMAT, UNITS, Key, Problem, split_unit

# -- checking a parsed file against the format ---------------------------------------------


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _describe(value: object) -> str:
    kind = {bool: "a boolean", str: "a string", list: "a list", dict: "a table"}
    for t, text in kind.items():
        if isinstance(value, t):
            return f"{text} ({value!r})" if t is not dict else text
    if _is_number(value):
        return f"the number {value!r}"
    return repr(value)


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


@dataclass
class _Checker:
    problems: list[Problem] = field(default_factory=list)

    def add(self, path: str, rule: str, message: str) -> None:
        self.problems.append(Problem(path or "(file)", rule, message))

    def bounds(self, path: str, key: Key, value: float) -> None:
        if not math.isfinite(value):
            self.add(path, "finite", f"must be a finite number, got {value!r}")
            return
        unit = f" {key.unit}" if key.unit else ""
        if key.exclusive_minimum is not None and not value > key.exclusive_minimum:
            self.add(
                path,
                "positive" if key.exclusive_minimum == 0 else "range",
                f"must be > {key.exclusive_minimum:g}{unit}, got {value!r}",
            )
        if key.minimum is not None and value < key.minimum:
            self.add(path, "range", f"must be ≥ {key.minimum:g}{unit}, got {value!r}")
        if key.maximum is not None and value > key.maximum:
            self.add(path, "range", f"must be ≤ {key.maximum:g}{unit}, got {value!r}")

    def value(self, path: str, key: Key, value: object) -> None:
        kind = key.kind
        if kind == "float":
            if not _is_number(value):
                self.add(
                    path, "type", f"must be a number{self._unit_hint(key)}, got {_describe(value)}"
                )
                return
            self.bounds(path, key, float(value))  # type: ignore[arg-type]
        elif kind == "int":
            if not (isinstance(value, int) and not isinstance(value, bool)):
                self.add(path, "type", f"must be an integer, got {_describe(value)}")
                return
            self.bounds(path, key, float(value))
        elif kind == "str":
            if not isinstance(value, str) or not value.strip():
                self.add(path, "type", f"must be a non-empty string, got {_describe(value)}")
        elif kind == "bool":
            if not isinstance(value, bool):
                self.add(path, "type", f"must be true or false, got {_describe(value)}")
        elif kind == "enum":
            if value not in key.choices:
                self.add(
                    path,
                    "choice",
                    f"must be one of {', '.join(key.choices)}; got {_describe(value)}",
                )
        elif kind == "float_or":
            if isinstance(value, str):
                if value not in key.choices:
                    self.add(
                        path,
                        "choice",
                        f"must be a number or one of {', '.join(key.choices)}; got {value!r}",
                    )
            elif _is_number(value):
                self.bounds(path, key, float(value))  # type: ignore[arg-type]
            else:
                self.add(
                    path,
                    "type",
                    f"must be a number or one of {', '.join(key.choices)}; got {_describe(value)}",
                )
        elif kind in ("floats", "strs"):
            self.items(path, key, value)
        elif kind == "vec3":
            self.numbers_of(path, value, 3, "three numbers [x, y, z]")
        elif kind == "matrix3":
            if not (isinstance(value, list) and len(value) == 3):
                self.add(
                    path,
                    "type",
                    f"must be a 3×3 matrix (three rows of three numbers), got {_describe(value)}",
                )
                return
            for i, row in enumerate(value):
                self.numbers_of(f"{path}[{i}]", row, 3, "a row of three numbers")
        elif kind == "table":
            self.table(path, key, value)
        elif kind == "tables":
            if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
                self.add(
                    path,
                    "type",
                    f"must be an array of tables ([[{key.name}]] sections), got {_describe(value)}",
                )
                return
            if len(value) < key.min_items:
                self.add(path, "count", f"needs at least {key.min_items} entries, got {len(value)}")
            for i, item in enumerate(value):
                self.table(f"{path}[{i}]{_label(item)}", key, item)
        elif kind == "numbers":
            if not isinstance(value, dict):
                self.add(
                    path, "type", f"must be a table of names to numbers, got {_describe(value)}"
                )
                return
            for name, v in value.items():
                if not _is_number(v) or not math.isfinite(float(v)):
                    self.add(
                        _join(path, name), "type", f"must be a finite number, got {_describe(v)}"
                    )
        else:  # pragma: no cover - the format above uses only the kinds listed
            raise AssertionError(kind)

    def numbers_of(self, path: str, value: object, n: int, what: str) -> None:
        if not (isinstance(value, list) and len(value) == n and all(_is_number(v) for v in value)):
            self.add(path, "type", f"must be {what}, got {_describe(value)}")
            return
        if not all(math.isfinite(float(v)) for v in value):
            self.add(path, "finite", f"must be finite numbers, got {value!r}")

    def items(self, path: str, key: Key, value: object) -> None:
        want_str = key.kind == "strs"
        what = "strings" if want_str else "numbers"
        if not isinstance(value, list):
            self.add(path, "type", f"must be a list of {what}, got {_describe(value)}")
            return
        ok = (lambda v: isinstance(v, str) and bool(v)) if want_str else _is_number
        if not all(ok(v) for v in value):
            self.add(path, "type", f"must be a list of {what}, got {value!r}")
            return
        if len(value) < key.min_items:
            self.add(path, "count", f"needs at least {key.min_items} entries, got {len(value)}")
        if key.max_items is not None and len(value) > key.max_items:
            self.add(path, "count", f"takes at most {key.max_items} entries, got {len(value)}")
        if not want_str:
            for i, v in enumerate(value):
                self.bounds(f"{path}[{i}]", key, float(v))

    def table(self, path: str, key: Key, value: object) -> None:
        if not isinstance(value, dict):
            self.add(path, "type", f"must be a table, got {_describe(value)}")
            return
        known = {k.name: k for k in key.keys}
        for name, item in value.items():
            sub = _join(path, name)
            if name in known:
                self.value(sub, known[name], item)
            else:
                self.unknown(sub, name, known)
        for k in key.keys:
            if k.required and k.name not in value:
                self.add(
                    _join(path, k.name),
                    "missing",
                    f"missing: {k.description}",
                )

    def unknown(self, path: str, name: str, known: Mapping[str, Key]) -> None:
        stem, suffix = split_unit(name)
        for k in known.values():
            if suffix and k.unit and split_unit(k.name)[0] == stem:
                self.add(
                    path,
                    "unit",
                    f"wrong unit: this format takes {k.unit} as {k.name!r}, not {UNITS[suffix]}",
                )
                return
        close = [k for k in known if _similar(name, k)]
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        self.add(
            path, "unknown", f"unknown key {name!r}{hint}; this table takes: {', '.join(known)}"
        )

    @staticmethod
    def _unit_hint(key: Key) -> str:
        return f" in {key.unit} (the unit is in the key's name, not the value)" if key.unit else ""


def _label(item: Mapping[str, object]) -> str:
    name = item.get("name")
    return f" ({name})" if isinstance(name, str) else ""


def _similar(a: str, b: str) -> bool:
    """Two key names one edit apart, or one a prefix of the other (typos)."""
    if a.startswith(b) or b.startswith(a):
        return True
    if abs(len(a) - len(b)) > 1:
        return False
    diffs = sum(x != y for x, y in zip(a, b, strict=False)) + abs(len(a) - len(b))
    return diffs <= 1


def check(document: Mapping[str, object]) -> list[Problem]:
    """Every way ``document`` (a parsed TOML file) departs from the format: unknown and
    missing keys, wrong types and units, values out of bounds. Empty when it fits."""
    checker = _Checker()
    checker.table("", FORMAT, dict(document))
    return checker.problems


# -- the JSON Schema of the format ----------------------------------------------------------


def _schema_of(key: Key) -> dict[str, Any]:
    out: dict[str, Any] = {"description": key.description + (f" [{key.unit}]" if key.unit else "")}
    number: dict[str, Any] = {"type": "number"}
    for name, attr in (
        ("minimum", key.minimum),
        ("exclusiveMinimum", key.exclusive_minimum),
        ("maximum", key.maximum),
    ):
        if attr is not None:
            number[name] = attr
    kind = key.kind
    if kind == "float":
        out |= number
    elif kind == "int":
        out |= number | {"type": "integer"}
    elif kind == "str":
        out |= {"type": "string", "minLength": 1}
    elif kind == "bool":
        out["type"] = "boolean"
    elif kind == "enum":
        out |= {"type": "string", "enum": list(key.choices)}
    elif kind == "float_or":
        out["oneOf"] = [number, {"type": "string", "enum": list(key.choices)}]
    elif kind in ("floats", "strs"):
        items = {"type": "string", "minLength": 1} if kind == "strs" else number
        out |= {"type": "array", "items": items, "minItems": key.min_items}
        if key.max_items is not None:
            out["maxItems"] = key.max_items
    elif kind == "vec3":
        out |= {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
    elif kind == "matrix3":
        row = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
        out |= {"type": "array", "items": row, "minItems": 3, "maxItems": 3}
    elif kind == "table":
        out |= _object(key)
    elif kind == "tables":
        out |= {"type": "array", "items": _object(key), "minItems": key.min_items}
    elif kind == "numbers":
        out |= {"type": "object", "additionalProperties": {"type": "number"}}
    return out


def _object(key: Key) -> dict[str, Any]:
    return {
        "type": "object",
        "properties": {k.name: _schema_of(k) for k in key.keys},
        "required": [k.name for k in key.keys if k.required],
        "additionalProperties": False,
    }


def json_schema() -> dict[str, Any]:
    """The format as a JSON Schema (draft 2020-12), for editors (docs/vehicle.schema.json)."""
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://robodolphin.invalid/vehicle.schema.json",
        "title": "robodolphin vehicle file",
        "description": "One multi-link swimmer: its body, joints, servos, foils, gait, control "
        "roles, sensors and the published measurements it is validated against. SI units, "
        "named in every key.",
        **_object(FORMAT),
    }
