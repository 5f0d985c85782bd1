"""Gymnasium environments around the SITL: learning on the controller that flies the robot.

``robodolphin/PathFollow-v0`` (the agent sets the look-ahead Δ/L) and ``robodolphin/Gait-v0``
(it sets the CPG's targets), both flying missions on the in-process runner — the firmware's
tick and the plant of every other run (``robodolphin_gym.envs``, docs/gym.md)::

    import gymnasium, robodolphin_gym
    env = gymnasium.make("robodolphin/PathFollow-v0", plant_model="paper")

Importing this package registers both; so does Gymnasium's ``gymnasium.envs`` plugin
entry point where Gymnasium still loads it, and the id prefix
``"robodolphin_gym:robodolphin/PathFollow-v0"`` without an import.
"""

from __future__ import annotations

import gymnasium as gym

NAMESPACE = "robodolphin"
ENV_IDS = (f"{NAMESPACE}/PathFollow-v0", f"{NAMESPACE}/Gait-v0")
_ENTRY_POINTS = {
    ENV_IDS[0]: "robodolphin_gym.envs:PathFollowEnv",
    ENV_IDS[1]: "robodolphin_gym.envs:GaitEnv",
}


def register_envs() -> None:
    """Register both environments with Gymnasium (again is a no-op)."""
    for env_id, entry_point in _ENTRY_POINTS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, disable_env_checker=False)


register_envs()
