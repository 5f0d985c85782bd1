"""filterpy's ``ExtendedKalmanFilter``, imported without the rest of filterpy.

``import filterpy.kalman`` runs filterpy's package ``__init__``, which imports every module
filterpy has — every filter, its plotting helpers, ``filterpy.stats`` with ``scipy.stats``
and ``scipy.sparse`` — about 0.5 s of every firmware start on the development machine
(``python -X importtime``, docs/performance.md), for code the firmware never runs. The EKF
module itself needs numpy, ``scipy.linalg`` (``inv`` in its update), two helpers of
``filterpy.common`` (``pretty_str``, ``reshape_z``, in ``common/helpers.py``, numpy only)
and ``filterpy.stats.logpdf`` (only for its ``log_likelihood`` property).

``load()`` runs filterpy's own, unchanged ``kalman/EKF.py`` and ``common/helpers.py`` from
the installed package, with those two imports given the helpers module and a ``logpdf``
that imports the real one (all of filterpy) the first time it is called. When filterpy is
already imported (a test comparing with it), its own module is used.
"""

from __future__ import annotations

import builtins
import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

EKF_MODULE = "filterpy.kalman.EKF"


def _logpdf(*args: Any, **kwargs: Any) -> Any:
    """filterpy.stats.logpdf, imported (with all of filterpy) on the first call."""
    from filterpy.stats import logpdf

    return logpdf(*args, **kwargs)


def _run(name: str, path: Path, imports: dict[str, ModuleType]) -> ModuleType:
    """Execute the file ``path`` as a module ``name`` whose ``import`` statements of the
    names in ``imports`` get those modules instead."""

    def _import(module: str, *args: Any, **kwargs: Any) -> Any:
        if module in imports:
            return imports[module]
        return builtins.__import__(module, *args, **kwargs)

    module = ModuleType(name)
    module.__file__ = str(path)
    module.__dict__["__builtins__"] = {**vars(builtins), "__import__": _import}
    exec(compile(path.read_text(encoding="utf-8"), path, "exec"), module.__dict__)
    return module


def load() -> ModuleType:
    """The module of filterpy's ``ExtendedKalmanFilter``."""
    if EKF_MODULE in sys.modules:
        return sys.modules[EKF_MODULE]
    spec = importlib.util.find_spec("filterpy")  # locates the package without running it
    if spec is None or spec.origin is None:
        raise ImportError("filterpy is not installed")
    root = Path(spec.origin).parent
    helpers = _run("filterpy.common.helpers", root / "common" / "helpers.py", {})
    stats = ModuleType("filterpy.stats")
    stats.__dict__["logpdf"] = _logpdf
    return _run(
        EKF_MODULE,
        root / "kalman" / "EKF.py",
        {"filterpy.common": helpers, "filterpy.stats": stats},
    )


ExtendedKalmanFilter: Any = load().ExtendedKalmanFilter
