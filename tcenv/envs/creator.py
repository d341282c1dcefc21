"""Env creators for libraries: from a function and a config mapping (RLlib, say), and a vector env of any id.

``ray.tune.registry.register_env("tcenv", tcenv.envs.creator.make_env)``: RLlib sends the function to
its remote env runners by reference, so they import it (and with it tcenv's registrations) themselves;
Gymnasium's registry of the driver alone does not reach them. ``make_vector_env`` gives the libraries that
take a Gymnasium vector env (TorchRL's ``GymWrapper``, rl_games through an adapter) the fastest one of an id.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
from gymnasium.vector import AutoresetMode

from tcenv.envs.registration import NEWEST_ENV_ID, register_envs


def make_env(env_config: Mapping[str, Any] | None = None) -> gym.Env[Any, Any]:
    """``gym.make(env_config["id"], **the other keys)``; the id defaults to the newest discrete one.

    Example: ``{"id": "tcenv/AccelerationContinuous-v1", "config": {"suite": "default"}}``.
    """
    kwargs = dict(env_config or {})
    env_id = str(kwargs.pop("id", NEWEST_ENV_ID))
    register_envs()  # idempotent; a fresh worker has imported tcenv.envs only
    return gym.make(env_id, **kwargs)


def make_vector_env(env_id: str = NEWEST_ENV_ID, num_envs: int = 1, config: Mapping[str, Any] | None = None,
                    autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP
                    ) -> gym.vector.VectorEnv[Any, Any, Any]:
    """``num_envs`` envs of ``env_id`` with ``config``: the native vector env where the id has one, else sync.

    The native one (``gym.make_vec(..., vectorization_mode="vector_entry_point")``) batches one simulator;
    the ids of many vehicles (v4-v6: no vector entry point, ``FLEET_VERSIONS``) get Gymnasium's
    ``SyncVectorEnv``, each sub-env drawing its own vehicles. Either way sub-env ``i`` of a vector env seeded
    ``s`` is a single env seeded ``s + i``; ``autoreset_mode`` is Gymnasium's (``SAME_STEP`` for TorchRL and
    rl_games).
    """
    register_envs()
    mode = AutoresetMode(autoreset_mode)
    if gym.spec(env_id).vector_entry_point is not None:
        return gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                            config=dict(config or {}), autoreset_mode=mode)
    return gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode},
                        config=dict(config or {}))
