"""Behaviour-cloning warm start of the PPO policy from a teacher policy, with DAgger rounds.

Pure PPO from a random policy spends millions of steps learning to hold a gear and keep full
throttle (random gear and lock-up commands stall or dither; every early episode scores about the
same). Cloning a teacher first (by default ``envelope-search``: the tractive envelope's schedule
tuned per scenario in the simulator) starts PPO from a sensible policy that RL then improves. The
demonstrations are (observation, action) pairs recorded in the simulator with the environment's own
observation function, relative gear actions and lock-up actions in the env's ``lockup_action`` mode, on
scenarios drawn from the training ranges (never from the held-out suite).

A clone trained only on the teacher's own runs drifts: one late lock-up puts it in states the
teacher never visited. DAgger (Ross, Gordon & Bagnell 2011) fixes that: the clone drives, the teacher
labels every state the clone reaches (a schedule knows what to do in any state of its scenario),
and the clone is refitted on all samples so far.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from agents.registry import make_policy
from tcenv.envs.actions import (
    LOCKUP_HOLD,
    absolute_to_relative_gear,
    absolute_to_relative_lockup,
    relative_to_absolute_gear,
    relative_to_absolute_lockup,
)
from tcenv.envs.config import EnvConfig
from tcenv.envs.core import AccelerationCore

#: observations (N, 18) float32 -> actions (N, 3) = [down/hold/up, lock-up (the env's mode), throttle level]
Student = Callable[[np.ndarray], np.ndarray]


def make_teacher(teacher: str, options: dict[str, Any] | None = None) -> Any:
    """A teacher policy; ``oracle`` takes its search settings from ``options`` (popsize, maxiter)."""
    if teacher == "oracle":
        from agents.search.oracle import OraclePolicy

        return OraclePolicy(**{"progress": False, **(options or {})})
    if options:
        raise ValueError(f"pretrain_teacher_options are only for the oracle, not {teacher!r}")
    return make_policy(teacher)


class Demonstrator:
    """A teacher prepared once on ``n_scenarios`` scenarios sampled like the training env.

    ``rollout()`` records the teacher driving; ``rollout(student)`` lets the student drive and records
    the teacher's action in every state it reaches (a DAgger round). ``times_s`` of the last rollout:
    the time to target of every scenario (NaN where not reached).
    """

    def __init__(self, teacher: str, env_config: EnvConfig, n_scenarios: int, seed: int,
                 options: dict[str, Any] | None = None) -> None:
        self.config = env_config
        self.core = AccelerationCore(env_config, n_scenarios, continuous=False)
        rng = np.random.default_rng(seed)
        self.scenarios = [self.core.pick_scenario(rng, None) for _ in range(n_scenarios)]
        self.core.sim.reset(self.scenarios)
        self.teacher = make_teacher(teacher, options)
        self.teacher.reset(self.core.sim)
        self.times_s = np.full(n_scenarios, np.nan)

    def rollout(self, student: Student | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Observations (M, 18) and the teacher's actions (M, 3) along one run of every scenario.

        Relative gear actions from the gear the simulator heads for; the lock-up in the env's mode,
        relative ones from the latest lock-up command (as the env decodes them).
        """
        sim = self.core.sim
        sim.reset(self.scenarios)
        k = self.config.throttle_levels
        relative_lockup = self.config.lockup_action == "relative"
        obs_list, act_list = [], []
        for _ in range(self.config.max_episode_steps):
            ro = sim.readout()
            active = ~(ro.stalled | np.isfinite(ro.target_time))
            if not np.any(active):
                break
            obs = self.core.observation()
            u = self.teacher.act(ro)
            # relative to the gear the simulator heads for, as the env's relative gear actions are
            rel = absolute_to_relative_gear(u[:, 0], ro.pending_gear)
            lockup = absolute_to_relative_lockup(u[:, 1], ro.lockup_command) if relative_lockup else u[:, 1]
            act = np.column_stack([rel, lockup, np.round(u[:, 2] * (k - 1))]).astype(np.int64)
            obs_list.append(obs[active])
            act_list.append(act[active])
            if student is not None:
                a = np.asarray(student(obs)).reshape(-1, 3)
                gear = relative_to_absolute_gear(a[:, 0], ro.pending_gear)
                lockup = relative_to_absolute_lockup(a[:, 1], ro.lockup_command) if relative_lockup else a[:, 1]
                u = np.column_stack([gear, lockup, a[:, 2] / (k - 1.0)]).astype(np.float64)
            sim.advance(u, self.config.control_period_s)
        self.times_s = sim.readout().target_time.copy()
        return np.concatenate(obs_list), np.concatenate(act_list)


def behaviour_clone(model: Any, obs_normalised: np.ndarray, actions: np.ndarray, epochs: int = 30,
                    batch_size: int = 1024, lr: float = 1e-3, seed: int = 0, shift_weight: float = 50.0,
                    relative_lockup: bool = False) -> list[float]:
    """Fit the policy head of an SB3 PPO ``model`` to the demonstrations by maximum likelihood.

    A shift is one decision among a hundred "hold" periods; samples whose gear action is not "hold"
    weigh ``shift_weight`` times more, or the deterministic clone would learn never to shift. With
    ``relative_lockup`` (the lock-up column is release / hold / engage) an engagement or a release is
    such an event too.
    """
    import torch

    torch.manual_seed(seed)
    policy = model.policy
    opt = torch.optim.Adam(policy.parameters(), lr=lr)
    x = torch.as_tensor(obs_normalised, dtype=torch.float32)
    y = torch.as_tensor(actions, dtype=torch.long)
    event = actions[:, 0] != 1
    if relative_lockup:
        event |= actions[:, 1] != LOCKUP_HOLD
    w = torch.as_tensor(np.where(event, shift_weight, 1.0), dtype=torch.float32)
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
