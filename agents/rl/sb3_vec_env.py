"""Stable-Baselines3 face of the native vector environment (one batched simulator for all envs)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvObs, VecEnvStepReturn

from tcenv.envs.config import EnvConfig, env_config
from tcenv.envs.vector import AccelerationContinuousVectorEnv, AccelerationVectorEnv


class NativeVecEnv(VecEnv):
    """SB3 ``VecEnv`` over ``AccelerationVectorEnv`` in same-step autoreset mode.

    SB3's contract: a finished sub-env is reset inside ``step_wait`` and its last observation is in
    ``infos[i]["terminal_observation"]``; ``infos[i]["TimeLimit.truncated"]`` marks a truncation.

    ``relative_gear=True`` gives the agent ``MultiDiscrete([3, 2, K])``: down / hold / up relative to
    the current target gear instead of an absolute gear (an action design that makes "keep the gear"
    the easy default): the env's own ``gear_action = "relative"``. ``version`` picks the env version's
    defaults under ``config`` (0 or 1).
    """

    def __init__(self, num_envs: int, config: EnvConfig | Mapping[str, Any] | None = None,
                 continuous: bool = False, relative_gear: bool = False, version: int = 0) -> None:
        cls = AccelerationContinuousVectorEnv if continuous else AccelerationVectorEnv
        cfg = env_config(config, version)
        if relative_gear:
            if continuous:
                raise ValueError("relative_gear needs the discrete action space")
            cfg = cfg.replace(gear_action="relative")
        self.venv = cls(num_envs=num_envs, config=cfg, autoreset_mode=AutoresetMode.SAME_STEP, version=version)
        self.relative_gear = cfg.gear_action == "relative"
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self._actions: np.ndarray | None = None
        self.render_mode = None

    def reset(self) -> VecEnvObs:
        seed = self._seeds[0] if self._seeds and self._seeds[0] is not None else None
        obs, _ = self.venv.reset(seed=seed)
        self._reset_seeds()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        assert self._actions is not None
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        done = term | trunc
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if np.any(done):
            final, final_info = info["final_obs"], info["final_info"]
            for i in np.nonzero(done)[0]:
                infos[i] = {"terminal_observation": final[i], "TimeLimit.truncated": bool(trunc[i] and not term[i])}
                if "is_success" in final_info:  # not with EnvConfig.info = "none"
                    infos[i].update(is_success=bool(final_info["is_success"][i]),
                                    episode_time_s=float(final_info["time_s"][i]))
        return obs, rew.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def action_masks(self) -> np.ndarray:
        return self.venv.action_masks()

    # --- the attribute protocol of VecEnv -------------------------------------------------------

    def _indices(self, indices: int | Iterable[int] | None) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: int | Iterable[int] | None = None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: int | Iterable[int] | None = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: int | Iterable[int] | None = None,
                   **kwargs: Any) -> list[Any]:
        if method_name == "action_masks":
            masks = self.venv.action_masks()
            return [masks[i] for i in self._indices(indices)]
        result = getattr(self.venv, method_name)(*args, **kwargs)
        return [result for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: int | Iterable[int] | None = None
                       ) -> list[bool]:
        return [False for _ in self._indices(indices)]
