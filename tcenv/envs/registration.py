"""Registers the environments with Gymnasium (called when ``tcenv`` is imported; imports nothing heavy)."""

from __future__ import annotations

import gymnasium as gym

ENV_IDS = ("tcenv/Acceleration-v0", "tcenv/AccelerationContinuous-v0")
MAX_EPISODE_STEPS = 600  # the default time budget (60 s) in control periods (0.1 s)


def register_envs() -> None:
    """Register both ids (idempotent)."""
    specs = (
        ("tcenv/Acceleration-v0", "tcenv.envs.acceleration:AccelerationEnv",
         "tcenv.envs.vector:AccelerationVectorEnv"),
        ("tcenv/AccelerationContinuous-v0", "tcenv.envs.acceleration:AccelerationContinuousEnv",
         "tcenv.envs.vector:AccelerationContinuousVectorEnv"),
    )
    for env_id, entry, vector_entry in specs:
        if env_id in gym.registry:
            continue
        gym.register(id=env_id, entry_point=entry, vector_entry_point=vector_entry,
                     max_episode_steps=MAX_EPISODE_STEPS)
