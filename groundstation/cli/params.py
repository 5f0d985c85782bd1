"""Parameter commands: param get, set, list (with units and ranges from docs/parameters.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from groundstation.cli.common import EXIT_OK, Adder, connect
from groundstation.client import ParamValue

if TYPE_CHECKING:
    from groundstation.paramdoc import ParamDoc


def _param_docs(args: argparse.Namespace) -> dict[str, ParamDoc]:
    from groundstation.paramdoc import load_param_doc

    return load_param_doc(args.param_doc)


def _param_line(pv: ParamValue, docs: dict[str, ParamDoc]) -> str:
    value = str(pv.value) if pv.is_int else f"{pv.value:.7g}"
    doc = docs.get(pv.name)
    if doc is None:
        return f"{pv.name:<16} {value:>12}"
    return f"{pv.name:<16} {value:>12} {doc.unit:<14} {doc.range:<18} {doc.description}"


def cmd_param(args: argparse.Namespace) -> int:
    docs = _param_docs(args)
    with connect(args) as s:
        c = s.client
        if args.action == "get":
            for name in args.names:
                print(_param_line(c.param_get(name.upper()), docs))
        elif args.action == "set":
            print(_param_line(c.param_set(args.name.upper(), args.value), docs))
        else:
            values = c.param_list(progress=None)
            wanted = (args.filter or "").upper()
            shown = [pv for pv in values if wanted in pv.name]
            if docs:
                print(f"{'name':<16} {'value':>12} {'unit':<14} {'range':<18} description")
            for pv in shown:
                print(_param_line(pv, docs))
            print(f"{len(shown)} of {len(values)} parameters", file=sys.stderr)
    return EXIT_OK


def register(add: Adder, conn: argparse.ArgumentParser) -> None:
    """Add param get, set and list to ``dolphin-gcs`` (``conn``: the connection options)."""
    doc = argparse.ArgumentParser(add_help=False)
    doc.add_argument(
        "--param-doc",
        type=Path,
        metavar="FILE",
        help="parameter table to show units and ranges from "
        "(default: the checkout's docs/parameters.md; names and values only without it)",
    )
    p = add(
        "param",
        cmd_param,
        "Read, set and list parameters (units and ranges from docs/parameters.md when it "
        "is found). Connection options go after the action: param get NAME --connect URL.",
    )
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    g = actions.add_parser(
        "get", help="print parameters", description="Print parameters.", parents=[conn, doc]
    )
    g.add_argument("names", nargs="+", metavar="NAME")
    st = actions.add_parser(
        "set",
        help="set a parameter (the vehicle may refuse)",
        description="Set a parameter; exit 1 if the vehicle keeps another value.",
        parents=[conn, doc],
    )
    st.add_argument("name", metavar="NAME")
    st.add_argument("value", type=float, metavar="VALUE")
    ls = actions.add_parser(
        "list",
        help="list every parameter",
        description="List every parameter.",
        parents=[conn, doc],
    )
    ls.add_argument("--filter", metavar="TEXT", help="only names containing TEXT")
