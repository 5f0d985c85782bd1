"""The compiled plant: every module that compiles code names the cache, and a new process
loads the step from the cache instead of compiling it."""

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import sitl_plant
from sitl_plant.compiled import CACHE_DIR, COMPILED_MODULES

PKG = Path(sitl_plant.__file__).parent
_DECORATORS = {"jit", "jit_inline", "njit"}

STEP_IN_A_NEW_PROCESS = """
import json, sys
from sitl_plant import Gait, PlantConfig, PlantState, gait_pwm_us, step
from sitl_plant.compiled import CACHE_DIR
from sitl_plant.plant import advance
s = step(PlantState.initial(), gait_pwm_us(Gait(), 0.1), 0.02, PlantConfig())
stats = advance.stats
print(json.dumps({"hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values()),
                  "x": float(s.eta[0]), "cache": str(CACHE_DIR)}))
"""


def _compiling_modules() -> set[str]:
    names = set()
    for src in PKG.glob("*.py"):
        tree = ast.parse(src.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef):
                for dec in node.decorator_list:
                    name = dec.attr if isinstance(dec, ast.Attribute) else getattr(dec, "id", "")
                    if name in _DECORATORS:
                        names.add(src.stem)
    return names


def test_every_module_with_compiled_code_names_the_cache() -> None:
    """A change in any of them must give another cache directory (compiled.py)."""
    compiling = _compiling_modules()
    assert {"plant", "kinematics", "forces", "foils", "integrator"} <= compiling
    assert compiling <= set(COMPILED_MODULES)
    assert "geometry" in COMPILED_MODULES  # its joint counts are compiled in as constants
    assert CACHE_DIR.name.startswith("numba-")
    if "NUMBA_CACHE_DIR" not in os.environ:
        assert CACHE_DIR.parent == PKG / "__pycache__"  # next to the sources


def _step_in_a_new_process() -> dict:
    out = subprocess.run(
        [sys.executable, "-c", STEP_IN_A_NEW_PROCESS],
        capture_output=True,
        text=True,
        check=True,
        timeout=280,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_new_process_loads_the_step_from_the_cache() -> None:
    """What `dolphin-plant` and every worker do: import the package, step — and find the
    compiled step in the cache next to the sources (the first run here may compile it)."""
    _step_in_a_new_process()
    second = _step_in_a_new_process()
    assert second["hits"] == 1 and second["misses"] == 0
    assert second["cache"] == str(CACHE_DIR)
    assert second["x"] > 0.9
