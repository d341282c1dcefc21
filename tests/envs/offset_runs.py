"""The checks both command offsets' tests make of the env's faces (``test_engage_offsets``, ``test_upshift_offsets``).

A fixed run of joint actions must give the same steps in the vector env as in single envs, and the same
episode in the benchmark's runner (``tcenv.sim.run.accelerate``, a policy that drives the simulator outside
an env) as in the env, which is what a trained model is evaluated on.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from agents.rl.ppo import PPOPolicy
from tcenv.config.scenario import Scenario
from tcenv.envs.vector import AccelerationVectorEnv
from tcenv.sim.run import accelerate


class Replay:
    """A model whose ``predict`` gives the next joint action of a fixed run (SB3's ``predict`` signature)."""

    def __init__(self, run: np.ndarray) -> None:
        self.run, self.k = run, 0

    def predict(self, obs, deterministic=True):
        a = np.full(len(obs), self.run[self.k])
        self.k += 1
        return a, None


def assert_vector_steps_as_singles(config: dict[str, Any], runs: list[np.ndarray], version: int = 3
                                   ) -> AccelerationVectorEnv:
    """Step the vector env and one single env per run up to the first episode's end; returns the vector env."""
    vector = AccelerationVectorEnv(len(runs), config, version=version)
    vector.reset(seed=0)
    singles = [gym.make(f"tcenv/Acceleration-v{version}", config=config) for _ in runs]
    for s in singles:
        s.reset(seed=0)
    length = min(len(r) for r in runs)
    for k in range(length):
        obs, reward, terminated, truncated, _ = vector.step(np.array([r[k] for r in runs]))
        for i, s in enumerate(singles):
            o, r, te, tr, _ = s.step(int(runs[i][k]))
            np.testing.assert_array_equal(obs[i], o)
            assert (reward[i], terminated[i], truncated[i]) == (r, te, tr)
        if np.any(terminated | truncated):
            break
    assert k > 10
    return vector


def assert_benchmark_replays_the_env(env: Any, run: np.ndarray, scenario: dict[str, Any],
                                     count: Callable[[int, np.ndarray, np.ndarray], bool]) -> tuple[bool, int]:
    """The run in the env from ``reset(seed=0)``, then in the benchmark's runner: the same outcome.

    ``count(action, before, after)``: whether the caller counts that env step, from the simulator's integer
    state row ``I[0]`` before and after it. Returns whether the env's episode reached its target, and how
    many steps were counted.
    """
    env.reset(seed=0)
    counted = 0
    for a in run:
        before = env.core.sim.I[0].copy()
        _, _, terminated, truncated, info = env.step(int(a))
        counted += int(count(int(a), before, env.core.sim.I[0]))
        if terminated or truncated:
            break
    policy = PPOPolicy.from_model(Replay(run), None, env.config, {"continuous": False})
    res = accelerate(policy, [Scenario.from_mapping(scenario)], preset=env.config.preset,
                     substep_s=env.config.substep_s, protections=env.config.protections,
                     integrator=env.config.integrator)
    if terminated:
        assert res.target_time[0] == info["target_time_s"]
    else:
        assert not res.reached[0]
    return bool(terminated), counted
