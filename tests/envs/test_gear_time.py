"""The gear time (opt-in entry): the target gear's time left, from the configuration's ratios and tyre."""

import gymnasium as gym
import numpy as np
import pytest

from tcenv.config.fields import ConfigError
from tcenv.envs.observation import A_REF_M_S2, GEAR_TIME_OBSERVATION, V_REF_M_S, config_observation_entries

ID = "tcenv/Acceleration-v6"


def _gear_end_speeds_m_s(cfg):
    # the speed at rated engine speed in each gear, locked: from the configuration's ratios, final drive and tyre
    # and the engine's rated speed, not the env's tables
    w_rated = cfg.build().engine.omega_rated
    return np.array([w_rated * cfg.vehicle.wheel_radius_m / (i * cfg.gearbox.final_drive) for i in cfg.gearbox.ratios])


def _expected(obs, names, ends):
    v = obs[names.index("speed")] * V_REF_M_S
    gear = round(float(obs[names.index("target_gear")]) * 5 + 1)
    a = A_REF_M_S2 * max(obs[names.index("accel_converter")], obs[names.index("accel_locked")])
    left = ends[gear - 1] - v
    t = 0.0 if left <= 0 else (left / a if a > 0 else np.inf)
    return float(np.clip(t, GEAR_TIME_OBSERVATION[0].low, GEAR_TIME_OBSERVATION[0].high)), left, a


@pytest.mark.parametrize(("config", "vehicle"), [({"vehicles": None}, None),
                                                 ({"vehicles": None, "preset": "vi-heavy"}, None),
                                                 ({"vehicles": "train-mix", "random_follow_vehicle": True}, 300)])
def test_the_entry_is_the_gear_speed_left_over_the_better_steady_acceleration(config, vehicle):
    env = gym.make(ID, config={**config, "observation_gear_time": True}).unwrapped
    names = [o.name for o in config_observation_entries(env.config)]
    assert names[-1] == "gear_time" and env.observation_space.shape == (len(names),) == (34,)
    options = {"vehicle": vehicle} if vehicle is not None else {}
    obs, _ = env.reset(seed=1, options={**options, "scenario": {"target_speed_kmh": 60.0}})
    ends = _gear_end_speeds_m_s(env.vehicle if vehicle is not None else env.core.sim.config)
    seen = set()
    # full throttle, the converter working: hold each gear to its end (the entry 0), then up
    for step in range(40):
        expected, left, a = _expected(obs.astype(float), names, ends)
        assert obs[-1] == pytest.approx(expected, rel=1e-4, abs=1e-5), f"step {step}"
        seen.add("spent" if left <= 0 else "running" if a > 0 else "stuck")
        up = obs[-1] == 0.0  # the gear spent
        obs, _, terminated, truncated, _ = env.step(np.int64((2 if up else 1) * 4 + 1))
        if terminated or truncated:
            break
    assert {"spent", "running"} <= seen


def test_a_gear_that_cannot_climb_the_grade_never_runs_out():
    # 6th gear at 5 km/h on a 30 % grade: no locked force below idle, the converter's too little for the grade
    env = gym.make(ID, config={"vehicles": None, "observation_gear_time": True}).unwrapped
    obs, _ = env.reset(seed=0, options={"scenario": {"grade_pct": 30.0, "start_speed_kmh": 5.0, "start_gear": 6,
                                                     "target_speed_kmh": 20.0}})
    names = [o.name for o in config_observation_entries(env.config)]
    assert max(obs[names.index("accel_converter")], obs[names.index("accel_locked")]) <= 0.0
    assert obs[-1] == GEAR_TIME_OBSERVATION[0].high


def test_the_option_leaves_every_other_entry_and_the_run_as_they_were():
    plain, timed = (gym.make(ID, config={"vehicles": None, "observation_gear_time": g}) for g in (False, True))
    rng = np.random.default_rng(0)
    a, _ = plain.reset(seed=3)
    b, _ = timed.reset(seed=3)
    for _ in range(30):
        np.testing.assert_array_equal(a, b[:-1])
        action = np.int64(rng.integers(12))
        a, ra, ta, ua, _ = plain.step(action)
        b, rb, tb, ub, _ = timed.step(action)
        assert (ra, ta, ua) == (rb, tb, ub)
        if ta or ua:
            a, _ = plain.reset()
            b, _ = timed.reset()


def test_the_gear_time_needs_the_tractive_features():
    with pytest.raises(ConfigError, match=r"observation_gear_time.*observation_features = 'tractive'"):
        gym.make("tcenv/Acceleration-v1", config={"observation_gear_time": True})
