"""The PPO shift policy: load a trained model (with its VecNormalize statistics and metadata) and
drive the simulator with it through the same observation and action decoding as the environment.

Needs the training extra (``pip install -e '.[train]'``: stable-baselines3 and torch).
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Policy
from tcenv import __version__
from tcenv.envs.config import EnvConfig
from tcenv.envs.core import OBSERVATION, build_observation, decode_actions
from tcenv.sim.simulator import Readout, Simulator

MODELS_DIR = Path(__file__).resolve().parent / "models"
SHIPPED = MODELS_DIR / "ppo_acceleration"
ENV_ID = "tcenv/Acceleration-v0"


class ModelMismatchError(ValueError):
    """A saved model does not fit the environment it is asked to drive."""


def check_metadata(meta: dict[str, Any], env_id: str = ENV_ID, config: EnvConfig | None = None) -> None:
    """Refuse a model trained for another env id, observation/action layout or vehicle."""
    if meta.get("env_id") != env_id:
        raise ModelMismatchError(f"the model was trained on {meta.get('env_id')!r}, not {env_id!r}")
    trained = EnvConfig.from_mapping(meta["env_config"])
    if config is not None:
        for key in ("preset", "control_period_s", "throttle_levels", "time_budget_s"):
            if getattr(trained, key) != getattr(config, key):
                raise ModelMismatchError(f"the model was trained with {key} = {getattr(trained, key)!r}, the env has "
                                         f"{getattr(config, key)!r}")
    if meta.get("observation_size") != len(OBSERVATION):
        raise ModelMismatchError(f"the model expects {meta.get('observation_size')} observations, the env gives "
                                 f"{len(OBSERVATION)}")


def load_ppo(path: str | Path | None = None, config: EnvConfig | None = None) -> tuple[Any, Any, dict[str, Any]]:
    """``(model, obs_rms, metadata)`` of a saved run directory (default: the shipped model).

    ``obs_rms`` is the VecNormalize running mean/variance of the observations (or None).
    Raises ``ModelMismatchError`` when the metadata do not fit ``config``.
    """
    from stable_baselines3 import PPO

    d = Path(path) if path is not None else SHIPPED
    meta_path = d / "metadata.json"
    if not meta_path.is_file():
        raise FileNotFoundError(f"no trained model in {d} (metadata.json missing); train one with `tcenv train`")
    meta = json.loads(meta_path.read_text())
    check_metadata(meta, meta.get("env_id", ENV_ID), config)
    model = PPO.load(d / "model.zip", device="cpu")
    obs_rms = None
    vn = d / "vecnormalize.pkl"
    if vn.is_file():
        with vn.open("rb") as fh:
            obs_rms = pickle.load(fh).obs_rms
    return model, obs_rms, meta


class PPOPolicy(Policy):
    """A trained PPO model as a ``Policy`` (deterministic actions)."""

    name = "ppo"

    def __init__(self, path: str | Path | None = None) -> None:
        self.model, self.obs_rms, self.meta = load_ppo(path)
        self.env_config = EnvConfig.from_mapping(self.meta["env_config"])
        self._sim: Simulator | None = None

    def reset(self, sim: Simulator) -> None:
        if sim.config.name != self.env_config.preset:
            raise ModelMismatchError(f"the model was trained on preset {self.env_config.preset!r}, the run uses "
                                     f"{sim.config.name!r}")
        self._sim = sim

    def observe(self, sim: Simulator) -> np.ndarray:
        d = sim.driveline
        obs = build_observation(sim, d.engine.omega_rated, self.env_config.time_budget_s, d.body.mass)
        if self.obs_rms is not None:
            eps = 1e-8
            clip = float(self.meta.get("clip_obs", 10.0))
            obs = np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + eps), -clip, clip)
        return obs.astype(np.float32)

    def act(self, readout: Readout) -> np.ndarray:
        if self._sim is None:
            raise RuntimeError("PPOPolicy.act before reset(sim)")
        action, _ = self.model.predict(self.observe(self._sim), deterministic=True)
        a = np.asarray(action).reshape(-1, 3)
        if self.meta.get("relative_gear", False):
            from agents.sb3_vec_env import relative_to_absolute

            a = relative_to_absolute(a, readout.target_gear)
        return decode_actions(a, False, self.env_config.throttle_levels)


def load_ppo_policy(path: str | Path | None = None) -> PPOPolicy:
    """The shipped (or a given) PPO model as a policy for ``tcenv bench --policies ppo``."""
    return PPOPolicy(path)


__all__ = ["ENV_ID", "SHIPPED", "ModelMismatchError", "PPOPolicy", "__version__", "check_metadata", "load_ppo",
           "load_ppo_policy"]
