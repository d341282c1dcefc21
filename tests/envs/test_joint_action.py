"""The joint action (``EnvConfig.action_shape = "joint"``): one index per combination of the components.

Checked against the factored action it stands for: the index formula by hand, and envs that step the
same states, rewards and masks whether they get the index or its components.
"""

import gymnasium as gym
import numpy as np
import pytest

import tcenv  # noqa: F401  (registers the ids)
from tcenv.config.fields import ConfigError
from tcenv.envs.actions import action_space, decode_actions, factored_to_joint, joint_to_factored
from tcenv.envs.vector import AccelerationVectorEnv

V3_REACH = {"observation_lockup_reach": True}
V1_SHORT = {"lockup_action": "relative", "time_budget_s": 8.0}  # 80 steps: episodes end within the test


def test_the_index_is_gear_major_by_hand():
    # MultiDiscrete([3, 2, 2]) of v3: index = (gear * 2 + lock-up) * 2 + throttle level
    nvec = (3, 2, 2)
    np.testing.assert_array_equal(joint_to_factored([0, 1, 2, 5, 11], nvec),
                                  [[0, 0, 0], [0, 0, 1], [0, 1, 0], [1, 0, 1], [2, 1, 1]])
    every = np.arange(12)
    np.testing.assert_array_equal(factored_to_joint(joint_to_factored(every, nvec), nvec), every)
    # v1's eleven throttle levels, absolute gears: 6 * 2 * 11
    assert action_space(False, 11, "absolute", "absolute", "joint") == gym.spaces.Discrete(132)
    assert joint_to_factored([131], (6, 2, 11)).tolist() == [[5, 1, 10]]


def test_bad_joint_actions_name_the_space():
    for bad, why in [([12], "outside Discrete\\(12\\)"), ([-1], "outside"), ([1.5], "not integer"),
                     ([[1, 2]], "allowed one integer per env")]:
        with pytest.raises(ValueError, match=why):
            decode_actions(np.array(bad), False, 2, "relative", np.array([1]), action_shape="joint")
    env = gym.make("tcenv/Acceleration-v3", config={"action_shape": "joint"})
    env.reset(seed=0)
    for bad in (12, 2.5, np.array([1, 2])):
        with pytest.raises(ValueError, match="Discrete\\(12\\)"):
            env.step(bad)
    with pytest.raises(ConfigError, match="action_shape"):
        gym.make("tcenv/AccelerationContinuous-v3", config={"action_shape": "joint"})


@pytest.mark.parametrize(("env_id", "config"), [("tcenv/Acceleration-v3", V3_REACH),
                                                ("tcenv/Acceleration-v1", V1_SHORT),
                                                ("tcenv/Acceleration-v5", {})])
def test_a_joint_env_steps_as_the_factored_env_given_the_components(env_id, config):
    joint = gym.make(env_id, config={**config, "action_shape": "joint"})
    factored = gym.make(env_id, config=config)
    nvec = tuple(int(n) for n in factored.action_space.nvec)
    assert joint.action_space == gym.spaces.Discrete(int(np.prod(nvec)))
    oj, _ = joint.reset(seed=3)
    of, _ = factored.reset(seed=3)
    factored.action_space.seed(5)
    episodes = 0
    for _ in range(400):
        masks_f = factored.unwrapped.action_masks()
        masks_j = joint.unwrapped.action_masks()
        # a joint index is valid where its gear is (lock-up and throttle are always valid)
        assert masks_j.shape == (int(np.prod(nvec)),) and masks_f[nvec[0]:].all()
        np.testing.assert_array_equal(masks_j, np.repeat(masks_f[:nvec[0]], nvec[1] * nvec[2]))
        a = factored.action_space.sample()
        index = int(factored_to_joint(a, nvec)[0])
        rj, rf = joint.step(np.int64(index)), factored.step(a)
        np.testing.assert_array_equal(rj[0], rf[0])
        assert rj[1:4] == rf[1:4]
        if rf[2] or rf[3]:
            episodes += 1
            oj, _ = joint.reset()
            of, _ = factored.reset()
            np.testing.assert_array_equal(oj, of)
    assert episodes >= 2


def test_the_vector_env_with_joint_actions_equals_the_factored_one():
    joint = AccelerationVectorEnv(8, {**V3_REACH, "action_shape": "joint"}, version=3)
    factored = AccelerationVectorEnv(8, V3_REACH, version=3)
    assert joint.action_space == gym.spaces.MultiDiscrete([12] * 8)
    np.testing.assert_array_equal(joint.reset(seed=1)[0], factored.reset(seed=1)[0])
    factored.action_space.seed(2)
    for _ in range(150):
        a = factored.action_space.sample()
        np.testing.assert_array_equal(joint.action_masks(), np.repeat(factored.action_masks()[:, :3], 4, axis=1))
        for x, y in zip(joint.step(factored_to_joint(a, (3, 2, 2))), factored.step(a), strict=True):
            if isinstance(x, np.ndarray):
                np.testing.assert_array_equal(x, y)
    with pytest.raises(ValueError, match="one joint action per env"):
        joint.step(np.zeros((8, 3), dtype=int))


def test_v6_is_v5_with_the_joint_action():
    v5, v6 = gym.make("tcenv/Acceleration-v5"), gym.make("tcenv/Acceleration-v6")
    assert v6.unwrapped.config == v5.unwrapped.config.replace(action_shape="joint")
    assert v6.action_space == gym.spaces.Discrete(12) and v6.observation_space == v5.observation_space
    assert v6.spec.max_episode_steps == v5.spec.max_episode_steps == 120
    np.testing.assert_array_equal(v6.reset(seed=7)[0], v5.reset(seed=7)[0])
    v5.action_space.seed(1)
    for _ in range(150):
        a = v5.action_space.sample()
        r6, r5 = v6.step(int(factored_to_joint(a, (3, 2, 2))[0])), v5.step(a)
        np.testing.assert_array_equal(r6[0], r5[0])
        assert r6[1:4] == r5[1:4]
        if r5[2] or r5[3]:
            np.testing.assert_array_equal(v6.reset()[0], v5.reset()[0])
