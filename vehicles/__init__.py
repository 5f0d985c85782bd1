"""Vehicles as data: one TOML file per multi-link swimmer, read by one typed loader.

Both sides of the hardware boundary read the same file and neither imports the other: the
plant (`sitl_plant`) builds its physics from it, the firmware (`firmware_py`) takes its
frame — joints, roles, servo channels, CPG topology, body length — from it at start-up, as
ArduPilot takes a frame class. This package imports neither (tests/test_layout.py).

    vehicle = vehicles.load("fish")          # a shipped vehicle, by name
    vehicle = vehicles.load("my_robot.toml") # or any file

The format: `spec.py` (and docs/vehicle.schema.json, generated from it); how to describe a
robot: docs/vehicles.md. ``python -m vehicles check FILE`` checks a file.
"""

from __future__ import annotations

import functools
from pathlib import Path

from vehicles.check import json_schema
from vehicles.load import VehicleFileError, load_file, loads
from vehicles.model import (
    Control,
    Foil,
    Gait,
    Hull,
    Joint,
    Link,
    Reference,
    Sensors,
    Servo,
    Trim,
    Vehicle,
)
from vehicles.spec import FORMAT_VERSION, Problem

DATA_DIR = Path(__file__).parent / "data"
DEFAULT = "dolphin"  # the paper's robot


def shipped() -> tuple[str, ...]:
    """Names of the vehicles that ship with robodolphin."""
    return tuple(sorted(p.stem for p in DATA_DIR.glob("*.toml")))


def resolve(name_or_path: str | Path) -> Path:
    """The file a ``--vehicle`` value names: a shipped name, or a path to a file."""
    text = str(name_or_path)
    if text in shipped():
        return DATA_DIR / f"{text}.toml"
    path = Path(text)
    if path.suffix == ".toml" or path.exists() or "/" in text:
        return path
    raise VehicleFileError(
        text,
        [
            Problem(
                "(name)",
                "exists",
                f"no shipped vehicle {text!r} (shipped: {', '.join(shipped())}) and no such file",
            )
        ],
    )


@functools.lru_cache(maxsize=32)
def _load_cached(path: str, key: str, mtime_ns: int) -> Vehicle:
    return load_file(path, key=key)


def load(name_or_path: str | Path = DEFAULT) -> Vehicle:
    """Read and check a vehicle (shipped name or file); raises `VehicleFileError` with
    every problem of the file. Loaded once per file and version (the result is frozen)."""
    path = resolve(name_or_path)
    key = path.stem
    try:
        mtime = path.stat().st_mtime_ns
    except OSError:
        return load_file(path, key=key)  # reports the file that cannot be read
    return _load_cached(str(path), key, mtime)


def default() -> Vehicle:
    """The paper's dolphin."""
    return load(DEFAULT)


__all__ = [
    "DATA_DIR",
    "DEFAULT",
    "FORMAT_VERSION",
    "Control",
    "Foil",
    "Gait",
    "Hull",
    "Joint",
    "Link",
    "Problem",
    "Reference",
    "Sensors",
    "Servo",
    "Trim",
    "Vehicle",
    "VehicleFileError",
    "default",
    "json_schema",
    "load",
    "load_file",
    "loads",
    "resolve",
    "shipped",
]
