"""Behaviour of the acceleration environment: rewards, scenarios, masks, rendering, configuration."""

import gymnasium as gym
import numpy as np
import pytest

import tcenv  # noqa: F401
from agents.baselines.paper import PaperPolicy
from tcenv.config import ConfigError
from tcenv.config.scenario import Scenario
from tcenv.sim.run import accelerate
from tcenv.units import M_S_TO_KMH


def paper_actions(env):
    """Drive the env with the paper schedule decoded from the env's own simulator."""
    policy = PaperPolicy()
    sim = env.unwrapped.core.sim
    policy.reset(sim)
    k = env.unwrapped.config.throttle_levels
    while True:
        g, lu, thr = policy.act(sim.readout())[0]
        yield np.array([int(g) - 1, int(lu), round(thr * (k - 1))])


def paper_episode(config=None):
    """(return, last info, env) of one episode driven by the paper schedule."""
    env = gym.make("tcenv/Acceleration-v0", config=config)
    env.reset(seed=0)
    total = 0.0
    for a in paper_actions(env):
        _, r, term, trunc, info = env.step(a)
        total += r
        if term or trunc:
            return total, info, env
    raise AssertionError("unreachable")


def test_return_is_minus_the_acceleration_time():
    total, info, _ = paper_episode()
    assert info["is_success"]
    ref = accelerate(PaperPolicy(), Scenario(name="flat-0-60", target_speed_kmh=60.0))
    assert -total == pytest.approx(ref.target_time[0], abs=1e-9)
    assert info["target_time_s"] == pytest.approx(-total, abs=1e-9)


def test_stall_returns_the_whole_budget():
    env = gym.make("tcenv/Acceleration-v0")
    env.reset(seed=0)
    total, steps = 0.0, 0
    while True:
        _, r, term, trunc, info = env.step(np.array([0, 1, 3]))  # lock-up at standstill
        total += r
        steps += 1
        if term or trunc:
            break
    assert info["stalled"] and term
    assert total == pytest.approx(-env.unwrapped.config.time_budget_s, abs=1e-9)
    assert info["reward_stall"] < 0


def test_truncation_after_the_time_budget():
    env = gym.make("tcenv/Acceleration-v0", config={"time_budget_s": 2.0})
    env.reset(seed=0)
    steps = 0
    for _ in range(40):
        _, _, term, trunc, _ = env.step(np.array([0, 0, 0]))  # idling never reaches the target
        steps += 1
        if term or trunc:
            break
    assert trunc and not term and steps == 20


def test_shaping_telescopes_and_keeps_the_ordering():
    plain, _, _ = paper_episode({"shaping": False})
    shaped, _, env = paper_episode({"shaping": True})
    # gamma = 1 and Phi = 0 at the end: the shaping adds -Phi(s0) = +(v_target - v0)/a_ref
    assert shaped - plain == pytest.approx(60.0 / M_S_TO_KMH / env.unwrapped.config.shaping_accel_m_s2, abs=1e-9)


def test_reset_options_pick_a_scenario_and_keep_spaces():
    env = gym.make("tcenv/Acceleration-v0")
    spaces = (env.observation_space, env.action_space)
    obs, info = env.reset(options={"scenario": {"name": "hill", "grade_pct": 20.0, "target_speed_kmh": 12.0}})
    assert info["scenario"] == "hill" and obs[10] == pytest.approx(0.2)
    assert (env.observation_space, env.action_space) == spaces
    with pytest.raises(ConfigError, match="grade_pc"):
        env.reset(options={"scenario": {"grade_pc": 5}})
    env2 = gym.make("tcenv/Acceleration-v0", config={"suite": "hills"})
    _, info = env2.reset(seed=0, options={"scenario": "grade30-0-11"})
    assert info["scenario"] == "grade30-0-11"


def test_random_targets_are_reachable():
    """Every drawn target lies below 95 % of that vehicle's highest steady speed on the drawn grade and
    soil (checked with slope_speed, the analysis that solves it for one vehicle), above start + 10 km/h."""
    from tcenv.analysis.tractive import slope_speed
    from tcenv.units import grade_percent_to_angle

    cfg = {"randomize": True, "random_grade_pct": [0.0, 25.0], "random_payload_kg": [0.0, 8000.0],
           "random_start_speed_kmh": [0.0, 30.0], "random_target_speed_kmh": [12.0, 80.0],
           "random_standing_start_probability": 0.5}
    env = gym.make("tcenv/Acceleration-v0", config=cfg)
    core = env.unwrapped.core
    d = core.sim.driveline
    rng = np.random.default_rng(1)
    drawn = [core.pick_scenario(rng, None) for _ in range(60)]
    for sc in drawn[:12]:
        soil = d.soil(sc.soil)
        top = slope_speed(d.with_mass(d.body.mass + sc.payload_kg), float(grade_percent_to_angle(sc.grade_pct)),
                          soil.rolling_coefficient, soil.adhesion).v * M_S_TO_KMH
        assert sc.start_speed_kmh + 10.0 - 1e-9 <= sc.target_speed_kmh <= 0.95 * top + 1e-6
    standing = np.mean([sc.start_speed_kmh == 0.0 for sc in drawn])
    assert 0.3 < standing < 0.7
    with pytest.raises(ConfigError, match="no target the vehicle can reach"):
        gym.make("tcenv/Acceleration-v0", config={**cfg, "random_grade_pct": [90.0, 100.0]}).reset(seed=0)


def test_config_errors_are_clear():
    with pytest.raises(ConfigError, match=r"unknown key 'env\.throttle_level'; did you mean 'throttle_levels'"):
        gym.make("tcenv/Acceleration-v0", config={"throttle_level": 5})
    with pytest.raises(ConfigError, match=r"env\.throttle_levels = 1 is out of range"):
        gym.make("tcenv/Acceleration-v0", config={"throttle_levels": 1})
    with pytest.raises(ConfigError, match="soil"):
        gym.make("tcenv/Acceleration-v0", config={"random_soils": ["mud"]})
    env = gym.make("tcenv/Acceleration-v0", preset="fmtv")
    assert env.unwrapped.config.preset == "fmtv"


def test_action_masks_forbid_overspeeding_downshifts():
    env = gym.make("tcenv/Acceleration-v0")
    env.reset(options={"scenario": Scenario(start_speed_kmh=80.0, start_gear=5, target_speed_kmh=95.0)})
    mask = env.unwrapped.action_masks()
    assert mask.shape == (6 + 2 + 11,) and mask.dtype == bool
    assert not mask[0] and mask[4] and mask[5]  # 1st gear at 80 km/h would over-speed; 5th and 6th fine
    assert mask[6:].all()
    env.reset(seed=0)
    assert env.unwrapped.action_masks()[:6].all()  # at rest every gear is allowed


def test_continuous_decoding():
    env = gym.make("tcenv/AccelerationContinuous-v0")
    core = env.unwrapped.core
    cmd = core.decode(np.array([[-1.0, -0.5, -1.0], [1.0, 0.5, 1.0], [0.0, 0.01, 0.0]]))
    np.testing.assert_array_equal(cmd[:, 0], [1, 6, 4])
    np.testing.assert_array_equal(cmd[:, 1], [0, 1, 1])
    np.testing.assert_allclose(cmd[:, 2], [0.0, 1.0, 0.5])


def test_render_rgb_array():
    env = gym.make("tcenv/Acceleration-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([0, 0, 10]))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 5  # something is drawn
