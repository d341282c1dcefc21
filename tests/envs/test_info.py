"""The info table: the single env's info is the vector env's row, in the units the keys name."""

import gymnasium as gym
import numpy as np
import pytest

from tcenv.envs.info import INFO


def test_single_env_info_equals_the_vector_env_row_and_has_every_key():
    env = gym.make("tcenv/Acceleration-v0")
    venv = gym.make_vec("tcenv/Acceleration-v0", num_envs=1, vectorization_mode="vector_entry_point")
    _, info = env.reset(seed=3)
    _, vinfo = venv.reset(seed=3)
    for step in range(40):
        a = np.array([min(step // 10, 2), int(step > 15), 10])
        _, _, _, _, info = env.step(a)
        _, _, _, _, vinfo = venv.step(a[None, :])
        for e in INFO:
            v = vinfo[e.key][0]
            if e.key == "target_time_s" and not info["is_success"]:
                assert info[e.key] is None and np.isnan(v)
            else:
                assert info[e.key] == v, e.key
        assert info["energy_residual"] == vinfo["energy_residual"][0]
        for key in ("reward_time", "reward_stall", "reward_shaping"):
            assert info[key] == vinfo[key][0]
    env.close()
    venv.close()


def test_info_units_are_the_keys():
    env = gym.make("tcenv/Acceleration-v0").unwrapped
    env.reset(seed=0)
    for _ in range(30):
        _, _, _, _, info = env.step(np.array([0, 0, 10]))
    sim = env.core.sim
    ro = sim.readout()
    assert info["speed_kmh"] == pytest.approx(ro.speed[0] * 3600 / 1000, rel=1e-12)
    assert info["engine_rpm"] == pytest.approx(ro.engine_speed[0] * 60 / (2 * np.pi), rel=1e-12)
    assert info["time_s"] == pytest.approx(3.0)
    assert isinstance(info["gear"], int) and isinstance(info["shifting"], bool)
