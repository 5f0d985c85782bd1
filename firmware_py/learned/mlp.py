"""A learned policy as the firmware flies it: a plain MLP weight file, evaluated in numpy.

A policy trained with stable-baselines3 (``robodolphin_gym.export``) is written as one
``.npz`` (numpy's zip of arrays, read with ``allow_pickle=False``: no code is loaded):

* ``format`` = "robodolphin-mlp-policy", ``version`` = 1;
* ``meta``: a JSON text — ``kind`` (what the action sets: "lookahead"), ``action`` (how it
  maps: "residual" Δ = base_L·L·ratio^a, or "absolute" Δ/L log-even over [low_L, high_L];
  ``firmware_py.guidance.lookahead``), ``base_L``, ``ratio``, ``low_L``, ``high_L``,
  ``decision_period_s`` (how often the policy acts; the action is held in between),
  ``observation`` (the names of the entries it was trained on, which must be
  ``firmware_py.learned.observation.LOOKAHEAD_VIEW``'s), ``activation`` ("tanh" | "relu":
  the hidden layers'), ``squash`` ("clip": PPO's action clipped to [−1, 1] | "tanh": SAC's),
  ``obs_clip`` and ``obs_epsilon`` (VecNormalize's), and ``training`` (how it was made:
  free-form, for people);
* ``W0, b0, W1, b1, …``: the layers, W_i of shape (out, in), b_i of shape (out,);
* ``obs_mean``, ``obs_var``: the observation normalisation (VecNormalize's running mean and
  variance), one value per entry.

The forward pass is stable-baselines3's deterministic ``predict`` (tests compare the two
to 1e-6):

    x = clip((obs − mean)/√(var + ε), −c, c) as float32;  x ← act(W_i x + b_i) (hidden)
    a = W_last x + b_last;  a ← clip(a, −1, 1) (PPO) or tanh(a) (SAC)

evaluated in float64 and handed over as float32. A file that is missing, not such a file,
or inconsistent is refused with the reason (``PolicyFileError``), and the firmware does not
start with it.
"""

from __future__ import annotations

import json
import math
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from firmware_py.guidance.lookahead import absolute_lookahead_L, residual_scale
from firmware_py.learned.observation import LOOKAHEAD_VIEW, field_names

FILE_FORMAT = "robodolphin-mlp-policy"
FILE_VERSION = 1
KINDS = ("lookahead",)
ACTIONS = ("residual", "absolute")
ACTIVATIONS = ("tanh", "relu")
SQUASHES = ("clip", "tanh")
MAX_PARAMETERS = 200_000  # a look-ahead needs a few thousand; a file larger is not one of ours
FloatArray = npt.NDArray[np.float64]


class PolicyFileError(ValueError):
    """A policy file could not be used; the reason says why."""


@dataclass(frozen=True, eq=False)
class MlpPolicy:
    """A loaded policy (module docstring). ``act`` maps one observation to one action."""

    weights: tuple[FloatArray, ...]  # W_i (out, in)
    biases: tuple[FloatArray, ...]  # b_i (out,)
    obs_mean: FloatArray
    obs_var: FloatArray
    meta: dict[str, Any] = field(repr=False)
    source: str = ""  # the file it came from, for messages

    @property
    def kind(self) -> str:
        return str(self.meta["kind"])

    @property
    def decision_period_s(self) -> float:
        return float(self.meta["decision_period_s"])

    @property
    def n_parameters(self) -> int:
        return sum(w.size + b.size for w, b in zip(self.weights, self.biases, strict=True))

    def act(self, obs: npt.NDArray[np.floating[Any]]) -> npt.NDArray[np.float32]:
        """The deterministic action in [−1, 1] for one observation (float32 entries), as
        float32 — the dtype stable-baselines3's ``predict`` hands the environment."""
        meta = self.meta
        std = np.sqrt(self.obs_var + float(meta["obs_epsilon"]))
        clip = float(meta["obs_clip"])
        x = np.clip((np.asarray(obs, dtype=np.float32) - self.obs_mean) / std, -clip, clip)
        x = x.astype(np.float32).astype(np.float64)  # VecNormalize hands float32 to the net
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = w @ x + b
            if i < last:
                x = np.tanh(x) if meta["activation"] == "tanh" else np.maximum(x, 0.0)
        action = np.tanh(x) if meta["squash"] == "tanh" else np.clip(x, -1.0, 1.0)
        return action.astype(np.float32)

    def lookahead(self, action: float) -> tuple[float, float]:
        """The look-ahead an action asks for, as (base Δ/L, scale): Δ = base · scale
        (``firmware_py.guidance.lookahead``; the product is left to guidance, which forms it
        as the learning environment's residual does)."""
        meta = self.meta
        if meta["action"] == "residual":
            return float(meta["base_L"]), residual_scale(action, float(meta["ratio"]))
        return absolute_lookahead_L(action, float(meta["low_L"]), float(meta["high_L"])), 1.0


def _number(meta: dict[str, Any], key: str, low: float, high: float) -> float:
    value = meta.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise PolicyFileError(f"meta {key!r} must be a number, got {value!r}")
    if not (math.isfinite(value) and low <= value <= high):
        raise PolicyFileError(f"meta {key!r} = {value} outside [{low:g}, {high:g}]")
    return float(value)


