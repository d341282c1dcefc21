"""The native vector envs against N single envs, step by step and bit for bit, through episode ends.

The reference is N ``gym.make`` single environments seeded ``seed, seed + 1, ...`` (the vector env's
documented seeding) and stepped with the same actions; each single env is reset by hand where its
episode ends, which is what an autoreset must reproduce. Next-step autoreset is checked in
``test_conformance.py``; here: same-step autoreset, the disabled mode and the Stable-Baselines3 adapter.
"""

import collections

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import tcenv  # noqa: F401  (registers the ids)
from agents.rl.sb3_vec_env import NativeVecEnv
from tcenv.envs.vector import AccelerationContinuousVectorEnv, AccelerationVectorEnv

# short episodes of every kind: low targets (reached), a 4 s budget (truncated), lock-up at rest (stalls)
CFG = {"randomize": True, "random_grade_pct": [0.0, 15.0], "random_soils": ["road", "soft"],
       "random_payload_kg": [0.0, 4000.0], "random_start_speed_kmh": [0.0, 0.0], "random_target_speed_kmh": [5.0, 10.0],
       "time_budget_s": 4.0}
DISCRETE, CONTINUOUS = "tcenv/Acceleration-v0", "tcenv/AccelerationContinuous-v0"
DISCRETE_V1, CONTINUOUS_V1 = "tcenv/Acceleration-v1", "tcenv/AccelerationContinuous-v1"
DISCRETE_V2, CONTINUOUS_V2 = "tcenv/Acceleration-v2", "tcenv/AccelerationContinuous-v2"
DISCRETE_V3, CONTINUOUS_V3 = "tcenv/Acceleration-v3", "tcenv/AccelerationContinuous-v3"
#: the opt-in envelope potential and target-first draws, whose per-vehicle tables the vector env must look up
#: as the single env does
OPTIONS = {"shaping_potential": "envelope", "random_target_first_probability": 0.5}
#: the opt-in relative lock-up, which steps from each vehicle's own latest lock-up command
RELATIVE_LOCKUP = {"lockup_action": "relative"}


