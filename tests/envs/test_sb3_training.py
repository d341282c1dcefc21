"""Stable-Baselines3 runs on the environments: smoke tests of the plumbing, not of learning."""

import gymnasium as gym
import numpy as np
import pytest
from sb3_contrib import MaskablePPO
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

import tcenv  # noqa: F401
from agents.rl.sb3_vec_env import NativeVecEnv

FAST = {"random_target_speed_kmh": [10.0, 20.0], "randomize": True}
# SB3's on-policy ``learn(total)`` collects whole rollouts of n_steps steps of all n_envs envs until the count
# reaches ``total``: the count is ceil(total / (n_envs * n_steps)) * n_envs * n_steps. The totals below are no
# such multiples, so the exact count also shows that the last rollout is whole.

def make_env():
    return gym.make("tcenv/Acceleration-v0", config=FAST)


def test_ppo_on_dummy_vec_env():
    venv = DummyVecEnv([make_env, make_env])
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=128, n_epochs=2, seed=0, device="cpu")
    model.learn(total_timesteps=1800)
    assert model.num_timesteps == 2048  # 2 envs x 256 steps = 512 a rollout: ceil(1800 / 512) = 4 rollouts
    obs = venv.reset()
    act, _ = model.predict(obs, deterministic=True)
    assert venv.action_space.contains(act[0])


def test_ppo_on_forkserver_subproc_vec_env():
    # "tcenv:" makes gym.make import tcenv (and so register the ids) inside the fresh worker processes
    venv = make_vec_env("tcenv:tcenv/Acceleration-v0", n_envs=2, vec_env_cls=SubprocVecEnv,
                        vec_env_kwargs={"start_method": "forkserver"}, env_kwargs={"config": FAST})
    try:
        model = PPO("MlpPolicy", venv, n_steps=128, batch_size=128, n_epochs=1, seed=0, device="cpu")
        model.learn(total_timesteps=300)
        assert model.num_timesteps == 512  # 2 x 128 = 256 a rollout: ceil(300 / 256) = 2 rollouts
    finally:
        venv.close()


def test_ppo_on_native_vec_env_with_episode_bookkeeping():
    venv = NativeVecEnv(8, config=FAST)
    venv.seed(0)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=128, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=1600)
    assert model.num_timesteps == 2048  # 8 x 64 = 512 a rollout: ceil(1600 / 512) = 4 rollouts
    # finished episodes hand SB3 their last observation
    venv.reset()
    seen = False
    for _ in range(400):
        _, _, dones, infos = venv.step(np.tile([0, 0, 10], (8, 1)))
        for d, info in zip(dones, infos, strict=True):
            if d:
                seen = True
                assert info["terminal_observation"].shape == (18,)
    assert seen


def test_maskable_ppo_uses_action_masks():
    venv = NativeVecEnv(4, config=FAST)
    model = MaskablePPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=200)
    assert model.num_timesteps == 256  # 4 x 64 = 256 a rollout: ceil(200 / 256) = 1 rollout


@pytest.mark.parametrize("continuous", [False, True])
def test_native_vec_env_spaces(continuous):
    venv = NativeVecEnv(2, continuous=continuous)
    single = gym.make("tcenv/AccelerationContinuous-v0" if continuous else "tcenv/Acceleration-v0")
    assert venv.observation_space == single.observation_space
    assert venv.action_space == single.action_space


def test_relative_gear_actions():
    from tcenv.envs.actions import relative_to_absolute

    a = relative_to_absolute(np.array([[0, 1, 5], [1, 0, 10], [2, 1, 0], [2, 0, 3]]), np.array([1, 3, 6, 2]))
    np.testing.assert_array_equal(a, [[0, 1, 5], [2, 0, 10], [5, 1, 0], [2, 0, 3]])  # clipped at 1 and 6
    venv = NativeVecEnv(2, relative_gear=True)
    assert venv.action_space == gym.spaces.MultiDiscrete([3, 2, 11])
    venv.reset()
    for _ in range(30):
        venv.step(np.tile([2, 0, 10], (2, 1)))  # "up" every period at full throttle (no lock-up: it would stall)
    assert np.all(venv.venv.core.sim.readout().target_gear >= 3)
