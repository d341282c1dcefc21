"""The offsets' settings (``EnvConfig.lockup_engage_offsets_s``, ``upshift_offsets_s``): one check of both.

``EnvConfig._check_offsets`` holds both fields to the same grid; each needs its own action kind.
"""

import gymnasium as gym
import pytest

import tcenv  # noqa: F401  (registers the ids)
from tcenv.config.fields import ConfigError
from tcenv.envs.config import env_config

#: each field, the action setting that more than one offset needs, its required value and another one
FIELDS = [("lockup_engage_offsets_s", "lockup_action", "absolute", "relative"),
          ("upshift_offsets_s", "gear_action", "relative", "absolute")]


@pytest.mark.parametrize("field", [f[0] for f in FIELDS])
@pytest.mark.parametrize(("offsets", "why"), [([0.1, 0.2], "ascending offsets from 0.0"),
                                              ([0.0, 0.2, 0.1], "ascending"),
                                              ([0.0, 0.3, 0.2], "ascending"),
                                              ([0.0, 0.15], "whole multiples of command_period_s = 0.1"),
                                              ([0.0, 0.25], "whole multiples of command_period_s = 0.1"),
                                              ([0.0, 0.5], "below control_period_s = 0.5")])
def test_bad_offsets_name_the_key_and_the_allowed_range(field, offsets, why):
    with pytest.raises(ConfigError, match=f"env.{field} = .*{why}"):
        env_config({field: offsets}, 3)


@pytest.mark.parametrize(("field", "action", "needed", "other"), FIELDS)
def test_offsets_need_their_action_kind_a_discrete_id_and_a_command_period(field, action, needed, other):
    with pytest.raises(ConfigError, match=rf"{field} .* needs {action} = '{needed}'"):
        env_config({field: [0.0, 0.1], action: other}, 3)
    with pytest.raises(ConfigError, match="needs a command_period_s"):
        env_config({field: [0.0, 0.1]}, 1)  # v1: one submission per period
    with pytest.raises(ConfigError, match="needs a discrete id"):
        gym.make("tcenv/AccelerationContinuous-v3", config={field: [0.0, 0.1]})
