"""The observation table: the env docstring's table is the table, and the builders follow its scales."""

import re

import gymnasium as gym
import numpy as np
import pytest

from tcenv.config.presets import load_preset
from tcenv.envs.acceleration import AccelerationEnv
from tcenv.envs.observation import (
    CONTEXT_OBSERVATION,
    GEAR_TIME_OBSERVATION,
    LOCKUP_REACH_OBSERVATION,
    OBSERVATION,
    OBSERVATIONS,
    build_observation,
    observation_entries,
    observation_scales,
)
from tcenv.sim import layout as L


def _docstring_rows():
    rows = []
    for line in AccelerationEnv.__doc__.splitlines():
        m = re.match(r"\s*\|\s*(\d+)\s*\|(.*)\|(.*)\|(.*)\|(.*)\|\s*$", line)
        if m:
            rows.append((int(m.group(1)), *(c.strip() for c in m.groups()[1:])))
    return rows


def test_env_docstring_table_equals_the_observation_table():
    # the docstring's table is v5's: v0-v2's 18 entries, v3's 8 tractive features, v4's 6 of the context,
    # v5's lock-up reach, then the opt-in gear time
    table = observation_entries("tractive", context=True, lockup_reach=True)
    assert table[:len(OBSERVATION)] == OBSERVATION and OBSERVATIONS["basic"] == OBSERVATION
    assert table[:len(OBSERVATIONS["tractive"])] == OBSERVATIONS["tractive"]
    assert table[len(OBSERVATIONS["tractive"]):-1] == CONTEXT_OBSERVATION
    assert table[-1:] == LOCKUP_REACH_OBSERVATION
    assert observation_entries("tractive", lockup_reach=True)[-1:] == LOCKUP_REACH_OBSERVATION
    documented = observation_entries("tractive", context=True, lockup_reach=True, gear_time=True)
    assert documented == table + GEAR_TIME_OBSERVATION
    rows = _docstring_rows()
    assert [r[0] for r in rows] == list(range(len(documented)))
    for (_, desc, norm, low, high), entry in zip(rows, documented, strict=True):
        assert (desc, norm) == (entry.description, entry.normalisation)
        assert (float(low), float(high)) == (entry.low, entry.high)
    for env_id, entries in (("tcenv/Acceleration-v0", OBSERVATION), ("tcenv/Acceleration-v2", OBSERVATION),
                            ("tcenv/Acceleration-v3", OBSERVATIONS["tractive"]),
                            ("tcenv/Acceleration-v4", table[:-1]), ("tcenv/Acceleration-v5", table)):
        env = gym.make(env_id)
        assert env.observation_space.shape == (len(entries),)
        np.testing.assert_array_equal(env.observation_space.low, np.float32([o.low for o in entries]))
        np.testing.assert_array_equal(env.observation_space.high, np.float32([o.high for o in entries]))
        env.close()


def test_entries_are_their_quantities_over_their_scales():
    # a state built by hand: 36 km/h, engine 1500 rpm, turbine 900 rpm, 3rd gear, 10 % grade, 20 s of 60 s
    env = gym.make("tcenv/Acceleration-v0").unwrapped
    env.reset(seed=0, options={"scenario": {"grade_pct": 10.0, "target_speed_kmh": 50.0}})
    sim = env.core.sim
    r = sim.driveline.body.wheel_radius
    w_e, w_t = 1500 * np.pi / 30, 900 * np.pi / 30
    sim.S[0, [1, 2, 4, 0]] = [w_e, w_t, 10.0 / r, 20.0]  # S_WE, S_WT, S_WV, S_T
    sim.I[0, 0] = 3  # I_GA
    obs = build_observation(sim, observation_scales(sim.driveline.engine.omega_rated, 60.0))[0]
    by_name = dict(zip([o.name for o in OBSERVATION], obs, strict=True))
    w_rated = sim.driveline.engine.omega_rated
    assert by_name["speed"] == pytest.approx(10.0 / 30.0, rel=1e-6)
    assert by_name["engine_speed"] == pytest.approx(w_e / w_rated, rel=1e-6)
    assert by_name["speed_ratio"] == pytest.approx(0.6, rel=1e-6)
    assert by_name["gear"] == pytest.approx(2 / 5, rel=1e-6)
    assert by_name["grade"] == pytest.approx(0.10, rel=1e-6)
    assert by_name["time"] == pytest.approx(20.0 / 60.0, rel=1e-6)
    assert by_name["speed_to_target"] == pytest.approx(36.0 / 50.0, rel=1e-6)
    np.testing.assert_array_equal(obs, env.core.observation_one())  # the scalar builder, bit for bit


