"""A policy's and the oracle's times on an evaluation set (``agents.rl.validation.EvaluationSet``).

Each of the set's vehicles runs its own scenarios in one batch (the simulator holds one vehicle), under
the env's rules (protections, integrator, sub-step); a failure counts as the scenario's time limit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.rl.training import oracle_times
from agents.rl.validation import EvaluationSet
from tcenv.envs.config import EnvConfig
from tcenv.sim.run import accelerate


def policy_times(policy: Any, eval_set: EvaluationSet, env_config: EnvConfig) -> np.ndarray:
    """Time to target per scenario of ``eval_set`` (the time limit where not reached)."""
    out = eval_set.limits.copy()
    for vehicle, idx in eval_set.groups():
        scenarios = [eval_set.scenarios[i] for i in idx]
        res = accelerate(policy, scenarios, preset=vehicle, substep_s=env_config.substep_s,
                         protections=env_config.sim_protections, integrator=env_config.integrator)
        out[idx] = np.where(res.reached, res.target_time, out[idx])
    return out


def set_oracle_times(eval_set: EvaluationSet, env_config: EnvConfig) -> np.ndarray:
    """The oracle's time per scenario of ``eval_set`` (``agents.rl.training.oracle_times``, cached on disk)."""
    out = eval_set.limits.copy()
    for vehicle, idx in eval_set.groups():
        out[idx] = oracle_times([eval_set.scenarios[i] for i in idx], env_config, vehicle)
    return out