def _choice(meta: dict[str, Any], key: str, choices: tuple[str, ...]) -> str:
    value = meta.get(key)
    if value not in choices:
        raise PolicyFileError(f"meta {key!r} must be one of {list(choices)}, got {value!r}")
    return str(value)


def _check_meta(meta: dict[str, Any]) -> None:
    _choice(meta, "kind", KINDS)
    action = _choice(meta, "action", ACTIONS)
    _choice(meta, "activation", ACTIVATIONS)
    _choice(meta, "squash", SQUASHES)
    _number(meta, "decision_period_s", 1e-3, 60.0)
    _number(meta, "obs_clip", 1e-3, 1e6)
    _number(meta, "obs_epsilon", 0.0, 1.0)
    if action == "residual":
        _number(meta, "base_L", 0.25, 10.0)
        _number(meta, "ratio", 1.0, 100.0)
    else:
        low = _number(meta, "low_L", 0.25, 10.0)
        if _number(meta, "high_L", 0.25, 10.0) <= low:
            raise PolicyFileError("meta 'high_L' must exceed 'low_L'")
    expected = list(field_names(LOOKAHEAD_VIEW))
    if meta.get("observation") != expected:
        raise PolicyFileError(
            f"trained on the observation {meta.get('observation')!r}; this firmware builds "
            f"{expected} (firmware_py/learned/observation.py)"
        )


def _array(npz: Any, key: str) -> FloatArray:
    if key not in npz.files:
        raise PolicyFileError(f"no array {key!r}")
    array = np.asarray(npz[key])
    if array.dtype.kind not in "fi":
        raise PolicyFileError(f"array {key!r} is not numeric ({array.dtype})")
    if not np.all(np.isfinite(array)):
        raise PolicyFileError(f"array {key!r} holds NaN or infinite values")
    return array.astype(np.float64)


def load_policy(path: Path) -> MlpPolicy:
    """Read and check a policy file; ``PolicyFileError`` with the reason if it cannot fly."""
    where = str(path)
    try:
        with np.load(Path(path), allow_pickle=False) as npz:
            return _from_npz(npz, where)
    except PolicyFileError as exc:
        raise PolicyFileError(f"{where}: {exc}") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise PolicyFileError(f"{where}: not a readable .npz policy file ({exc})") from None


def _from_npz(npz: Any, where: str) -> MlpPolicy:
    for key in ("format", "version", "meta"):
        if key not in npz.files:
            raise PolicyFileError(f"no {key!r} entry: not a {FILE_FORMAT} file")
    if str(npz["format"]) != FILE_FORMAT:
        raise PolicyFileError(f"format {str(npz['format'])!r}, expected {FILE_FORMAT!r}")
    if int(npz["version"]) != FILE_VERSION:
        raise PolicyFileError(f"version {int(npz['version'])}, this firmware reads {FILE_VERSION}")
    try:
        meta = json.loads(str(npz["meta"]))
    except ValueError as exc:
        raise PolicyFileError(f"meta is not JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise PolicyFileError("meta must be a JSON object")
    _check_meta(meta)
    n_layers = sum(1 for key in npz.files if key.startswith("W"))
    if n_layers == 0:
        raise PolicyFileError("no layers (W0, b0, …)")
    weights, biases = [], []
    width = len(LOOKAHEAD_VIEW)
    for i in range(n_layers):
        w, b = _array(npz, f"W{i}"), _array(npz, f"b{i}")
        if w.ndim != 2 or w.shape[1] != width or b.shape != (w.shape[0],):
            raise PolicyFileError(
                f"layer {i}: W{i} {w.shape} and b{i} {b.shape} do not take {width} inputs"
            )
        weights.append(w)
        biases.append(b)
        width = w.shape[0]
    if width != 1:
        raise PolicyFileError(f"the last layer gives {width} outputs; a look-ahead takes 1")
    mean, var = _array(npz, "obs_mean"), _array(npz, "obs_var")
    if mean.shape != (len(LOOKAHEAD_VIEW),) or var.shape != mean.shape:
        raise PolicyFileError(f"obs_mean {mean.shape} and obs_var {var.shape}: one per entry")
    if np.any(var < 0.0):
        raise PolicyFileError("obs_var holds a negative variance")
    policy = MlpPolicy(tuple(weights), tuple(biases), mean, var, meta, where)
    if policy.n_parameters > MAX_PARAMETERS:
        raise PolicyFileError(f"{policy.n_parameters} parameters (at most {MAX_PARAMETERS})")
    return policy


def save_policy(
    path: Path,
    weights: list[FloatArray],
    biases: list[FloatArray],
    obs_mean: FloatArray,
    obs_var: FloatArray,
    meta: dict[str, Any],
) -> None:
    """Write a policy file (float32 weights, as trained) that ``load_policy`` reads."""
    arrays: dict[str, Any] = {
        "format": np.array(FILE_FORMAT),
        "version": np.array(FILE_VERSION),
        "meta": np.array(json.dumps(meta, sort_keys=True)),
        "obs_mean": np.asarray(obs_mean, dtype=np.float64),
        "obs_var": np.asarray(obs_var, dtype=np.float64),
    }
    for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
        arrays[f"W{i}"] = np.asarray(w, dtype=np.float32)
        arrays[f"b{i}"] = np.asarray(b, dtype=np.float32)
    with Path(path).open("wb") as out:
        np.savez_compressed(out, **arrays)
