"""The ``--vehicle`` option, as every command that starts a vehicle takes it.

    parser = argparse.ArgumentParser(...); add_vehicle_option(parser)
    vehicle = vehicle_from_args(args, parser)   # or exits 2 with every problem of the file

A bad file is refused before anything starts: each problem on its own line with the path
of the offending field and the rule, and exit code 2 (argparse's, for bad input).
"""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

from vehicles import DEFAULT, Vehicle, VehicleFileError, load, shipped


def add_vehicle_option(parser: argparse.ArgumentParser, dest: str = "vehicle") -> None:
    parser.add_argument(
        "--vehicle",
        dest=dest,
        default=DEFAULT,
        metavar="NAME|FILE",
        help=(
            f"the vehicle: a shipped one ({', '.join(shipped())}) or a vehicle file "
            f"(TOML, docs/vehicles.md); default {DEFAULT}, the paper's"
        ),
    )


def refuse(parser: argparse.ArgumentParser, error: VehicleFileError) -> NoReturn:
    """Print every problem of a vehicle file and exit 2."""
    print(f"{parser.prog}: error: {error}", file=sys.stderr)
    print(
        f"{parser.prog}: the vehicle file format: docs/vehicles.md, docs/vehicle.schema.json",
        file=sys.stderr,
    )
    raise SystemExit(2)


def vehicle_from_args(
    args: argparse.Namespace, parser: argparse.ArgumentParser, dest: str = "vehicle"
) -> Vehicle:
    """The vehicle ``--vehicle`` names, checked; a bad one ends the command (exit 2)."""
    try:
        return load(getattr(args, dest))
    except VehicleFileError as exc:
        refuse(parser, exc)
