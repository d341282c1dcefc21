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
    """haulers-006 on grade2-0-8 (tests/sim/test_upshift_at_governor.py): "up" carried out only with the flag.

    The masks are those of each period's start; within a period the command goes to the simulator every
    0.1 s (v3 on), and 1st gear reaches its top during the first periods (the masks against the simulator's
    own decision: tests/sim/test_upshift_at_governor.py).
    """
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
        gears, masked = [], []
        for _ in range(4):  # two seconds of 0.5 s periods
            masked.append(not env.unwrapped.action_masks()[up])
            env.step(up)
            gears.append(int(sim.readout().target_gear[0]))
        outcomes[flag] = (gears, masked, int(sim.readout().rejected[0]))
    # v6's rules: every "up" masked and refused, 1st held at its top; with the flag it goes on up the gears
    assert outcomes[False][0] == [1, 1, 1, 1] and all(outcomes[False][1]) and outcomes[False][2] == 20
    assert outcomes[True][0] == [1, 2, 3, 4]
