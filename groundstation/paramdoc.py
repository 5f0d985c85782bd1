"""Units, ranges and descriptions of parameters, for display only.

MAVLink's parameter protocol carries names, values and types but no units or ranges. For
robodolphin they are in ``docs/parameters.md``, the table generated from the firmware's
parameter table (``python -m firmware_py.param_table``); the ground station reads that
Markdown table — found next to the package in a source checkout, or given with
``--param-doc FILE`` — and shows names and values only when there is none. It never
decides anything from it: the vehicle checks every value it is sent.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

DEFAULT_DOC = Path(__file__).resolve().parent.parent / "docs" / "parameters.md"
_CELL_SPLIT = re.compile(r"(?<!\\)\|")


@dataclass(frozen=True)
class ParamDoc:
    name: str
    type: str  # "int" or "float"
    default: str
    unit: str
    range: str  # e.g. "0.1 … 10.0"
    description: str


def parse_param_doc(text: str) -> dict[str, ParamDoc]:
    """Rows of the Markdown table ``| `NAME` | type | default | unit | range | description |``."""
    docs: dict[str, ParamDoc] = {}
    for line in text.splitlines():
        line = line.strip()
        if not line.startswith("|"):
            continue
        cells = [c.strip().replace("\\|", "|") for c in _CELL_SPLIT.split(line)[1:-1]]
        if len(cells) != 6 or not cells[0].startswith("`"):
            continue  # the header, the rule, or another table
        name = cells[0].strip("`")
        docs[name] = ParamDoc(name, *cells[1:])
    return docs


def load_param_doc(path: Path | None = None) -> dict[str, ParamDoc]:
    """The table from ``path`` (default: the checkout's docs/parameters.md); {} if absent."""
    path = DEFAULT_DOC if path is None else path
    try:
        return parse_param_doc(path.read_text(encoding="utf-8"))
    except OSError:
        return {}
