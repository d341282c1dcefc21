"""Gymnasium faces of the simulator: ``tcenv/Acceleration-v0`` and ``tcenv/AccelerationContinuous-v0``."""

from tcenv.envs.registration import ENV_IDS, register_envs

__all__ = ["ENV_IDS", "register_envs"]
