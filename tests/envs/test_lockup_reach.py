"""The lock-up reach entry: the speed gain of a lock-up closing on its own momentum, and its share of the gap."""

import gymnasium as gym
import numpy as np
import pytest

import tcenv  # noqa: F401  (registers the ids)
from tcenv.envs.observation import LOCKUP_REACH_OBSERVATION, observation_entries
from tcenv.physics import vehicle as veh
from tcenv.sim import layout as L

CLIMB = {"name": "climb", "grade_pct": 18.0, "payload_kg": 6000.0, "start_speed_kmh": 0.0, "start_gear": 1,
         "target_speed_kmh": 12.0}


def test_speed_gain_conserves_angular_momentum_across_the_clutch():
    # the defining condition, written out at the turbine: J_e w_e + J_out w_t = (J_e + J_out) w_f, with the
    # vehicle and its rotating parts on the turbine side J_out = m_eq,conv r^2 / i^2 and w_f = (v + dv) i / r
    j_e, j_in, j_w, r, m = 2.6, 0.3, 150.0, 0.55, 20000.0
    for i, w_e, v in ((25.128, 201.2, 2.97), (13.392, 204.0, 5.84), (4.68, 150.0, 20.0)):
        w_t = v * i / r
        m_conv = veh.equivalent_mass(m, r, j_w, j_in, j_e, i, False)
        m_lock = veh.equivalent_mass(m, r, j_w, j_in, j_e, i, True)
        dv = veh.lockup_speed_gain(j_e, w_e, w_t, i, r, m_lock)
        j_out = m_conv * r * r / (i * i)
        w_f = (v + dv) * i / r
        assert j_e * w_e + j_out * w_t == pytest.approx((j_e + j_out) * w_f, rel=1e-12)
    # no slip, no gain; the turbine ahead of the engine (overrun) gives speed to the engine
    assert veh.lockup_speed_gain(j_e, 150.0, 150.0, 4.68, r, m) == 0.0
    assert veh.lockup_speed_gain(j_e, 100.0, 150.0, 4.68, r, m) < 0.0


def _hand_share(env, added_dv_m_s=0.0):
    """The entry by hand for vehicle 0 of ``env``: ``dv = J_e i (w_e - w_t) / (r m_eq,locked)`` (+ ``added_dv_m_s``)."""
    sim, d = env.unwrapped.core.sim, env.unwrapped.core.sim.driveline
    S, I, X = sim.S[0], sim.I[0], sim.X[0]
    i = d.gearbox.overall_ratios[I[L.I_GA] - 1]
    r, j_e = d.body.wheel_radius, d.engine_node_inertia
    m_lock = X[L.X_MASS] + (d.body.wheel_inertia + (d.input_inertia + j_e) * i * i) / r ** 2
    dv = j_e * i * (S[L.S_WE] - S[L.S_WT]) / (r * m_lock) + added_dv_m_s
    gap = X[L.X_VTARGET] - S[L.S_WV] * r
    return np.clip((gap - dv) / gap, LOCKUP_REACH_OBSERVATION[0].low, LOCKUP_REACH_OBSERVATION[0].high)


def _climb_env(env_id="tcenv/Acceleration-v3", **extra):
    return gym.make(env_id, config={"observation_lockup_reach": True, "randomize": False, "scenario": CLIMB, **extra})


def test_entry_is_the_share_of_the_gap_left():
    env = _climb_env()
    obs, _ = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape == (len(observation_entries("tractive", lockup_reach=True)),)
    shares = []
    for _ in range(20):
        obs, _, terminated, truncated, _ = env.step(np.array([1, 0, 1]))  # hold 1st, converter, full throttle
        if terminated or truncated:
            break
        assert obs[-1] == pytest.approx(_hand_share(env), rel=1e-6, abs=1e-6)
        shares.append(float(obs[-1]))
    # on the converter the share falls as the gap closes and the engine keeps its slip: it crosses 0 before
    # the target (the engine's momentum alone would then carry the vehicle over the line)
    assert shares[0] > 0.5 and min(shares) < 0.0 and np.all(np.diff(shares) < 0)


def test_entry_is_one_with_the_clutch_closed():
    env = _climb_env(scenario={**CLIMB, "grade_pct": 0.0, "target_speed_kmh": 40.0})
    env.reset(seed=0)
    for _ in range(6):  # 2nd gear, locked, on the flat: engine and turbine turn together within the step
        obs, *_ = env.step(np.array([2, 1, 1]))
    sim = env.unwrapped.core.sim
    assert sim.S[0, L.S_WE] == pytest.approx(sim.S[0, L.S_WT], rel=1e-3)
    assert obs[-1] == pytest.approx(1.0, abs=0.02)


