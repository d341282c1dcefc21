"""Registers the environments with Gymnasium (called when ``tcenv`` is imported; imports nothing heavy)."""

from __future__ import annotations

import gymnasium as gym

VERSIONS = (0, 1, 2, 3, 4, 5, 6)
#: the versions whose change is the discrete action's shape (v6's joint action): no ``Continuous`` twin, whose Box
#: would be v5's unchanged
DISCRETE_ONLY_VERSIONS = (6,)
ENV_IDS = tuple(f"tcenv/{name}-v{v}" for v in VERSIONS for name in ("Acceleration", "AccelerationContinuous")
                if not (name == "AccelerationContinuous" and v in DISCRETE_ONLY_VERSIONS))
NEWEST_ENV_ID = f"tcenv/Acceleration-v{VERSIONS[-1]}"
MAX_EPISODE_STEPS = 600  # v0-v2's default time budget (60 s) in control periods (0.1 s)
#: each version's ``max_episode_steps``: its default time budget in its default control periods
MAX_EPISODE_STEPS_BY_VERSION = {0: MAX_EPISODE_STEPS, 1: MAX_EPISODE_STEPS, 2: MAX_EPISODE_STEPS, 3: 120, 4: 120,
                                5: 120, 6: 120}
#: the versions whose default config drives many vehicles: Gymnasium's sync vector env is their vector env
#: (the native one batches one vehicle), so they register no vector entry point
FLEET_VERSIONS = (4, 5, 6)


def register_envs() -> None:
    """Register every id of ``ENV_IDS`` (idempotent); a version's defaults come from ``tcenv.envs.config``."""
    for version in VERSIONS:
        for name, entry, vector_entry in (
            ("Acceleration", "tcenv.envs.acceleration:AccelerationEnv", "tcenv.envs.vector:AccelerationVectorEnv"),
            ("AccelerationContinuous", "tcenv.envs.acceleration:AccelerationContinuousEnv",
             "tcenv.envs.vector:AccelerationContinuousVectorEnv"),
        ):
            env_id = f"tcenv/{name}-v{version}"
            if env_id in gym.registry or env_id not in ENV_IDS:
                continue
            gym.register(id=env_id, entry_point=entry,
                         vector_entry_point=None if version in FLEET_VERSIONS else vector_entry,
                         max_episode_steps=MAX_EPISODE_STEPS_BY_VERSION[version], kwargs={"version": version})


def env_version(env_id: str) -> int:
    """The env version (0, 1, ...) of a registered tcenv id, as its registration records it."""
    register_envs()
    spec = gym.spec(env_id)
    if not env_id.startswith("tcenv/") or "version" not in spec.kwargs:
        raise ValueError(f"{env_id!r} is not a tcenv id: allowed {list(ENV_IDS)}")
    return int(spec.kwargs["version"])
