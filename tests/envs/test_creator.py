"""tcenv.envs.creator: ``make_env`` for creator-based libraries, ``make_vector_env`` for vector-env ones."""

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from tcenv.envs.creator import make_env, make_vector_env
from tcenv.envs.vector import AccelerationVectorEnv


def test_make_env_takes_the_id_and_passes_the_rest_to_gym_make():
    env = make_env({"id": "tcenv/Acceleration-v3", "config": {"action_shape": "joint"}})
    assert env.spec.id == "tcenv/Acceleration-v3" and env.action_space == gym.spaces.Discrete(12)


def test_one_vehicle_ids_get_the_native_vector_env_the_fleet_ids_gymnasiums_sync_one():
    native = make_vector_env("tcenv/Acceleration-v3", 3, {"action_shape": "joint"}, AutoresetMode.SAME_STEP)
    assert isinstance(native.unwrapped, AccelerationVectorEnv)
    assert native.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert native.single_action_space == gym.spaces.Discrete(12)
    fleet = make_vector_env("tcenv/Acceleration-v6", 2, None, "SameStep")
    assert isinstance(fleet, SyncVectorEnv) and fleet.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    # sub-env i seeded s + i: the single env's first observation, vehicle draw included
    obs, _ = fleet.reset(seed=7)
    for i in range(2):
        single_obs, _ = gym.make("tcenv/Acceleration-v6").reset(seed=7 + i)
        np.testing.assert_array_equal(obs[i], single_obs)
    native.close()
    fleet.close()
