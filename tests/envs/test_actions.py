"""tcenv.envs.actions: the relative components, and a policy outside the env decoding as the env does."""

import gymnasium as gym
import numpy as np
import pytest

import tcenv  # noqa: F401  (registers the ids)
from tcenv.envs.actions import (
    LOCKUP_ENGAGE,
    LOCKUP_HOLD,
    LOCKUP_RELEASE,
    absolute_to_relative_lockup,
    decode_for_readout,
    relative_to_absolute_lockup,
)
from tcenv.envs.vector import AccelerationContinuousVectorEnv, AccelerationVectorEnv

RANDOM = {"randomize": True, "random_target_speed_kmh": [10.0, 40.0], "time_budget_s": 8.0}


def test_relative_lockup_by_hand():
    # release / hold / engage from released (0) and engaged (1); the ends hold
    actions = [LOCKUP_RELEASE, LOCKUP_HOLD, LOCKUP_ENGAGE] * 2
    np.testing.assert_array_equal(relative_to_absolute_lockup(actions, [0, 0, 0, 1, 1, 1]), [0, 0, 1, 0, 1, 1])


def test_absolute_to_relative_lockup_gives_each_command_from_each_state():
    # a command kept is a hold, a change is the one action that makes it
    current, wanted = np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1])
    rel = absolute_to_relative_lockup(wanted, current)
    np.testing.assert_array_equal(rel, [LOCKUP_HOLD, LOCKUP_ENGAGE, LOCKUP_RELEASE, LOCKUP_HOLD])
    np.testing.assert_array_equal(relative_to_absolute_lockup(rel, current), wanted)


@pytest.mark.parametrize("continuous", [False, True])
@pytest.mark.parametrize(("gear_action", "lockup_action"), [("absolute", "absolute"), ("relative", "absolute"),
                                                            ("relative", "relative"), ("absolute", "relative")])
def test_decode_for_readout_gives_the_env_commands(continuous, gear_action, lockup_action):
    # what a policy that drives the simulator outside the env (the bench's PPOPolicy) commands from the
    # readout is what the env commands from its own state, whatever state the random actions lead to
    cls = AccelerationContinuousVectorEnv if continuous else AccelerationVectorEnv
    env = cls(num_envs=6, config={**RANDOM, "gear_action": gear_action, "lockup_action": lockup_action}, version=1)
    env.reset(seed=3)
    env.action_space.seed(3)
    core = env.core
    for _ in range(60):
        actions = env.action_space.sample()
        np.testing.assert_array_equal(decode_for_readout(actions, continuous, core.config, core.sim.readout()),
                                      core.decode(actions))
        env.step(actions)


def test_engage_at_every_step_drives_as_an_engaged_command():
    # the same run: the absolute command "engaged" at every step, and the relative "engage" at every step
    flat = {"randomize": False, "scenario": {"name": "flat-0-40", "target_speed_kmh": 40.0}}
    absolute = gym.make("tcenv/Acceleration-v1", config=flat)
    relative = gym.make("tcenv/Acceleration-v1", config={**flat, "lockup_action": "relative"})
    oa, _ = absolute.reset(seed=0)
    orel, _ = relative.reset(seed=0)
    np.testing.assert_array_equal(oa, orel)
    done = False
    while not done:
        oa, ra, ta, tra, ia = absolute.step(np.array([2, 1, 10]))
        orel, rr, tr, trr, ir = relative.step(np.array([2, LOCKUP_ENGAGE, 10]))
        np.testing.assert_array_equal(oa, orel)
        assert (ra, ta, tra) == (rr, tr, trr)
        done = ta or tra
    assert ia["is_success"] and ia["target_time_s"] == ir["target_time_s"]