def _top_gear_speed_m_s(cfg):
    # from the configuration's ratios and tyre and the engine's rated speed (a preset of a torque curve gives
    # no rated speed of its own: it is the curve's), not the env's tables
    return (cfg.build().engine.omega_rated * cfg.vehicle.wheel_radius_m
            / (cfg.gearbox.ratios[-1] * cfg.gearbox.final_drive))


@pytest.mark.parametrize("vehicle", [3, 300])  # a member of train (10-20 t) and one of train-wide (to 126 t)
def test_the_vehicle_speed_scale_divides_the_speeds_by_the_vehicles_top_gear_speed(vehicle):
    base = {"vehicles": "train-mix", "random_follow_vehicle": True}
    envs = {s: gym.make("tcenv/Acceleration-v6", config={**base, "observation_speed_scale": s}).unwrapped
            for s in ("fixed", "vehicle")}
    table = observation_entries("tractive", context=True, lockup_reach=True)
    names = [o.name for o in table]
    speeds = [names.index(n) for n in ("speed", "target_speed", "gear_speed", "gear_speed_up")]
    space = envs["fixed"].action_space
    space.seed(vehicle)
    actions = [space.sample() for _ in range(6)]
    obs = {}
    for s, env in envs.items():
        rows = [env.reset(seed=vehicle, options={"vehicle": vehicle})[0]]
        rows += [env.step(a)[0] for a in actions]
        obs[s] = np.array(rows)
    top = _top_gear_speed_m_s(envs["vehicle"].vehicle)
    assert envs["vehicle"].vehicle.name == envs["fixed"].vehicle.name
    # within the bounds (0..2, the gear speeds 0..3) both are the speeds over their scales
    fixed, own = obs["fixed"][:, speeds].astype(float), obs["vehicle"][:, speeds].astype(float)
    assert (own > 0).any()
    np.testing.assert_allclose(own, np.minimum(fixed * 30.0 / top, [2.0, 2.0, 3.0, 3.0]), rtol=1e-5, atol=1e-7)
    others = [k for k in range(len(names)) if k not in speeds]
    np.testing.assert_allclose(obs["vehicle"][:, others], obs["fixed"][:, others], rtol=1e-5, atol=1e-7)
    if vehicle == 300:  # a hauler: its top gear ends far below 30 m/s
        assert top < 15.0


def test_a_policy_observes_with_its_envs_speed_scale():
    from agents.rl.ppo import PPOPolicy

    cfg = {"preset": "vi-heavy", "vehicles": None, "observation_speed_scale": "vehicle"}
    env = gym.make("tcenv/Acceleration-v6", config=cfg).unwrapped
    env.reset(seed=0, options={"scenario": {"target_speed_kmh": 12.0}})
    hold_open_full = (1 * 2 + 0) * 2 + 1  # v6's joint index (gear * C + lock-up) * K + throttle: hold, open, full
    for _ in range(4):
        env.step(hold_open_full)
    policy = PPOPolicy.from_model(None, None, env.config)
    policy.reset(env.core.sim)
    np.testing.assert_array_equal(policy.observe(env.core.sim)[0], env.core.observation_one())
    speed = [o.name for o in OBSERVATION].index("speed")
    v = env.core.sim.S[0, L.S_WV] * env.core.sim.P[L.P_R]
    assert v > 0.5
    assert env.core.observation_one()[speed] == pytest.approx(v / _top_gear_speed_m_s(load_preset("vi-heavy")),
                                                              rel=1e-5)


def test_an_unknown_speed_scale_names_the_key_and_the_choices():
    from tcenv.config.fields import ConfigError

    with pytest.raises(ConfigError, match=r"observation_speed_scale.*'fixed'.*'vehicle'"):
        gym.make("tcenv/Acceleration-v6", config={"observation_speed_scale": "own"})
