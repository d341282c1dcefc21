"""The opt-in options ``shaping_potential = "envelope"`` and ``random_target_first_probability`` on v1.

The terms are checked against their definition: each step's shaping is ``T(v) - T(v')`` from the
episode's table (``tcenv.analysis.time_to_go``, tested against the tractive curves there), the terms
telescope to ``T(v0)`` over an episode, and the return is ``-(t_target - T(v0))``. The vector env equals
single envs bit for bit with both options too (``test_vector.py``).
"""

import math

import gymnasium as gym
import numpy as np
import pytest

import tcenv  # noqa: F401  (registers the ids)
from tcenv.analysis.time_to_go import EnvelopeTimeToGo
from tcenv.config.scenario import Scenario
from tcenv.envs.config import EnvConfig
from tcenv.units import KMH_TO_M_S, grade_percent_to_angle

V1, V1C = "tcenv/Acceleration-v1", "tcenv/AccelerationContinuous-v1"
#: both options, as docs/results.md's 0.7.0 ablation ran them
OPTIONS = {"shaping_potential": "envelope", "random_target_first_probability": 0.5}
CLIMB = Scenario(name="grade10-0-30", grade_pct=10.0, target_speed_kmh=30.0)


def test_the_options_are_off_by_default_and_change_nothing_else():
    for env_id in ("tcenv/Acceleration-v0", V1, V1C):
        c = gym.make(env_id).unwrapped.config
        assert c.shaping_potential == "speed" and c.random_target_first_probability == 0.0
    on = gym.make(V1, config=OPTIONS).unwrapped
    assert on.config == gym.make(V1).unwrapped.config.replace(**OPTIONS)
    for key, bad in (("shaping_potential", "time"), ("random_target_first_probability", 1.5)):
        with pytest.raises(ValueError, match=key):
            EnvConfig.from_mapping({key: bad})


def _table_of(env, scenario):
    d = env.unwrapped.core.sim.driveline
    soil = d.soil(scenario.soil)
    return EnvelopeTimeToGo(d).tables(np.array([d.body.mass + scenario.payload_kg]),
                                      np.array([float(grade_percent_to_angle(scenario.grade_pct))]),
                                      np.array([soil.rolling_coefficient]), np.array([soil.adhesion]),
                                      np.array([scenario.target_speed_kmh * KMH_TO_M_S]))[0]


def _schedule(obs, continuous, full_throttle_level=10):
    """Full throttle; up near rated engine speed, lock-up above speed ratio 0.85 (observation 1 and 3)."""
    up, lock = obs[1] > 0.95, obs[3] > 0.85
    if continuous:
        return np.array([1.0 if up else 0.0, 1.0 if lock else -1.0, 1.0], dtype=np.float32)
    return np.array([2 if up else 1, int(lock), full_throttle_level])


@pytest.mark.parametrize("env_id", [V1, V1C])
def test_shaping_is_the_time_lost_against_the_envelope_and_telescopes(env_id):
    env = gym.make(env_id, config=OPTIONS)
    obs, info = env.reset(seed=0, options={"scenario": CLIMB})
    table = _table_of(env, CLIMB)
    v_t = CLIMB.target_speed_kmh * KMH_TO_M_S
    grid = np.linspace(0.0, v_t, table.size)
    prev_t = float(np.interp(info["speed_kmh"] * KMH_TO_M_S, grid, table))
    total, shaping, steps = 0.0, 0.0, 0
    done = False
    while not done:
        obs, r, te, tr, info = env.step(_schedule(obs, env_id == V1C))
        done = te or tr
        t_go = 0.0 if te else float(np.interp(info["speed_kmh"] * KMH_TO_M_S, grid, table))
        # T is linear between the table's points, as np.interp is
        assert info["reward_shaping"] == pytest.approx(prev_t - t_go, abs=1e-9)
        assert r == pytest.approx(info["reward_time"] + info["reward_shaping"], abs=1e-12)
        prev_t, total, shaping, steps = t_go, total + r, shaping + info["reward_shaping"], steps + 1
    assert info["is_success"] and steps > 50
    # the terms sum to T(v0): the return is minus the acceleration time plus the scenario's constant
    assert shaping == pytest.approx(table[0], abs=1e-9)
    assert total == pytest.approx(-(info["target_time_s"] - table[0]), abs=1e-9)
    # the envelope's time is a lower bound here: shifts interrupt the torque, the engine must speed up
    assert 0.0 < table[0] < info["target_time_s"]


def test_rolling_start_and_random_episodes_start_from_their_own_speed():
    env = gym.make(V1, config=OPTIONS)
    rolling = Scenario(name="rolling-20-60", start_speed_kmh=20.0, start_gear=2, target_speed_kmh=60.0)
    env.reset(seed=0, options={"scenario": rolling})
    core = env.unwrapped.core
    table = _table_of(env, rolling)
    expected = np.interp(20.0 * KMH_TO_M_S, np.linspace(0.0, 60.0 * KMH_TO_M_S, table.size), table)
    assert -core.prev_phi[0] == pytest.approx(expected, rel=1e-9) and 0.0 < expected < table[0]
    # a random episode's potential comes from its own drawn conditions
    for seed in range(3):
        env.reset(seed=seed)
        sc = env.unwrapped.scenario
        v_t = sc.target_speed_kmh * KMH_TO_M_S
        tab = _table_of(env, sc)
        phi0 = np.interp(sc.start_speed_kmh * KMH_TO_M_S, np.linspace(0.0, v_t, tab.size), tab)
        assert -core.prev_phi[0] == pytest.approx(phi0, rel=1e-9) and math.isfinite(phi0)


