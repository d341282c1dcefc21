"""Conformance of every registered environment with Gymnasium and Stable-Baselines3."""

import json
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import tcenv  # noqa: F401  (registers the ids)
from tcenv.envs import ENV_IDS
from tcenv.envs.registration import FLEET_VERSIONS, env_version

#: the observation size of each version: v3 adds the 8 tractive features, v4 the 6 context entries
OBS_SIZE = {0: 18, 1: 18, 2: 18, 3: 26, 4: 32, 5: 33, 6: 33}
RANDOM = {"randomize": True, "random_grade_pct": [0.0, 15.0], "random_target_speed_kmh": [15.0, 40.0]}


def rollout(env, actions):
    obs, _ = env.reset(seed=123)
    out = [obs]
    rewards = []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            obs, _ = env.reset()
            out.append(obs)
    return np.array(out), np.array(rewards)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env(env_id):
    env = gym.make(env_id, config=RANDOM)
    gym_check_env(env.unwrapped)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env(env_id):
    env = gym.make(env_id)
    sb3_check_env(env, warn=True)
    _, r, *_ = env.step(env.action_space.sample())
    assert type(r) is float
    if "Continuous" in env_id:
        assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_seeded_determinism_bitwise(env_id):
    space = gym.make(env_id).action_space
    space.seed(7)
    actions = [space.sample() for _ in range(200)]
    a = rollout(gym.make(env_id, config=RANDOM), actions)
    b = rollout(gym.make(env_id, config=RANDOM), actions)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_returned_data_not_reused(env_id):
    env = gym.make(env_id)
    obs0, info0 = env.reset(seed=0)
    keep, keep_info = obs0.copy(), dict(info0)
    obs1, _, _, _, info1 = env.step(env.action_space.sample())
    np.testing.assert_array_equal(obs0, keep)
    assert info0 == keep_info
    assert obs1 is not obs0 and info1 is not info0


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickle_round_trip(env_id):
    env = gym.make(env_id, config=RANDOM)
    env.reset(seed=3)
    for _ in range(5):
        env.step(env.action_space.sample())
    clone = pickle.loads(pickle.dumps(env))
    space = env.action_space
    space.seed(1)
    for _ in range(20):
        a = space.sample()
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_spec_to_json(env_id):
    env = gym.make(env_id, config={"throttle_levels": 5})
    text = env.spec.to_json()
    assert json.loads(text)["id"] == env_id
    again = gym.make(gym.envs.registration.EnvSpec.from_json(text))
    assert again.action_space == env.action_space


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("mode", ["sync", "async", "vector_entry_point"])
def test_make_vec_modes(env_id, mode):
    if mode == "vector_entry_point" and env_version(env_id) in FLEET_VERSIONS:
        # many vehicles: Gymnasium's sync vector env is the id's vector env (make_vec's default for it)
        with pytest.raises(gym.error.Error, match="vector entry point"):
            gym.make_vec(env_id, num_envs=3, vectorization_mode=mode)
        assert isinstance(gym.make_vec(env_id, num_envs=2), gym.vector.SyncVectorEnv)
        return
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode=mode)
    try:
        single = gym.make(env_id)
        assert venv.single_observation_space == single.observation_space
        assert venv.single_action_space == single.action_space
        obs, _ = venv.reset(seed=5)
        assert obs.shape == (3, OBS_SIZE[env_version(env_id)])
        for _ in range(12):
            obs, rew, term, _, _ = venv.step(venv.action_space.sample())
        assert obs.dtype == np.float32 and rew.shape == (3,) and term.dtype == bool
        assert "autoreset_mode" in venv.metadata
    finally:
        venv.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_vector_env_equals_single_envs(env_id):
    n, steps, seed = 3, 250, 11
    cfg = {**RANDOM, "random_target_speed_kmh": [8.0, 15.0]}  # short episodes: autoresets happen
    if not env_id.endswith("-v0"):
        # v1's and v2's random gears and throttle under the protections are slow on soft soil with payload: road, empty
        cfg.update(random_soils=["road"], random_payload_kg=[0.0, 0.0])
    # v4's vector env is Gymnasium's sync one: its sub-envs seeded seed + i draw the singles' vehicles
    mode = "sync" if env_version(env_id) in FLEET_VERSIONS else "vector_entry_point"
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode=mode, config=cfg)
    singles = [gym.make(env_id, config=cfg) for _ in range(n)]
    space = singles[0].action_space
    space.seed(0)
    actions = [[space.sample() for _ in range(n)] for _ in range(steps)]
    v_obs, _ = venv.reset(seed=seed)
    s_obs = np.array([e.reset(seed=seed + i)[0] for i, e in enumerate(singles)])
    np.testing.assert_array_equal(v_obs, s_obs)
    done = np.zeros(n, dtype=bool)
    resets = 0
    for t in range(steps):
        v_obs, v_r, v_te, v_tr, _ = venv.step(np.array(actions[t]))
        for i, e in enumerate(singles):
            if done[i]:  # next-step autoreset: this step only resets
                o, _ = e.reset()
                r, te, tr = 0.0, False, False
                resets += 1
            else:
                o, r, te, tr, _ = e.step(actions[t][i])
            np.testing.assert_array_equal(v_obs[i], o, err_msg=f"step {t} env {i}")
            assert v_r[i] == r and v_te[i] == te and v_tr[i] == tr
            done[i] = te or tr
    assert resets >= 3
    venv.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_long_random_rollout_stays_finite(env_id):
    fleet = env_version(env_id) in FLEET_VERSIONS
    # many vehicles (v4): each sub-env builds a vehicle's core when first driven, so fewer, shorter rows
    n, steps = (8, 1500) if fleet else (100, 1000)
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync" if fleet else "vector_entry_point",
                        config={**RANDOM, "random_grade_pct": [-10.0, 50.0], "random_soils": ["road", "soft"],
                                "random_payload_kg": [0.0, 10000.0], "random_start_speed_kmh": [0.0, 15.0],
                                "random_target_speed_kmh": [20.0, 90.0]})
    venv.reset(seed=0)
    venv.action_space.seed(0)
    space = venv.single_observation_space
    for _ in range(steps):  # 10^5 env steps (v4: 1.2 * 10^4)
        obs, rew, *_ = venv.step(venv.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
        assert np.all(obs >= space.low) and np.all(obs <= space.high)
    venv.close()
