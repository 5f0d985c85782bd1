"""How the plant is compiled: numba's `njit`, cached on disk, and one handle on its constants.

Every stage function that `plant.step` runs is decorated with `jit` or `jit_inline` below
(the integrator's forms are compiled with the function they integrate, integrator.py): the
same readable function is what Python calls (tests, diagnostics) and what the compiled step
calls, so there is one implementation. numba compiles each function the first time it meets
a new set of argument types and, with ``cache=True``, writes the machine code next to the
sources; a later process loads it instead of compiling (`python -m sitl_plant.compile`
builds it once; the Makefile runs it before tests, runs and benchmarks).

Two things numba does not do by itself, done here:

* **A change in any stage invalidates every cached function.** numba checks only the file
  of the function it loads, not those of the functions that it calls and that were
  compiled into it: an edited `foils.py` would leave a stale `plant.advance`. So the cache
  lives in a directory named by a hash of every compiled module of the package
  (`CACHE_DIR`): another source, another directory. A user's ``NUMBA_CACHE_DIR`` is kept
  as the parent of that directory; numba's own setting is changed only while a plant
  function is decorated.
* **Constants pass as one pointer.** numba works out the type of every argument on every
  call; for the plant's constants — nested named tuples of some 40 arrays — that costs
  10 µs a call from Python, a third of a step. `ModelRef` (a numba StructRef) holds them
  instead: its type is read once, when it is made, and a call passes one pointer (0.7 µs).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal, TypeVar, cast

import numba
from numba.core import config as numba_config
from numba.core import types
from numba.experimental import structref

F = TypeVar("F", bound=Callable[..., Any])

PACKAGE_DIR = Path(__file__).parent
#: The package's modules that hold compiled code; their sources name the cache directory
#: (tests/plant/test_compiled.py checks that no other module compiles anything).
COMPILED_MODULES = (
    "compiled",
    "foils",
    "forces",
    "geometry",
    "inertia",
    "integrator",
    "kinematics",
    "plant",
    "rigid_body",
    "servos",
    "six_dof_kernel",
    "state",
    "world",
)


def _cache_dir() -> Path:
    digest = hashlib.sha256()
    for name in COMPILED_MODULES:
        path = PACKAGE_DIR / f"{name}.py"
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    user = os.environ.get("NUMBA_CACHE_DIR")
    parent = Path(user) if user else PACKAGE_DIR / "__pycache__"
    return parent / f"numba-{digest.hexdigest()[:16]}"


CACHE_DIR = _cache_dir()


def jit(fn: F) -> F:
    """`numba.njit(cache=True)` with the cache in `CACHE_DIR` (nopython, IEEE arithmetic:
    no fastmath, so the compiled code rounds as Python does, operation by operation)."""
    return _compile(fn, "never")


def jit_inline(fn: F) -> F:
    """`jit`, and inlined where compiled code calls it (numba's ``inline="always"``): for
    the small functions of the inner loop, whose calls would otherwise cost more than
    their work (a call counts a reference to every array it passes)."""
    return _compile(fn, "always")


def _compile(fn: F, inline: Literal["never", "always"]) -> F:
    # numba's cache locator reads CACHE_DIR here, when the function is decorated (numba's
    # type stubs do not list its configuration variables: hence the ignores)
    saved = numba_config.CACHE_DIR  # type: ignore[attr-defined]
    numba_config.CACHE_DIR = str(CACHE_DIR)  # type: ignore[attr-defined]
    try:
        dispatcher = numba.njit(cache=True, inline=inline)(fn)
    finally:
        numba_config.CACHE_DIR = saved  # type: ignore[attr-defined]
    return cast(F, dispatcher)  # the dispatcher is called as `fn` is


@structref.register
class ModelRefType(types.StructRef):
    """numba's type of a `ModelRef`: one field, ``model``, of whatever type it holds."""

    def preprocess_fields(self, fields: Any) -> Any:
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class ModelRef(structref.StructRefProxy):
    """A compiled function's handle on a model's constants (`make_ref`); opaque to Python."""

    model: Any  # the named tuple it holds (read in compiled code)


structref.define_proxy(ModelRef, ModelRefType, ["model"])


@jit
def make_ref(model: Any) -> ModelRef:
    """A `ModelRef` holding `model` (a named tuple of arrays and numbers)."""
    return ModelRef(model)
