"""The PPO shift policy: a trained model driving the simulator.

Loads a trained model (with its VecNormalize statistics and metadata) and drives the simulator with it
through the same observation and action decoding as the environment.

Needs the training extra (``pip install -e '.[train]'``: stable-baselines3 and torch).
"""

from __future__ import annotations

import hashlib
import inspect
import json
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Policy
from tcenv import __version__
from tcenv.config.driveline import DrivelineConfig
from tcenv.envs.actions import command_delays, decode_actions, decode_for_readout, relative_to_absolute
from tcenv.envs.config import EnvConfig
from tcenv.envs.masks import action_masks
from tcenv.envs.observation import ObservationBuilder, config_observation_entries
from tcenv.sim.params import Protections
from tcenv.sim.simulator import Readout, Simulator

MODELS_DIR = Path(__file__).resolve().parent / "models"
SHIPPED = MODELS_DIR / "ppo_acceleration"  # the v0 model (tcenv/Acceleration-v0, no protections)
SHIPPED_V1 = MODELS_DIR / "ppo_acceleration_v1"  # the v1 model (tcenv/Acceleration-v1, the TCU protections)
SHIPPED_GENERAL = MODELS_DIR / "ppo_general_v6"  # the general model (tcenv/Acceleration-v6, many vehicles)
ENV_ID = "tcenv/Acceleration-v0"


#: a decision is due when the readout's time is this close to it (s): 0.1 s periods sum with rounding errors
DECISION_TOLERANCE_S = 1e-6
CLIP_OBS = 10.0  # VecNormalize's default clip of normalised observations
NORM_EPS = 1e-8  # VecNormalize's default epsilon


