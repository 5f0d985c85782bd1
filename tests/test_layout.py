"""The layout tells the story (issue 16), and stays so: the packages import one another in
one direction only, no module imports itself round a cycle, and the files of the firmware,
the plant, the ground station and the simulation runner stay small enough to read in one
sitting (tests/ is not limited)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("vehicles", "firmware_py", "sitl_plant", "mavzenoh", "groundstation", "sitl_runner")
PACKAGES += ("robodolphin_gym", "bench")
MAX_LINES = 600  # issue 16's limit for groundstation/ and sitl_runner/, issue 28's for the rest
LIMITED = ("vehicles", "firmware_py", "sitl_plant", "groundstation", "sitl_runner")

# package → the project packages it must never import (the arrows of README's layout); the
# firmware evaluates a learned policy in numpy: never torch, stable-baselines3 or Gymnasium
LEARNING_LIBRARIES = {"torch", "stable_baselines3", "gymnasium"}
FORBIDDEN = {
    # the vehicle file's loader is the ground floor: both sides read it, it reads neither
    "vehicles": {
        "firmware_py",
        "sitl_plant",
        "mavzenoh",
        "groundstation",
        "sitl_runner",
        "robodolphin_gym",
        "bench",
    },
    "firmware_py": {"sitl_plant", "groundstation", "sitl_runner", "robodolphin_gym", "bench"}
    | LEARNING_LIBRARIES,
    "sitl_plant": {"firmware_py", "groundstation", "sitl_runner", "robodolphin_gym"},
    "mavzenoh": {"firmware_py", "sitl_plant", "groundstation", "sitl_runner"},
    "groundstation": {"sitl_plant", "robodolphin_gym", "bench"},
    "sitl_runner": {"robodolphin_gym", "bench"},
}
# the one way from the ground station into the runner: `dolphin-gcs experiment` hands over
GCS_TO_RUNNER = {"groundstation/cli/experiment.py"}


def modules() -> dict[str, Path]:
    """Dotted module name → its file, for every project module."""
    found: dict[str, Path] = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join(parts)] = path
    return found


def imports(path: Path, name: str, *, module_level_only: bool) -> set[str]:
    """The modules ``path`` imports (relative imports resolved); only those run at import
    time when ``module_level_only`` (not inside functions, not under TYPE_CHECKING)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()

    def visit(nodes: list[ast.stmt]) -> None:
        for node in nodes:
            if isinstance(node, ast.Import):
                out.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*anchor, base] if base else anchor)
                out.add(base)
                out.update(f"{base}.{alias.name}" for alias in node.names)
            elif isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                continue
            elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                if not module_level_only:
                    visit(node.body)
            elif hasattr(node, "body"):
                for field in ("body", "orelse", "finalbody", "handlers"):
                    visit([n for n in getattr(node, field, []) if isinstance(n, ast.stmt)])
                for handler in getattr(node, "handlers", []):
                    visit(handler.body)

    visit(tree.body)
    return out


def test_the_packages_import_one_another_one_way() -> None:
    found = modules()
    assert len(found) > 100
    for name, path in found.items():
        package = name.split(".")[0]
        used = {m.split(".")[0] for m in imports(path, name, module_level_only=False)}
        bad = used & FORBIDDEN.get(package, set())
        assert not bad, f"{name} imports {sorted(bad)}"
        rel = path.relative_to(ROOT).as_posix()
        if package == "groundstation" and "sitl_runner" in used:
            assert rel in GCS_TO_RUNNER, f"{rel} imports the simulation runner"


def test_no_module_imports_itself_round_a_cycle() -> None:
    found = modules()
    graph = {
        name: {m for m in imports(path, name, module_level_only=True) if m in found} - {name}
        for name, path in found.items()
    }
    # a package's __init__ importing its own submodules is not a cycle of the layout
    for name in graph:
        graph[name] = {m for m in graph[name] if not m.startswith(name + ".")}
    state: dict[str, int] = {}  # 1 on the DFS stack, 2 done
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle = [*stack[stack.index(nxt) :], nxt]
                pytest.fail("import cycle: " + " → ".join(cycle))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)


@pytest.mark.parametrize("package", LIMITED)
def test_no_file_of_the_firmware_plant_ground_station_or_runner_is_over_600_lines(
    package: str,
) -> None:
    long = {
        path.relative_to(ROOT).as_posix(): n
        for path in (ROOT / package).rglob("*.py")
        if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert not long, f"split these (issues 16, 28: none over {MAX_LINES} lines): {long}"


# the firmware's protocols: MAVLink is built and parsed here and nowhere else in firmware_py/
MAVLINK_PLACES = ("firmware_py.comms", "firmware_py.app")
MAVLINK_CONTRACT = {"firmware_py.hil"}  # the plant ↔ firmware HIL contract (docs/interface.md)


def test_the_algorithms_know_no_mavlink() -> None:
    """Issue 28: outside firmware_py/comms/ and app/ no firmware module imports pymavlink or
    the protocols (the HIL contract's one module excepted)."""
    for name, path in modules().items():
        if not name.startswith("firmware_py.") or name.startswith(MAVLINK_PLACES):
            continue
        if name in MAVLINK_CONTRACT:
            continue
        used = imports(path, name, module_level_only=False)
        bad = {m for m in used if m.startswith(("pymavlink", *MAVLINK_PLACES))}
        assert not bad, f"{name} imports {sorted(bad)}: MAVLink belongs in firmware_py/comms/"


def test_the_firmware_flies_a_policy_without_a_learning_library(tmp_path: Path) -> None:
    # Statically (above: FORBIDDEN) and at run time: the firmware process, a policy loaded
    # and evaluated in its tick, has not imported torch, stable-baselines3 or Gymnasium.
    import subprocess
    import sys

    from tests.gym.test_learning_envs import random_policy_file

    policy = random_policy_file(tmp_path / "p.npz")
    code = (
        "import sys, numpy as np; import firmware_py.app.main;"
        "from firmware_py.learned.mlp import load_policy;"
        "from firmware_py.learned.observation import LOOKAHEAD_VIEW;"
        f"p = load_policy({str(policy)!r}); p.act(np.zeros(len(LOOKAHEAD_VIEW), np.float32));"
        "print(sorted(m for m in ('torch', 'stable_baselines3', 'gymnasium') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
    # and the static rule would catch an import of one
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    import torch\n")
    assert "torch" in imports(bad, "firmware_py.bad", module_level_only=False)
    assert "torch" in FORBIDDEN["firmware_py"] and "stable_baselines3" in FORBIDDEN["firmware_py"]