def discrete_actions(rng, steps, n, gear_choices=2):
    """Mostly the lowest gear index, lock-up held in 1 s blocks (it stalls the engine at rest), throttle 6..10."""
    gear = np.where(rng.random((steps, n)) < 0.05, rng.integers(0, gear_choices, (steps, n)), 0)
    lockup = np.repeat(rng.random((steps // 10 + 1, n)) < 0.2, 10, axis=0)[:steps].astype(np.int64)
    throttle = rng.integers(6, 11, (steps, n))
    return np.stack([gear, lockup, throttle], axis=-1)


def continuous_actions(rng, steps, n):
    """The discrete pattern as Box actions, a part of them outside [-1, 1] (the env clips them)."""
    d = discrete_actions(rng, steps, n)
    gear = np.where(d[..., 0] == 0, rng.uniform(-1.5, -0.7, (steps, n)), rng.uniform(-0.6, -0.4, (steps, n)))
    lockup = np.where(d[..., 1] == 1, 1.0, -1.0) * rng.uniform(0.1, 1.5, (steps, n))
    throttle = rng.uniform(-0.2, 1.3, (steps, n))  # 0.4 .. 1 after the clip
    return np.stack([gear, lockup, throttle], axis=-1).astype(np.float32)


def end_kind(info):
    return "target" if info["is_success"] else "stall" if info["stalled"] else "time"


def assert_info_row(vinfo, i, info, where):
    """The single env's info equals row ``i`` of the vector env's info dict (v0's None there is NaN here)."""
    for key, value in info.items():
        v = vinfo[key][i]
        if key == "target_time_s" and (value is None or value != value):
            assert np.isnan(v), where
        else:
            assert v == value, f"{where}: {key} {v!r} != {value!r}"


# v1 (relative gears, protections, thin info): its protections leave no stall to see
@pytest.mark.parametrize(("env_id", "version", "ends_seen", "options"), [
    (DISCRETE, 0, ("target", "stall", "time"), {}), (CONTINUOUS, 0, ("target", "stall", "time"), {}),
    (DISCRETE_V1, 1, ("target", "time"), {}), (CONTINUOUS_V1, 1, ("target", "time"), {}),
    (DISCRETE_V1, 1, ("target", "time"), OPTIONS), (CONTINUOUS_V1, 1, ("target", "time"), OPTIONS),
    (DISCRETE_V1, 1, ("target", "time"), RELATIVE_LOCKUP), (CONTINUOUS_V1, 1, ("target", "time"), RELATIVE_LOCKUP),
    # v2: v1 with the adaptive integrator, whose sub-steps each vehicle chooses for itself
    (DISCRETE_V2, 2, ("target", "time"), {}), (CONTINUOUS_V2, 2, ("target", "time"), {}),
    # v3: the tractive features, whose time-to-go tables each vehicle builds at its reset
    (DISCRETE_V3, 3, ("target", "time"), {}), (CONTINUOUS_V3, 3, ("target", "time"), {}),
    # v3 with the envelope potential, which reads the tractive features' time-to-go tables
    (DISCRETE_V3, 3, ("target", "time"), {"shaping_potential": "envelope"}),
    # the envelope reward scale, from each vehicle's own table at its reset (v1) or the features' (v3)
    (DISCRETE_V1, 1, ("target", "time"), {"reward_scale": "envelope"}),
    (DISCRETE_V3, 3, ("target", "time"), {"reward_scale": "envelope"}),
    # log-uniform targets: each row's draws from its own generator, as a single env's
    (DISCRETE_V3, 3, ("target", "time"), {"random_target_distribution": "log-uniform"}),
    # the gear time, from each row's tractive features
    (DISCRETE_V3, 3, ("target", "time"), {"observation_gear_time": True})])
def test_same_step_autoreset_equals_single_envs(env_id, version, ends_seen, options):
    n, steps, seed = 4, 150, 5
    continuous = "Continuous" in env_id
    cls = AccelerationContinuousVectorEnv if continuous else AccelerationVectorEnv
    cfg = {**CFG, **options}
    venv = cls(num_envs=n, config=cfg, autoreset_mode=AutoresetMode.SAME_STEP, version=version)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    singles = [gym.make(env_id, config=cfg) for _ in range(n)]
    rng = np.random.default_rng(0)
    if continuous:
        actions = continuous_actions(rng, steps, n)
        if version >= 1:  # relative gears: down / hold / up in equal parts
            actions[..., 0] = rng.uniform(-1.0, 1.0, (steps, n))
    else:
        actions = discrete_actions(rng, steps, n, gear_choices=3 if version >= 1 else 2)
        if version >= 3:  # two throttle levels: mostly full
            actions[..., 2] = (rng.random((steps, n)) < 0.8).astype(np.int64)
    if options == RELATIVE_LOCKUP:  # release / hold / engage, mostly holds
        if continuous:
            actions[..., 1] = rng.uniform(-1.0, 1.0, (steps, n))
        else:
            actions[..., 1] = rng.choice([0, 1, 1, 1, 2], (steps, n))
    v_obs, v_info = venv.reset(seed=seed)
    for i, e in enumerate(singles):
        o, info = e.reset(seed=seed + i)
        np.testing.assert_array_equal(v_obs[i], o)
        assert_info_row(v_info, i, info, f"reset env {i}")
    ends = collections.Counter()
    for t in range(steps):
        v_obs, v_r, v_te, v_tr, v_info = venv.step(actions[t])
        for i, e in enumerate(singles):
            where = f"step {t} env {i}"
            o, r, te, tr, info = e.step(actions[t, i])
            assert (v_r[i], v_te[i], v_tr[i]) == (r, te, tr), where
            if te or tr:
                # the last observation and info of the episode, then the reset in the same step
                assert v_info["_final_obs"][i] and v_info["_final_info"][i], where
                np.testing.assert_array_equal(v_info["final_obs"][i], o, err_msg=where)
                assert_info_row(v_info["final_info"], i, info, where)
                ends[end_kind(info)] += 1
                o, info = e.reset()
                assert_info_row(v_info, i, info, where + " (the reset info)")
            else:
                assert "final_obs" not in v_info or not v_info["_final_obs"][i], where
                assert "final_info" not in v_info or not v_info["_final_info"][i], where
                assert_info_row(v_info, i, info, where)
            np.testing.assert_array_equal(v_obs[i], o, err_msg=where)
    # every kind of episode end happened, several times (v1: never a stall)
    assert min(ends[k] for k in ends_seen) >= 2, ends
    assert version == 0 or ends["stall"] == 0, ends
    venv.close()


def test_same_step_final_obs_is_one_object_per_sub_env_when_all_end_together():
    """Episodes truncated together: ``final_obs`` is still a 1-D object array, as Gymnasium's SyncVectorEnv gives.

    np.array of a list of equal rows would be a 2-D array of numbers, which TorchRL's final-observation
    reader cannot store (scripts/torchrl_ppo.py met it: every env starts together and hits the time limit).
    """
    n = 3
    venv = AccelerationVectorEnv(num_envs=n, config={**CFG, "random_target_speed_kmh": [60.0, 60.0]},
                                 autoreset_mode=AutoresetMode.SAME_STEP, version=1)
    venv.reset(seed=0)
    hold = np.tile([1, 0, 10], (n, 1))  # hold the gear, lock-up open, full throttle: no target within 4 s
    for _ in range(200):
        _, _, term, trunc, info = venv.step(hold)
        if np.any(term | trunc):
            break
    assert np.all(trunc) and not np.any(term)
    final = info["final_obs"]
    assert final.dtype == object and final.shape == (n,)
    assert all(isinstance(row, np.ndarray) and row.shape == venv.single_observation_space.shape for row in final)
    venv.close()


@pytest.mark.parametrize(("budget_s", "max_steps", "truncated_after"), [(4.0, None, 8), (60.0, 10, 10), (4.0, 20, 8)])
def test_make_vec_truncates_where_the_single_env_does(budget_s, max_steps, truncated_after):
    """The config's budget and ``max_episode_steps`` (gym.make_vec passes the registered 120): the shorter wins.

    The reference is ``gym.make``: its ``TimeLimit`` and the env's own budget, each truncating when it runs out.
    """
    cfg = {**CFG, "time_budget_s": budget_s, "random_target_speed_kmh": [60.0, 60.0]}
    kwargs = {} if max_steps is None else {"max_episode_steps": max_steps}
    venv = gym.make_vec(DISCRETE_V3, num_envs=2, vectorization_mode="vector_entry_point", config=cfg, **kwargs)
    single = gym.make(DISCRETE_V3, config=cfg, **kwargs)
    venv.reset(seed=0)
    single.reset(seed=0)
    hold = np.array([1, 0, 1])  # hold the gear, lock-up open, full throttle (v3's two levels): far from 60 km/h
    for step in range(1, 30):
        _, _, v_term, v_trunc, _ = venv.step(np.tile(hold, (2, 1)))
        _, _, term, trunc, _ = single.step(hold)
        assert (bool(v_term[0]), bool(v_trunc[0])) == (term, trunc), step
        if trunc:
            break
    assert step == truncated_after and trunc
    venv.close()


def test_disabled_autoreset_is_refused_clearly():
    for mode in (AutoresetMode.DISABLED, "Disabled"):
        with pytest.raises(ValueError, match=r"autoreset_mode = DISABLED is not supported: allowed NEXT_STEP or "
                                             r"SAME_STEP"):
            AccelerationVectorEnv(num_envs=2, autoreset_mode=mode)
    with pytest.raises(ValueError, match="DISABLED"):
        gym.make_vec(DISCRETE, num_envs=2, vectorization_mode="vector_entry_point",
                     autoreset_mode=AutoresetMode.DISABLED)


def test_vector_env_bad_inputs_are_refused():
    venv = AccelerationVectorEnv(num_envs=2)
    venv.reset(seed=0)
    for bad in ([6, 0, 0], [0, 2, 0], [0, 0, -1], [0, 0, 11]):
        with pytest.raises(ValueError, match=r"outside MultiDiscrete\(\[6, 2, 11\]\)"):
            venv.step(np.array([bad, [0, 0, 0]]))
    with pytest.raises(ValueError, match=r"render_mode = 'human'.*'rgb_array'"):
        AccelerationVectorEnv(num_envs=2, render_mode="human")


@pytest.mark.parametrize("relative_gear", [False, True])
def test_native_vec_env_follows_sb3_semantics(relative_gear):
    """SB3's VecEnv contract: reset inside ``step_wait``, the last observation in ``terminal_observation``,
    ``TimeLimit.truncated`` only for a truncation, float32 rewards, done = terminated or truncated."""
    n, steps, seed = 3, 150, 21
    venv = NativeVecEnv(n, config=CFG, relative_gear=relative_gear)
    venv.seed(seed)  # SB3: sub-env i gets seed + i
    obs = venv.reset()
    # relative gears are the env's own mode: the adapter hands the actions through
    single_cfg = {**CFG, "gear_action": "relative"} if relative_gear else CFG
    singles = [gym.make(DISCRETE, config=single_cfg) for _ in range(n)]
    last = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.array(last))
    rng = np.random.default_rng(1)
    actions = discrete_actions(rng, steps, n, gear_choices=2)
    if relative_gear:  # down / hold / up: mostly hold, some up and down
        actions[..., 0] = np.select([rng.random((steps, n)) < 0.06, rng.random((steps, n)) < 0.04], [2, 0], 1)
    ends = collections.Counter()
    for t in range(steps):
        obs, rew, dones, infos = venv.step(actions[t])
        assert rew.dtype == np.float32 and dones.dtype == bool and len(infos) == n
        for i, e in enumerate(singles):
            where = f"step {t} env {i}"
            o, r, te, tr, info = e.step(actions[t, i])
            assert rew[i] == np.float32(r) and dones[i] == (te or tr), where
            if te or tr:
                np.testing.assert_array_equal(infos[i]["terminal_observation"], o, err_msg=where)
                assert infos[i]["TimeLimit.truncated"] == (tr and not te), where
                assert infos[i]["is_success"] == info["is_success"], where
                assert infos[i]["episode_time_s"] == info["time_s"], where
                ends[end_kind(info)] += 1
                o, _ = e.reset()
            else:
                assert infos[i] == {}, where
            np.testing.assert_array_equal(obs[i], o, err_msg=where)
    assert min(ends[k] for k in ("target", "stall", "time")) >= 2, ends
    venv.close()


def test_native_vec_env_with_an_empty_info_gives_sb3_what_it_needs():
    """``EnvConfig.info = "none"``: the terminal observation and the truncation flag still reach SB3."""
    venv = NativeVecEnv(2, config={**CFG, "info": "none", "random_target_speed_kmh": [60.0, 60.0]})
    venv.seed(0)
    venv.reset()
    for _ in range(100):
        venv.step_async(np.tile([1, 0, 10], (2, 1)))  # v0's absolute gear 2, full throttle: no 60 km/h in 4 s
        _, _, done, infos = venv.step_wait()
        if done.any():
            break
    assert done.all()
    assert all(set(i) == {"terminal_observation", "TimeLimit.truncated"} and i["TimeLimit.truncated"] for i in infos)
    venv.close()
