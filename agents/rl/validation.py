"""The fixed validation and test sets: randomised scenarios drawn from the training distribution.

Training runs choose between models on the validation set, never on the default or the held-out suite.
The test set is drawn the same way from a seed of its own and is never used for any choice: it reports
how a model does on scenarios nobody looked at. Both are drawn with the env's own scenario sampler
(``AccelerationCore.pick_scenario``) from a seed that the run's metadata records, so the same set comes
back for the same training distribution.
"""

from __future__ import annotations

import numpy as np

from tcenv.config.scenario import Scenario
from tcenv.envs.config import EnvConfig
from tcenv.envs.core import AccelerationCore

VALIDATION_SEED = 2026
VALIDATION_SIZE = 128  # many short climbs swing a few per cent each: 32 scenarios chose on noise
TEST_SEED = 4243  # never the validation seed: the test set chooses nothing
TEST_SIZE = 200


def validation_scenarios(env_config: EnvConfig, seed: int = VALIDATION_SEED,
                         size: int = VALIDATION_SIZE, name: str = "validation") -> list[Scenario]:
    """``size`` scenarios drawn as the env ``env_config`` draws its episodes' scenarios, from ``seed``."""
    if not env_config.randomize:
        raise ValueError("a validation set is drawn from a randomised training distribution: the env config has "
                         "randomize = False")
    core = AccelerationCore(env_config, 1, continuous=False)
    rng = np.random.default_rng(seed)
    # named, so that a benchmark of the set keeps one record per scenario
    return [core.pick_scenario(rng, None).replace(name=f"{name}-{i:03d}") for i in range(size)]


def fresh_test_scenarios(env_config: EnvConfig) -> list[Scenario]:
    """The test set: ``TEST_SIZE`` scenarios of the training distribution from ``TEST_SEED`` (chooses nothing)."""
    return validation_scenarios(env_config, TEST_SEED, TEST_SIZE, name="test")