def test_random_scenarios_cover_the_targets_and_every_one_is_reachable():
    """Drawn target first, half the draws stay in v1's ranges, each target below 95 % of its conditions' top
    speed; more high targets."""
    targets = {}
    for name, config in (("v1", {}), ("options", OPTIONS)):
        env = gym.make(V1, config=config).unwrapped
        c, core = env.config, env.unwrapped.core
        rng = np.random.default_rng(7)
        drawn = [core.pick_scenario(rng, None) for _ in range(400)]
        for s in drawn:
            assert c.random_grade_pct[0] <= s.grade_pct <= c.random_grade_pct[1] and s.soil in c.random_soils
            assert c.random_payload_kg[0] <= s.payload_kg <= c.random_payload_kg[1]
            assert s.start_speed_kmh == 0.0 or s.start_speed_kmh <= s.target_speed_kmh - 10.0
            assert c.random_target_speed_kmh[0] <= s.target_speed_kmh <= c.random_target_speed_kmh[1]
            top = core._top_speed_kmh(s.grade_pct, s.soil, s.payload_kg)  # TopSpeed: not the draw's SteepestGrade
            assert s.target_speed_kmh <= 0.95 * top * (1 + 1e-6), s
        targets[name] = np.array([s.target_speed_kmh for s in drawn])
    v1_high, options_high = (float(np.mean(t >= 50.0)) for t in targets.values())
    # v1: 3.5 % of 2000 draws above 50 km/h; with half drawn target first 19 % (docs/results.md)
    assert v1_high < 0.08 and 0.12 < options_high < 0.3


@pytest.mark.parametrize(("env_id", "options"), [(V1, {}), (V1C, OPTIONS), ("tcenv/Acceleration-v3", {})])
def test_the_envelope_reward_scale_divides_each_episode_by_its_envelope_time(env_id, options):
    # v1's speed potential and its own tables; v1 continuous with the envelope potential; v3, whose tractive
    # features hold the tables
    rolling = Scenario(name="rolling-10-40", grade_pct=4.0, start_speed_kmh=10.0, start_gear=2,
                       target_speed_kmh=40.0)
    continuous = env_id == V1C
    full = 1 if "v3" in env_id else 10  # v3's two throttle levels: full throttle is level 1
    for scenario in (CLIMB, rolling):
        base = gym.make(env_id, config=options)
        scaled = gym.make(env_id, config={**options, "reward_scale": "envelope"})
        runs = []
        for env in (base, scaled):
            obs, info = env.reset(seed=0, options={"scenario": scenario})
            rewards, terms, done = [], [], False
            while not done:
                obs, r, te, tr, info = env.step(_schedule(obs, continuous, full))
                rewards.append(r)
                terms.append((info["reward_time"], info["reward_stall"], info["reward_shaping"]))
                done = te or tr
            runs.append((np.array(rewards), np.array(terms), info))
        (r_s, t_s, info_s), (r_e, t_e, info_e) = runs
        assert info_s["is_success"] and info_e["target_time_s"] == info_s["target_time_s"]  # the same drive
        # the unit: the envelope's time from the start speed to the target, from a table built here
        table = _table_of(base, scenario)
        v_t = scenario.target_speed_kmh * KMH_TO_M_S
        t_env = float(np.interp(scenario.start_speed_kmh * KMH_TO_M_S, np.linspace(0.0, v_t, table.size), table))
        assert 0.5 < t_env < info_s["target_time_s"]
        np.testing.assert_allclose(r_e, r_s / t_env, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(t_e, t_s / t_env, rtol=1e-9, atol=1e-12)
        # the time terms sum to minus the acceleration time in envelope times
        assert t_e[:, 0].sum() == pytest.approx(-info_e["target_time_s"] / t_env, rel=1e-9)
        if options:  # the envelope potential telescopes to T(v0): the return is 1 - t / T(v0)
            assert r_e.sum() == pytest.approx(1.0 - info_e["target_time_s"] / t_env, rel=1e-9)


def test_the_envelope_reward_scale_is_opt_in_and_names_its_choices():
    for env_id in ("tcenv/Acceleration-v0", V1, "tcenv/Acceleration-v6"):
        assert gym.make(env_id).unwrapped.config.reward_scale == "seconds"
    with pytest.raises(ValueError, match=r"reward_scale.*'seconds'.*'envelope'"):
        EnvConfig.from_mapping({"reward_scale": "relative"})


def test_the_envelope_reward_scale_follows_each_fleet_vehicle():
    # v6 drives one of the train set's vehicles per episode: the unit is that vehicle's envelope time
    scenario = Scenario(name="grade8-0-20", grade_pct=8.0, target_speed_kmh=20.0)
    hold_open_full = (1 * 2 + 0) * 2 + 1  # v6's joint index (gear * C + lock-up) * K + throttle: hold, open, full
    for vehicle in (3, 200):
        rewards = {}
        for scale in ("seconds", "envelope"):
            env = gym.make("tcenv/Acceleration-v6", config={"reward_scale": scale})
            env.reset(seed=0, options={"vehicle": vehicle, "scenario": scenario})
            rewards[scale] = np.array([env.step(hold_open_full)[1] for _ in range(6)])
        t_env = float(_table_of(env, scenario)[0])  # this episode's vehicle's driveline, at rest
        assert t_env > 0.5
        np.testing.assert_allclose(rewards["envelope"], rewards["seconds"] / t_env, rtol=1e-9, atol=1e-12)