def normalise_observation(obs: np.ndarray, obs_rms: Any, clip_obs: float = CLIP_OBS,
                          epsilon: float = NORM_EPS) -> np.ndarray:
    """What ``VecNormalize`` does to an observation: ``clip((obs - mean) / sqrt(var + eps), -clip, clip)``."""
    return np.clip((obs - obs_rms.mean) / np.sqrt(obs_rms.var + epsilon), -clip_obs, clip_obs)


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
    size = len(config_observation_entries(trained))
    if meta.get("observation_size") != size:
        raise ModelMismatchError(f"the model expects {meta.get('observation_size')} observations, its env config "
                                 f"gives {size}")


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
        self.path: Path | None = Path(path) if path is not None else SHIPPED
        self.model, self.obs_rms, self.meta = load_ppo(path)
        self.env_config = EnvConfig.from_mapping(self.meta["env_config"])
        self._sim: Simulator | None = None
        self._observer: ObservationBuilder | None = None
        self._next_decision_s: np.ndarray = np.zeros(0)
        self._held: np.ndarray | None = None  # the commands of the latest decision, per vehicle
        self._lockup_from_s: np.ndarray = np.zeros(0)  # per vehicle, when its held lock-up command takes effect
        self._lockup_before: np.ndarray = np.zeros(0)  # and the lock-up command until then

    @classmethod
    def from_model(cls, model: Any, obs_rms: Any, env_config: EnvConfig, meta: dict[str, Any] | None = None,
                   path: Path | None = None) -> PPOPolicy:
        """A policy of a model in memory (during training), with the env config it trains on."""
        pol = cls.__new__(cls)
        pol.path = path  # None: a model in memory, with no files to fingerprint
        pol.model, pol.obs_rms, pol.env_config, pol._sim, pol._observer = model, obs_rms, env_config, None, None
        pol._next_decision_s, pol._held = np.zeros(0), None
        pol._lockup_from_s, pol._lockup_before = np.zeros(0), np.zeros(0)
        pol.meta = dict(meta or {})
        return pol

    def incompatibility(self, config: DrivelineConfig, protections: Protections) -> str | None:
        # any vehicle: its observation is normalised by the vehicle's own rated speed and mass, and a model
        # of one preset driving another is that model's zero-shot result (docs/results.md, 0.16.0)
        if self.env_config.protections and not protections:
            # it never learnt to keep the engine above its minimum speed: the TCU did that for it
            return "the model was trained with the TCU protections, the run has none (tcenv bench --protections)"
        return None

    def fingerprint(self) -> str:
        """The SHA-256 of the model's weights and observation statistics (first 16 hex digits)."""
        if self.path is None:
            return ""
        h = hashlib.sha256()
        for name in ("model.zip", "vecnormalize.pkl", "metadata.json"):
            f = self.path / name
            if f.is_file():
                h.update(f.read_bytes())
        return h.hexdigest()[:16]

    @property
    def _masked(self) -> bool:
        """Whether the model takes action masks (sb3-contrib's MaskablePPO; a discrete action only)."""
        return (not self.meta.get("continuous", False)
                and "action_masks" in inspect.signature(self.model.predict).parameters)

    def reset(self, sim: Simulator) -> None:
        reason = self.incompatibility(sim.config, sim.protections)
        if reason is not None:
            raise ModelMismatchError(reason)
        self._sim = sim
        # the env's observation of these vehicles, from their conditions (set by sim.reset before this)
        self._observer = ObservationBuilder.for_config(sim.driveline, self.env_config, sim.n)
        self._observer.reset_rows(sim, np.arange(sim.n))
        # a model decides once per its env's control period and its command holds in between, as in the env,
        # whatever the period the simulator is driven at (the benchmark's 0.1 s; v3 trains at 0.5 s)
        self._next_decision_s = np.zeros(sim.n)
        self._held = None
        # with engage or upshift offsets (EnvConfig.lockup_engage_offsets_s, upshift_offsets_s) a decision's
        # lock-up or gear command takes effect from its offset; until then the previous command stays, as in
        # the env: columns gear, lock-up
        self._from_s = np.zeros((sim.n, 2))
        self._before = np.zeros((sim.n, 2))

    def observe(self, sim: Simulator) -> np.ndarray:
        if self._observer is None:
            raise RuntimeError("PPOPolicy.observe before reset(sim)")
        obs = self._observer.build(sim)
        if self.obs_rms is not None:
            obs = normalise_observation(obs, self.obs_rms, float(self.meta.get("clip_obs", CLIP_OBS)))
        return obs.astype(np.float32)

    def act(self, readout: Readout) -> np.ndarray:
        if self._sim is None:
            raise RuntimeError("PPOPolicy.act before reset(sim)")
        due = readout.time >= self._next_decision_s - DECISION_TOLERANCE_S
        if self._held is not None and not np.any(due):
            return self._held_now(readout.time)
        u, delays = self._decide(readout)
        if self._held is None:
            self._held = u
        self._held[due] = u[due]
        self._next_decision_s[due] = readout.time[due] + self.env_config.control_period_s
        if delays is not None:
            period = self.env_config.command_period_s or self.env_config.control_period_s
            # the gear the simulator heads for is what a hold sends
            self._before[due] = np.column_stack([readout.pending_gear, readout.lockup_command])[due]
            self._from_s[due] = readout.time[due, None] + delays[due] * period
        return self._held_now(readout.time)

    def _held_now(self, time_s: np.ndarray) -> np.ndarray:
        """The held commands at ``time_s``, each gear and lock-up command only from its offset on."""
        assert self._held is not None
        u = self._held.copy()
        waiting = time_s[:, None] < self._from_s - DECISION_TOLERANCE_S
        if np.any(waiting):
            u[:, :2] = np.where(waiting, self._before, u[:, :2])
        return u

    def _decide(self, readout: Readout) -> tuple[np.ndarray, np.ndarray | None]:
        """The model's commands ``[gear, lock-up, throttle]`` for every vehicle from the state now.

        And the command periods before each gear and lock-up command takes effect (``command_delays``; None:
        none).
        """
        assert self._sim is not None
        kwargs: dict[str, Any] = {}
        if self._masked:
            # a MaskablePPO model chose among the env's valid actions in training: unmasked, its argmax can
            # fall on a masked action (its logit was never trained), which the simulator refuses, a hold
            kwargs["action_masks"] = action_masks(self._sim, self.env_config.throttle_levels,
                                                  self.env_config.gear_action, self.env_config.lockup_action,
                                                  self.env_config.action_shape,
                                                  len(self.env_config.lockup_engage_offsets_s),
                                                  len(self.env_config.upshift_offsets_s))
        action, _ = self.model.predict(self.observe(self._sim), deterministic=True, **kwargs)
        # one joint index per vehicle, or its three components
        a = np.asarray(action).reshape(-1) if self.env_config.action_shape == "joint" else \
            np.asarray(action).reshape(-1, 3)
        if self.meta.get("relative_gear", False) and self.env_config.gear_action == "absolute":
            # a 0.3 model: the SB3 adapter turned its relative gears into absolute ones from the target gear
            return decode_actions(relative_to_absolute(a, readout.target_gear), False,
                                  self.env_config.throttle_levels), None
        # a v1 model's relative gear steps from the gear the simulator heads for, as in the env; a model of a
        # Continuous id (SAC, say; ``meta["continuous"]``) acts in its Box
        continuous = bool(self.meta.get("continuous", False))
        return (decode_for_readout(a, continuous, self.env_config, readout),
                None if continuous else command_delays(a, self.env_config))


def load_ppo_policy(path: str | Path | None = None) -> PPOPolicy:
    """The shipped v0 (or a given) PPO model as a policy for ``tcenv bench --policies ppo``."""
    return PPOPolicy(path)


def load_ppo_v1_policy() -> PPOPolicy:
    """The shipped v1 PPO model as a policy for ``tcenv bench --protections --policies ppo-v1``."""
    return PPOPolicy(SHIPPED_V1)


def load_ppo_general_policy() -> PPOPolicy:
    """The shipped general PPO model (v6, trained on the vehicle set ``train``): ``--policies ppo-general``."""
    return PPOPolicy(SHIPPED_GENERAL)


__all__ = ["ENV_ID", "SHIPPED", "SHIPPED_GENERAL", "SHIPPED_V1", "ModelMismatchError", "PPOPolicy", "__version__",
           "check_metadata", "load_ppo", "load_ppo_general_policy", "load_ppo_policy", "load_ppo_v1_policy"]
