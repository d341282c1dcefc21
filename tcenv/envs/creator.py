"""An env creator for libraries that make envs from a function and a config mapping (RLlib, say).

``ray.tune.registry.register_env("tcenv", tcenv.envs.creator.make_env)``: RLlib sends the function to
its remote env runners by reference, so they import it (and with it tcenv's registrations) themselves;
Gymnasium's registry of the driver alone does not reach them.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym

from tcenv.envs.registration import NEWEST_ENV_ID, register_envs


def make_env(env_config: Mapping[str, Any] | None = None) -> gym.Env[Any, Any]:
    """``gym.make(env_config["id"], **the other keys)``; the id defaults to the newest discrete one.

    Example: ``{"id": "tcenv/AccelerationContinuous-v1", "config": {"suite": "default"}}``.
    """
    kwargs = dict(env_config or {})
    env_id = str(kwargs.pop("id", NEWEST_ENV_ID))
    register_envs()  # idempotent; a fresh worker has imported tcenv.envs only
    return gym.make(env_id, **kwargs)