def test_closing_the_lockup_where_the_share_reaches_zero_gets_to_the_target():
    # the entry's meaning in the simulator: on the 18 % climb, close the lock-up at the first step whose
    # share is at or below 0.1; the run then reaches 12 km/h, faster than on the converter all the way
    times = {}
    for rule in ("converter", "reach"):
        env = _climb_env(time_budget_s=20.0)
        obs, _ = env.reset(seed=0)
        lock, t = 0, 0.0
        for _ in range(40):
            if rule == "reach" and obs[-1] <= 0.1:
                lock = 1
            obs, _, terminated, truncated, info = env.step(np.array([1, lock, 1]))
            t -= info["reward_time"]
            if terminated or truncated:
                break
        assert terminated
        times[rule] = t
    assert times["reach"] < times["converter"] - 0.2, times


def test_v5_is_v4_with_the_reach_last():
    # the same seed draws the same vehicles and scenarios; every entry but the last is v4's, bit for bit
    v4, v5 = gym.make("tcenv/Acceleration-v4"), gym.make("tcenv/Acceleration-v5")
    rng = np.random.default_rng(3)
    v4.action_space.seed(3)
    for episode in range(3):
        o4, _ = v4.reset(seed=episode)
        o5, _ = v5.reset(seed=episode)
        assert v4.unwrapped.vehicle == v5.unwrapped.vehicle
        for _ in range(30):
            np.testing.assert_array_equal(o5[:-1], o4)
            a = v4.action_space.sample() if rng.random() < 0.5 else np.array([2, 1, 1])
            o4, r4, t4, tr4, _ = v4.step(a)
            o5, r5, t5, tr5, _ = v5.step(a)
            assert (r4, t4, tr4) == (r5, t5, tr5)
            if t4 or tr4:
                break


#: the held-out suite's grade18-laden-0-12: 3 t of payload, where 1st gear locked still climbs
LIGHTER_CLIMB = {**CLIMB, "payload_kg": 3000.0}


@pytest.mark.parametrize("env_id", ["tcenv/Acceleration-v3", "tcenv/Acceleration-v6"])
def test_with_the_engagement_the_share_also_counts_the_locked_acceleration_over_the_engagement_time(env_id):
    # the hand calculation of the entry with lockup_reach_engagement: dv + a_locked * t_engage, a_locked the
    # observation's own tractive feature (target gear, locked; a / 5 m/s^2), t_engage the preset's; v6 has
    # the vehicle context between the two entries (on paper-14t here)
    from tcenv.config.presets import load_preset
    from tcenv.envs.observation import config_observation_entries

    extra = {"vehicles": None} if env_id.endswith("v6") else {}
    env = _climb_env(env_id, scenario=LIGHTER_CLIMB, lockup_reach_engagement=True, **extra)
    assert env.unwrapped.config.observation_context == env_id.endswith("v6")
    entries = config_observation_entries(env.unwrapped.config)
    col = [e.name for e in entries].index("accel_locked")
    t_engage = load_preset("paper-14t").clutches.lockup_engage_s
    obs, _ = env.reset(seed=0)
    seen = 0
    for _ in range(12):
        # hold 1st, converter, full throttle (v6's joint index of it: (1 * 2 + 0) * 2 + 1)
        obs, _, terminated, truncated, _ = env.step(5 if env_id.endswith("v6") else np.array([1, 0, 1]))
        if terminated or truncated:
            break
        a_locked = obs[col] * entries[col].scale
        assert obs[-1] == pytest.approx(_hand_share(env, a_locked * t_engage), rel=1e-5, abs=1e-5)
        seen += a_locked > 0.1
    assert seen >= 3  # the added term was not zero along the way


@pytest.mark.parametrize("bad", [{"observation_lockup_reach": False}, {"observation_features": "basic"}])
def test_the_engagement_needs_the_reach_and_the_tractive_features(bad):
    from tcenv.config.fields import ConfigError

    with pytest.raises(ConfigError, match="lockup_reach_engagement"):
        gym.make("tcenv/Acceleration-v3", config={"observation_lockup_reach": True, "lockup_reach_engagement": True,
                                                   **bad})


def test_closing_where_the_engaged_share_reaches_zero_reaches_the_target_sooner_than_the_momentum_alone():
    # each share's own rule on the 18 % climb, decided every 0.1 s: close the lock-up at the first step at
    # or below 0. The momentum alone says so only when the engine's inertia would carry the vehicle over
    # the line by itself, later than need be: the engine still drives while the clutch engages
    times, locked_at = {}, {}
    for engagement in (False, True):
        env = _climb_env(scenario=LIGHTER_CLIMB, control_period_s=0.1, time_budget_s=20.0,
                         lockup_reach_engagement=engagement)
        obs, _ = env.reset(seed=0)
        lock, t = 0, 0.0
        for _ in range(200):
            if not lock and obs[-1] <= 0.0:
                lock, locked_at[engagement] = 1, t
            obs, _, terminated, truncated, info = env.step(np.array([1, lock, 1]))
            t -= info["reward_time"]
            if terminated or truncated:
                break
        assert terminated
        times[engagement] = t
    assert locked_at[True] < locked_at[False] and times[True] < times[False], (locked_at, times)
