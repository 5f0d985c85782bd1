"""Gymnasium environments around the SITL: learning on the controller that flies the robot.

``robodolphin/PathFollow-v1`` (the agent sets the look-ahead, actions in [−1, 1], a residual
on the firmware's own law; ``robodolphin_gym.residual``), ``robodolphin/Mapping-v0`` (a
learned mapping function: residuals on eq. 14–15's yaw offsets and fluke amplitudes),
``robodolphin/PathFollow-v0`` (the first version: Δ/L in physical units),
``robodolphin/Gait-v0`` (the CPG's targets), all flying missions on the in-process
runner — the firmware's tick and the plant of every other run (docs/gym.md)::

    import gymnasium, robodolphin_gym
    env = gymnasium.make("robodolphin/PathFollow-v1", plant_model="paper")

As Gymnasium 1.x packages do, importing this package registers them; the id prefix
``"robodolphin_gym:robodolphin/PathFollow-v1"`` imports it, so ``gymnasium.make`` works with
that id in a fresh interpreter (and in vector-environment workers) without an import.
"""

from __future__ import annotations

import gymnasium as gym

NAMESPACE = "robodolphin"
PATH_FOLLOW_V1 = f"{NAMESPACE}/PathFollow-v1"
MAPPING_V0 = f"{NAMESPACE}/Mapping-v0"
ENV_IDS = (f"{NAMESPACE}/PathFollow-v0", f"{NAMESPACE}/Gait-v0", PATH_FOLLOW_V1, MAPPING_V0)
_ENTRY_POINTS = {
    ENV_IDS[0]: "robodolphin_gym.envs:PathFollowEnv",
    ENV_IDS[1]: "robodolphin_gym.envs:GaitEnv",
    PATH_FOLLOW_V1: "robodolphin_gym.residual:LookaheadEnv",
    MAPPING_V0: "robodolphin_gym.residual:MappingEnv",
}


def register_envs() -> None:
    """Register the environments with Gymnasium (again is a no-op)."""
    for env_id, entry_point in _ENTRY_POINTS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, disable_env_checker=False)


register_envs()
