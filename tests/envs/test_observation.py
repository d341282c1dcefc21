"""The observation table: the env docstring's table is the table, and the builders follow its scales."""

import re

import gymnasium as gym
import numpy as np
import pytest

from tcenv.envs.acceleration import AccelerationEnv
from tcenv.envs.observation import (
    CONTEXT_OBSERVATION,
    LOCKUP_REACH_OBSERVATION,
    OBSERVATION,
    OBSERVATIONS,
    build_observation,
    observation_entries,
    observation_scales,
)


def _docstring_rows():
    rows = []
    for line in AccelerationEnv.__doc__.splitlines():
        m = re.match(r"\s*\|\s*(\d+)\s*\|(.*)\|(.*)\|(.*)\|(.*)\|\s*$", line)
        if m:
            rows.append((int(m.group(1)), *(c.strip() for c in m.groups()[1:])))
    return rows


def test_env_docstring_table_equals_the_observation_table():
    # the docstring's table is v5's: v0-v2's 18 entries, v3's 8 tractive features, v4's 6 of the context, then
    # v5's lock-up reach
    table = observation_entries("tractive", context=True, lockup_reach=True)
    assert table[:len(OBSERVATION)] == OBSERVATION and OBSERVATIONS["basic"] == OBSERVATION
    assert table[:len(OBSERVATIONS["tractive"])] == OBSERVATIONS["tractive"]
    assert table[len(OBSERVATIONS["tractive"]):-1] == CONTEXT_OBSERVATION
    assert table[-1:] == LOCKUP_REACH_OBSERVATION
    assert observation_entries("tractive", lockup_reach=True)[-1:] == LOCKUP_REACH_OBSERVATION
    rows = _docstring_rows()
    assert [r[0] for r in rows] == list(range(len(table)))
    for (_, desc, norm, low, high), entry in zip(rows, table, strict=True):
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
