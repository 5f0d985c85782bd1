"""The parameter store: typed, validated, persisted values of the parameter table.

Every parameter is declared once in ``firmware_py.param_table`` with its name, type,
default, unit, range and description. The store refuses a value that is NaN, infinite,
outside the range, not integral for an integer parameter, or that makes the configuration
as a whole invalid (checked by an optional validator), and says why; a refused value is
never stored. Saving is atomic (``persist.write_atomic``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

from firmware_py.persist import write_atomic

MAX_NAME_LEN = 16  # MAVLink PARAM_* param_id is char[16]
FILE_FORMAT = "robodolphin-params"
FILE_VERSION = 1

Value = float | int


class ParamType(Enum):
    FLOAT = "float"  # MAV_PARAM_TYPE_REAL32 on the wire
    INT = "int"  # MAV_PARAM_TYPE_INT32 on the wire


@dataclass(frozen=True)
class ParamDef:
    name: str
    ptype: ParamType
    default: Value
    unit: str  # "" for dimensionless or flags
    min: Value
    max: Value
    description: str

    def __post_init__(self) -> None:
        if not (0 < len(self.name) <= MAX_NAME_LEN and self.name.isascii()):
            raise ValueError(f"parameter name {self.name!r} must be 1–16 ASCII characters")
        if not self.min <= self.default <= self.max:
            raise ValueError(
                f"{self.name}: default {self.default} outside [{self.min}, {self.max}]"
            )

    def check(self, value: float) -> tuple[Value | None, str]:
        """(value converted to the parameter's type, "") or (None, reason)."""
        if not math.isfinite(value):
            return None, f"{self.name}: {value} is not a finite number"
        if self.ptype is ParamType.INT:
            if value != int(value):
                return None, f"{self.name}: {value} is not an integer"
            converted: Value = int(value)
        else:
            converted = float(value)
        if not self.min <= converted <= self.max:
            return None, (
                f"{self.name}: {value} outside [{self.min}, {self.max}]"
                + (f" {self.unit}" if self.unit else "")
            )
        return converted, ""


@dataclass(frozen=True)
class SetResult:
    ok: bool
    value: Value | None  # the value now stored (the old one when refused); None if unknown
    reason: str  # why it was refused, "" when accepted


class ParamFileError(Exception):
    """A parameter file could not be read; nothing was changed."""


# A validator sees the whole table with a proposed change and returns "" if the
# configuration is coherent, else the reason (e.g. a servo whose minimum exceeds its trim).
Validator = Callable[[Mapping[str, Value]], str]


class ParamStore:
    """Current values of a parameter table."""

    def __init__(self, defs: tuple[ParamDef, ...], validator: Validator | None = None) -> None:
        self._defs = {d.name: d for d in defs}
        if len(self._defs) != len(defs):
            raise ValueError("a parameter name is declared twice")
        self._order = tuple(d.name for d in defs)
        self._values: dict[str, Value] = {d.name: d.default for d in defs}
        self._validator = validator
        self.version = 0  # bumped on every accepted change, so users can cache derived config
        if validator is not None and (reason := validator(self._values)):
            raise ValueError(f"the defaults are not coherent: {reason}")

    def __contains__(self, name: object) -> bool:
        return name in self._defs

    def __getitem__(self, name: str) -> Value:
        return self._values[name]

    def __len__(self) -> int:
        return len(self._order)

    def __iter__(self) -> Iterator[str]:
        return iter(self._order)

    def definition(self, name: str) -> ParamDef:
        return self._defs[name]

    def index_of(self, name: str) -> int:
        return self._order.index(name)

    def name_at(self, index: int) -> str:
        return self._order[index]

    def values(self) -> dict[str, Value]:
        return dict(self._values)

    def set(self, name: str, value: float) -> SetResult:
        """Validate and store one value; refused values leave the store unchanged."""
        definition = self._defs.get(name)
        if definition is None:
            return SetResult(False, None, f"unknown parameter {name!r}")
        converted, reason = definition.check(value)
        if converted is None:
            return SetResult(False, self._values[name], reason)
        if self._validator is not None:
            proposal = dict(self._values)
            proposal[name] = converted
            if reason := self._validator(proposal):
                return SetResult(False, self._values[name], f"{name}: {reason}")
        if self._values[name] != converted:
            self._values[name] = converted
            self.version += 1
        return SetResult(True, converted, "")

    def to_json(self) -> bytes:
        body = {"format": FILE_FORMAT, "version": FILE_VERSION, "params": self._values}
        return (json.dumps(body, indent=1, sort_keys=True) + "\n").encode()

    def save(self, path: Path) -> None:
        write_atomic(Path(path), self.to_json())

    def load(self, path: Path) -> list[str]:
        """Load values saved by ``save``. Returns warnings for entries skipped (unknown names,
        refused values); raises ``ParamFileError`` and changes nothing if the file is not a
        complete parameter file."""
        try:
            body = json.loads(Path(path).read_bytes())
        except (OSError, ValueError) as exc:
            raise ParamFileError(f"cannot read parameters from {path}: {exc}") from exc
        if not (
            isinstance(body, dict)
            and body.get("format") == FILE_FORMAT
            and isinstance(body.get("params"), dict)
        ):
            raise ParamFileError(f"{path} is not a robodolphin parameter file")
        warnings: list[str] = []
        candidate = dict(self._values)
        for name, value in body["params"].items():
            definition = self._defs.get(name)
            if definition is None:
                warnings.append(f"unknown parameter {name!r} ignored")
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                warnings.append(f"{name}: {value!r} is not a number, default kept")
                continue
            converted, reason = definition.check(value)
            if converted is None:
                warnings.append(f"{reason}; default kept")
                continue
            candidate[name] = converted
        if self._validator is not None and (reason := self._validator(candidate)):
            raise ParamFileError(f"{path}: parameters are not coherent: {reason}")
        self._values = candidate
        self.version += 1
        return warnings

    def markdown(self) -> str:
        """The table as Markdown (docs/parameters.md is generated from it)."""
        lines = [
            "| name | type | default | unit | range | description |",
            "|---|---|---|---|---|---|",
        ]
        for name in self._order:
            d = self._defs[name]
            description = d.description.replace("|", r"\|")
            lines.append(
                f"| `{d.name}` | {d.ptype.value} | {d.default} | {d.unit} "
                f"| {d.min} … {d.max} | {description} |"
            )
        return "\n".join(lines) + "\n"
