"""EnvConfig.upshift_at_governor: the env's simulator runs the "governor" rules, and only with the protections."""

import gymnasium as gym
import numpy as np
import pytest

import tcenv  # noqa: F401
from tcenv.config import ConfigError
from tcenv.envs.actions import factored_to_joint
from tcenv.envs.config import DEFAULTS_BY_VERSION, env_config
from tcenv.envs.registration import VERSIONS


def test_every_version_keeps_v1s_rules_unless_asked():
    for v in VERSIONS:
        cfg = env_config(None, v)
        assert not cfg.upshift_at_governor and cfg.sim_protections is cfg.protections, v
    assert env_config({"upshift_at_governor": True}, 6).sim_protections == "governor"


def test_it_lifts_a_protection_and_so_needs_them():
    with pytest.raises(ConfigError, match=r"env\.upshift_at_governor = True needs protections"):
        env_config({"upshift_at_governor": True}, 0)
    assert "upshift_at_governor" not in DEFAULTS_BY_VERSION[6]


def test_the_env_drives_the_hauler_past_its_first_gears_governor():
    """haulers-006 on grade2-0-8 (tests/sim/test_upshift_at_governor.py): 2nd gear's mask and carrying it out."""
    from tests.sim.test_upshift_at_governor import _hauler_trap

    vehicle, scenario = _hauler_trap()
    # v6's joint action, the gear relative: "up" with the lock-up released at full throttle
    up = int(factored_to_joint(np.array([[2, 0, 1]]), (3, 2, 2))[0])
    outcomes = {}
    for flag in (False, True):
        env = gym.make("tcenv/Acceleration-v6", config={"vehicles": "haulers", "upshift_at_governor": flag})
        assert env.action_space.n == 12
        k = next(k for k in range(64) if env.reset(options={"vehicle": k}) and env.unwrapped.vehicle.name
                 == vehicle.name)
        env.reset(seed=0, options={"vehicle": k, "scenario": scenario})
        sim = env.unwrapped.core.sim
        assert sim.protections == ("governor" if flag else True)
        gears, masks = [], []
        for _ in range(4):  # two seconds of 0.5 s periods: 1st reaches the governor in the first
            masks.append(bool(env.unwrapped.action_masks()[up]))
            env.step(up)
            gears.append(int(sim.readout().target_gear[0]))
        outcomes[flag] = (gears, masks)
    # v6's rules: every "up" refused, and masked once the engine is at the governor; with the flag 2nd is let
    # through there, and the mask said so before the step that carried it out
    assert outcomes[False][0] == [1, 1, 1, 1] and not any(outcomes[False][1])
    up_at = outcomes[True][0].index(2)
    assert outcomes[True][1][up_at]
