"""A trained stable-baselines3 policy as the firmware's plain MLP weight file.

``export(model, normalizer, env_config, path)`` writes what ``firmware_py.learned.mlp``
reads: the deterministic actor's layers (PPO: ``mlp_extractor.policy_net`` + ``action_net``,
tanh; SAC: ``actor.latent_pi`` + ``actor.mu``, ReLU, squashed by tanh), VecNormalize's
observation mean and variance, and how an action becomes a look-ahead (the environment's
residual ratio and base Δ, or its absolute range). Only what the firmware's learned mode can
fly is exported: PathFollow-v1 on the fixed law (``LOS_DELTA_MODE`` 0), whose ``LOS_DELTA_L``
becomes the file's base.

``predict_reference(model, normalizer, observations)``: SB3's own deterministic actions on
raw observations, for the fixture and the live test that hold the two equal to 1e-6.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from firmware_py.config import new_param_store
from firmware_py.learned.mlp import save_policy
from firmware_py.learned.observation import LOOKAHEAD_VIEW, field_names


def actor_layers(model: Any) -> tuple[list[Any], list[Any], str, str]:
    """(weights, biases, activation, squash) of the deterministic actor of a PPO or SAC."""
    import torch

    name = type(model).__name__
    if name == "PPO":
        modules = [*model.policy.mlp_extractor.policy_net, model.policy.action_net]
        squash = "clip"
    elif name == "SAC":
        modules = [*model.actor.latent_pi, model.actor.mu]
        squash = "tanh"
    else:
        raise ValueError(f"export knows PPO and SAC, not {name}")
    linear = [m for m in modules if isinstance(m, torch.nn.Linear)]
    activations = {type(m).__name__ for m in modules if not isinstance(m, torch.nn.Linear)}
    if activations - {"Tanh", "ReLU"} or len(activations) > 1:
        raise ValueError(f"the actor's activations {sorted(activations)} are not tanh or ReLU")
    activation = "relu" if activations == {"ReLU"} else "tanh"
    weights = [m.weight.detach().cpu().numpy().astype(np.float64) for m in linear]
    biases = [m.bias.detach().cpu().numpy().astype(np.float64) for m in linear]
    return weights, biases, activation, squash


def lookahead_meta(env_config: dict[str, Any]) -> dict[str, Any]:
    """How the firmware reads the action, from PathFollow-v1's options (``env_config``)."""
    params = dict(env_config.get("params", ()))
    defaults = new_param_store().values()
    if int(params.get("LOS_DELTA_MODE", 0)) != 0:
        raise ValueError("the firmware flies a residual on the fixed look-ahead only")
    base_L = float(params.get("LOS_DELTA_L", defaults["LOS_DELTA_L"]))
    if env_config.get("residual", True):
        return {"action": "residual", "base_L": base_L,
                "ratio": float(env_config.get("residual_ratio", 3.0))}  # fmt: skip
    low, high = env_config.get("lookahead_range_L", (0.5, 4.0))
    return {"action": "absolute", "base_L": base_L, "low_L": float(low), "high_L": float(high)}


def export(
    model: Any, normalizer: Any, env_config: dict[str, Any], path: Path, training: dict[str, Any]
) -> Path:
    """Write ``model``'s actor with ``normalizer``'s (VecNormalize) statistics to ``path``."""
    weights, biases, activation, squash = actor_layers(model)
    n = len(LOOKAHEAD_VIEW)
    if normalizer is not None and normalizer.norm_obs:
        mean, var = normalizer.obs_rms.mean, normalizer.obs_rms.var
        clip, eps = float(normalizer.clip_obs), float(normalizer.epsilon)
    else:  # x = (obs − 0)/√(1 + 0): the observation as it is
        mean, var, clip, eps = np.zeros(n), np.ones(n), 1e6, 0.0
    meta = {
        "kind": "lookahead",
        **lookahead_meta(env_config),
        "decision_period_s": float(env_config.get("decision_period_s") or 0.5),
        "observation": list(field_names(LOOKAHEAD_VIEW)),
        "activation": activation,
        "squash": squash,
        "obs_clip": clip,
        "obs_epsilon": eps,
        "training": training,
    }
    save_policy(path, weights, biases, np.asarray(mean), np.asarray(var), meta)
    return path


def predict_reference(
    model: Any, normalizer: Any, observations: npt.NDArray[np.float32]
) -> npt.NDArray[np.float32]:
    """stable-baselines3's deterministic ``predict`` on raw observations (normalised as in
    training), one action per row."""
    obs = normalizer.normalize_obs(observations) if normalizer is not None else observations
    actions, _ = model.predict(obs, deterministic=True)
    return np.asarray(actions, dtype=np.float32)
