"""The plant boundary is the hardware boundary: sitl_plant never imports firmware_py."""

import ast
from pathlib import Path

import sitl_plant

PKG = Path(sitl_plant.__file__).parent


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


def test_no_module_of_sitl_plant_imports_firmware_py() -> None:
    sources = sorted(PKG.rglob("*.py"))
    assert len(sources) >= 10
    for src in sources:
        bad = {m for m in _imported_modules(src) if m.split(".")[0] == "firmware_py"}
        assert not bad, f"{src.name} imports {bad}"
        assert "firmware_py" not in src.read_text(encoding="utf-8").replace(
            "Never imports firmware_py", ""
        ).replace("never imports `firmware_py`", ""), f"{src.name} mentions firmware_py"
