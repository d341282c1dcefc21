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


def test_info_none_is_empty_and_changes_nothing_else():
    """``info = "none"``: every step's info is empty (the vector env keeps its same-step ``final_obs``); the
    observations, rewards and ends are the thin info's, step for step."""
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    from tcenv.envs.vector import AccelerationVectorEnv

    cfg = {"time_budget_s": 3.0}
    envs = [gym.make("tcenv/Acceleration-v3", config={**cfg, "info": level}) for level in ("thin", "none")]
    venvs = [AccelerationVectorEnv(2, {**cfg, "info": level}, autoreset_mode=AutoresetMode.SAME_STEP, version=3)
             for level in ("thin", "none")]
    (_, thin_info), (_, none_info) = (e.reset(seed=1) for e in envs)
    assert thin_info and none_info == {}
    for e in venvs:
        e.reset(seed=1)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(20):
        a = np.array([rng.integers(3), 0, 1])
        thin, none = (e.step(a) for e in envs)
        assert none[4] == {} and all(np.array_equal(x, y) for x, y in zip(thin[:4], none[:4], strict=True))
        if thin[2] or thin[3]:
            for e in envs:
                e.reset()
        vthin, vnone = (e.step(np.tile(a, (2, 1))) for e in venvs)
        assert all(np.array_equal(x, y) for x, y in zip(vthin[:4], vnone[:4], strict=True))
        done = vthin[2] | vthin[3]
        assert set(vnone[4]) == (set() if not done.any() else {"final_obs", "_final_obs", "final_info", "_final_info"})
        if done.any():
            ended += 1
            assert vnone[4]["final_info"] == {}
            assert all(np.array_equal(vnone[4]["final_obs"][i], vthin[4]["final_obs"][i]) for i in np.nonzero(done)[0])
    assert ended >= 1  # 3 s budget, 0.5 s steps: every sixth step ends both rows
