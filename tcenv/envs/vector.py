"""Native vector environments: N vehicles stepped by one call of the batched simulator."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from tcenv.config.fields import ConfigError
from tcenv.envs.config import EnvConfig, env_config
from tcenv.envs.core import AccelerationCore, RewardTerms
from tcenv.envs.observation import config_observation_space


class AccelerationVectorEnv(VectorEnv):
    """``num_envs`` copies of ``tcenv/Acceleration-v0`` in one batched simulator.

    Same spaces, rewards and episode ends as the single environment (see its docstring).
    Autoreset: ``AutoresetMode.NEXT_STEP`` by default, like Gymnasium's ``CartPoleVectorEnv``: the step
    after an episode ended resets that sub-environment (its action is ignored, reward 0). With
    ``autoreset_mode=AutoresetMode.SAME_STEP`` a finished sub-environment is reset in the same step and
    ``infos["final_obs"]`` / ``infos["final_info"]`` hold its last observation and info.
    Each sub-environment ``i`` draws its scenarios from its own generator seeded ``seed + i``, so the
    vector env equals ``num_envs`` single envs seeded ``seed, seed + 1, ...``.

    Arguments: ``num_envs``, ``config`` (``EnvConfig`` or mapping, on top of the version's defaults),
    ``max_episode_steps`` (a shorter budget than the config's, in control periods; a longer one is the
    config's, as for a single env under ``TimeLimit``), ``render_mode`` (``"rgb_array"``: the
    frame of sub-env 0), ``autoreset_mode``, ``version`` (set by the registered id).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.NEXT_STEP}
    continuous = False

    def __init__(self, num_envs: int = 1, config: EnvConfig | Mapping[str, Any] | None = None,
                 max_episode_steps: int | None = None, render_mode: str | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP, preset: str | None = None,
                 version: int = 0) -> None:
        cfg = env_config(config, version)
        if preset is not None:
            cfg = cfg.replace(preset=preset)
        if max_episode_steps is not None and max_episode_steps < cfg.max_episode_steps:
            # as gym.make's single env, whose TimeLimit and own budget truncate at whichever comes first:
            # gym.make_vec always passes the registered max_episode_steps, which must not undo a config's
            # shorter time_budget_s (up to 0.18.0 it replaced it, so make_vec ran 60 s episodes of a 4 s budget)
            cfg = cfg.replace(time_budget_s=max_episode_steps * cfg.control_period_s)
        if cfg.vehicles is not None:
            # one batched simulator holds one vehicle: rows of other vehicles would need their own parameters
            raise ConfigError(f"env.vehicles = {cfg.vehicles!r}: the native vector env drives one vehicle; make the "
                              "vector env with gym.make_vec(..., vectorization_mode='sync') or SB3's make_vec_env "
                              "(each sub-env draws its own vehicles)")
        mode = AutoresetMode(autoreset_mode)
        if mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode = DISABLED is not supported: allowed NEXT_STEP or SAME_STEP")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}: allowed None or 'rgb_array'")
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.config = cfg
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.autoreset_mode = mode
        self.version = version
        self.core = AccelerationCore(cfg, self.num_envs, self.continuous, version)
        self.single_action_space = self.core.action_space()
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.single_observation_space = config_observation_space(cfg)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs: list[np.random.Generator] = [np.random.default_rng() for _ in range(self.num_envs)]
        self.scenarios = [cfg.scenario] * self.num_envs
        self.prev_done = np.zeros(self.num_envs, dtype=bool)

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed if isinstance(seed, int) or seed is None else None)
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed)
            self._rngs = [np.random.default_rng(s) for s in seeds]
        idx = np.arange(self.num_envs)
        if options and "reset_mask" in options:
            idx = np.nonzero(np.asarray(options["reset_mask"], dtype=bool))[0]
            options = {k: v for k, v in options.items() if k != "reset_mask"}
        self._reset_idx(idx, options)
        self.prev_done[idx] = False
        zero = np.zeros(self.num_envs)
        return self.core.observation(), self._infos(RewardTerms(zero, zero.copy(), zero.copy()))

    def _reset_idx(self, idx: np.ndarray, options: Mapping[str, Any] | None = None) -> None:
        if idx.size == 0:
            return
        scen = [self.core.pick_scenario(self._rngs[i], options) for i in idx]
        for i, s in zip(idx, scen, strict=True):
            self.scenarios[i] = s
        self.core.reset_rows(idx, scen)

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        a = np.asarray(actions)
        if self.config.action_shape == "joint":  # one index per env
            if a.shape == (self.num_envs, 1):
                a = a.reshape(self.num_envs)
            if a.shape != (self.num_envs,):
                raise ValueError(f"actions of shape {a.shape}: allowed ({self.num_envs},), one joint action per env")
        else:
            if a.shape == (self.num_envs * 3,):
                a = a.reshape(self.num_envs, 3)
            if a.shape != (self.num_envs, 3):
                raise ValueError(f"actions of shape {a.shape}: allowed ({self.num_envs}, 3), one action per env")
        commands = self.core.decode(a)
        delays = self.core.command_delays(a)
        sim = self.core.sim
        just_reset = np.nonzero(self.prev_done)[0] if self.autoreset_mode == AutoresetMode.NEXT_STEP else \
            np.zeros(0, dtype=int)
        if just_reset.size:
            self._reset_idx(just_reset)
            commands[just_reset] = self.core.commands[just_reset]
            if delays is not None:
                delays[just_reset] = 0
            keep_s, keep_i = sim.S[just_reset].copy(), sim.I[just_reset].copy()
            keep_steps, keep_phi = self.core.steps[just_reset].copy(), self.core.prev_phi[just_reset].copy()
        reward, terminated, terms = self.core.advance(commands, delays)
        if just_reset.size:
            # the sub-environments reset at this step return their start, not a stepped state
            sim.S[just_reset], sim.I[just_reset] = keep_s, keep_i
            self.core.steps[just_reset], self.core.prev_phi[just_reset] = keep_steps, keep_phi
            reward[just_reset] = 0.0
            terminated[just_reset] = False
            for term in terms:
                term[just_reset] = 0.0
        truncated = self.core.truncated() & ~terminated
        if just_reset.size:
            truncated[just_reset] = False
        done = terminated | truncated
        obs = self.core.observation()
        infos = self._infos(terms)
        if self.autoreset_mode == AutoresetMode.SAME_STEP and np.any(done):
            idx = np.nonzero(done)[0]
            # one object per sub-env, as Gymnasium's SyncVectorEnv gives: np.array of a list of rows would make a
            # 2-D array of numbers where every row is done at once (episodes truncated together, say)
            infos["final_obs"] = np.full(self.num_envs, None, dtype=object)
            for i in idx:
                infos["final_obs"][i] = obs[i]
            infos["final_info"] = {k: v.copy() for k, v in infos.items() if not k.startswith("_") and k != "final_obs"}
            infos["_final_obs"] = done.copy()
            infos["_final_info"] = done.copy()
            self._reset_idx(idx)
            obs = self.core.observation()
            # the rows just reset carry their reset info, as Gymnasium's SyncVectorEnv does
            zero = np.zeros(self.num_envs)
            fresh = self._infos(RewardTerms(zero, zero.copy(), zero.copy()))
            for key, value in fresh.items():
                if not key.startswith("_"):
                    infos[key][idx] = value[idx]
        self.prev_done = done
        return obs, reward.astype(np.float64), terminated, truncated, infos

    def _infos(self, terms: RewardTerms) -> dict[str, Any]:
        infos: dict[str, Any] = self.core.info_arrays()
        if not self.core.info.empty:
            infos.update({k: v.copy() for k, v in terms.info().items()})
        if self.core.info.full:  # strings: not in the thin info (see the single env)
            infos["scenario"] = np.array([s.name for s in self.scenarios], dtype=object)
        for k in list(infos):
            infos[f"_{k}"] = np.ones(self.num_envs, dtype=bool)
        return infos

    def action_masks(self) -> np.ndarray:
        """(num_envs, G + C + K) valid actions (over-speeding downshifts invalid); (num_envs, G * C * K) joint."""
        return self.core.action_masks()

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        if self.render_mode != "rgb_array":
            return None
        from tcenv.envs.dashboard import render_dashboard

        info = {k: v[0] for k, v in self.core.readouts.arrays(self.core.commands).items()}
        return render_dashboard(info, self.scenarios[0], self.core.sim.driveline.engine.omega_rated)


class AccelerationContinuousVectorEnv(AccelerationVectorEnv):  # noqa: D101 (docstring assigned below)
    __doc__ = AccelerationVectorEnv.__doc__
    continuous = True
