"""The fixed validation set of model selection: randomised scenarios drawn from the training distribution.

Training runs choose between models on this set, never on the default or the held-out suite. It is drawn
with the env's own scenario sampler (``AccelerationCore.pick_scenario``) from a seed that the run's
metadata records, so the same set comes back for the same training distribution.
"""

from __future__ import annotations

import numpy as np

from tcenv.config.scenario import Scenario
from tcenv.envs.config import EnvConfig
from tcenv.envs.core import AccelerationCore

VALIDATION_SEED = 2026
VALIDATION_SIZE = 128  # many short climbs swing a few per cent each: 32 scenarios chose on noise


def validation_scenarios(env_config: EnvConfig, seed: int = VALIDATION_SEED,
                         size: int = VALIDATION_SIZE) -> list[Scenario]:
    """``size`` scenarios drawn as the env ``env_config`` draws its episodes' scenarios, from ``seed``."""
    if not env_config.randomize:
        raise ValueError("a validation set is drawn from a randomised training distribution: the env config has "
                         "randomize = False")
    core = AccelerationCore(env_config, 1, continuous=False)
    rng = np.random.default_rng(seed)
    # named, so that a benchmark of the set keeps one record per scenario
    return [core.pick_scenario(rng, None).replace(name=f"validation-{i:03d}") for i in range(size)]
