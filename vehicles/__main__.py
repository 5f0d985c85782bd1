"""``python -m vehicles``: check vehicle files, list the shipped ones, print the schema.

python -m vehicles check FILE|NAME …   every problem of each file; exit 2 if any
python -m vehicles list                the shipped vehicles
python -m vehicles schema              the JSON Schema (docs/vehicle.schema.json)
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import vehicles


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m vehicles",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", required=True)
    check = sub.add_parser("check", help="check vehicle files (shipped names or paths)")
    check.add_argument("files", nargs="+", metavar="FILE|NAME")
    sub.add_parser("list", help="the shipped vehicles")
    sub.add_parser("schema", help="print the JSON Schema of the format")
    args = parser.parse_args(argv)
    if args.command == "schema":
        print(json.dumps(vehicles.json_schema(), indent=2, ensure_ascii=False))
        return 0
    if args.command == "list":
        for name in vehicles.shipped():
            v = vehicles.load(name)
            print(f"{name:10s} {v.name} ({v.family}, {v.length_m:g} m, {v.n_joints} joints)")
        return 0
    bad = 0
    for item in args.files:
        try:
            v = vehicles.load(item)
        except vehicles.VehicleFileError as exc:
            print(exc, file=sys.stderr)
            bad += 1
            continue
        print(
            f"{item}: ok — {v.name}: {v.n_joints} joints ({len(v.body_joints)} in the body), "
            f"{len(v.foils)} foils, {len(v.references)} references"
        )
    return 2 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
