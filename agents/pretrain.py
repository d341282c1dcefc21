"""Behaviour-cloning warm start of the PPO policy from a teacher policy.

Pure PPO from a random policy spends millions of steps learning to hold a gear and keep full
throttle (random gear and lock-up commands stall or dither; every early episode scores about the
same). Cloning a teacher first (the ``oracle``'s per-scenario schedules, or ``tractive-optimal``,
on scenarios drawn from the training ranges, never from the held-out suite) starts PPO from a
sensible schedule that RL then improves. The demonstrations are (observation, relative action)
pairs recorded in the simulator with the environment's own observation function.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.registry import make_policy
from tcenv.envs.config import EnvConfig
from tcenv.envs.core import AccelerationCore, build_observation


def make_teacher(teacher: str, options: dict[str, Any] | None = None) -> Any:
    """A teacher policy; ``oracle`` takes its search settings from ``options`` (popsize, maxiter)."""
    if teacher == "oracle":
        from agents.oracle import OraclePolicy

        return OraclePolicy(**{"progress": False, **(options or {})})
    return make_policy(teacher)


def collect_demonstrations(teacher: str, env_config: EnvConfig, n_scenarios: int, seed: int,
                           options: dict[str, Any] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Run ``teacher`` on ``n_scenarios`` scenarios sampled like the training env; return
    observations (M, 17) and relative actions (M, 3) = [down/hold/up, lock-up, throttle level]."""
    core = AccelerationCore(env_config, n_scenarios, continuous=False)
    rng = np.random.default_rng(seed)
    scenarios = [core.pick_scenario(rng, None) for _ in range(n_scenarios)]
    sim = core.sim
    sim.reset(scenarios)
    policy = make_teacher(teacher, options)
    policy.reset(sim)
    d = sim.driveline
    k = env_config.throttle_levels
    obs_list, act_list = [], []
    for _ in range(env_config.max_episode_steps):
        ro = sim.readout()
        active = ~(ro.stalled | np.isfinite(ro.target_time))
        if not np.any(active):
            break
        obs = build_observation(sim, d.engine.omega_rated, env_config.time_budget_s, d.body.mass)
        u = policy.act(ro)
        rel = np.clip(u[:, 0] - ro.target_gear + 1, 0, 2)
        act = np.column_stack([rel, u[:, 1], np.round(u[:, 2] * (k - 1))]).astype(np.int64)
        obs_list.append(obs[active])
        act_list.append(act[active])
        sim.advance(u, env_config.control_period_s)
    return np.concatenate(obs_list), np.concatenate(act_list)


def behaviour_clone(model: Any, obs_normalised: np.ndarray, actions: np.ndarray, epochs: int = 30,
                    batch_size: int = 1024, lr: float = 1e-3, seed: int = 0, shift_weight: float = 50.0) -> list[float]:
    """Fit the policy head of an SB3 PPO ``model`` to the demonstrations by maximum likelihood.

    A shift is one decision among a hundred "hold" periods; samples whose gear action is not "hold"
    weigh ``shift_weight`` times more, or the deterministic clone would learn never to shift.
    """
    import torch

    torch.manual_seed(seed)
    policy = model.policy
    opt = torch.optim.Adam(policy.parameters(), lr=lr)
    x = torch.as_tensor(obs_normalised, dtype=torch.float32)
    y = torch.as_tensor(actions, dtype=torch.long)
    w = torch.as_tensor(np.where(actions[:, 0] == 1, 1.0, shift_weight), dtype=torch.float32)
    rng = np.random.default_rng(seed)
    losses = []
    for _ in range(epochs):
        order = rng.permutation(len(x))
        total = 0.0
        for start in range(0, len(x), batch_size):
            idx = order[start:start + batch_size]
            dist = policy.get_distribution(x[idx])
            loss = -(w[idx] * dist.log_prob(y[idx])).sum() / w[idx].sum()
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
        losses.append(total / len(x))
    return losses
