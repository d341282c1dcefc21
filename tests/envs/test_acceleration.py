"""Behaviour of the acceleration environment: rewards, scenarios, masks, rendering, configuration."""

import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import tcenv  # noqa: F401
from agents.baselines.paper import PaperPolicy
from agents.registry import make_policy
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


# wide random ranges: grades to 40 % (above about 33 % no target 10 km/h above the start is reachable, so
# those draws are drawn again), soft soil, payloads to 8 t, rolling and standing starts, targets to 80 km/h
WIDE = {"randomize": True, "random_grade_pct": [0.0, 40.0], "random_soils": ["road", "soft"],
        "random_payload_kg": [0.0, 8000.0], "random_start_speed_kmh": [0.0, 30.0],
        "random_target_speed_kmh": [10.0, 80.0], "random_standing_start_probability": 0.5}


def drawn_scenarios(config, seed, n):
    """The scenarios of ``n`` episodes of one env seeded ``seed`` at the first reset."""
    env = gym.make("tcenv/Acceleration-v0", config=config)
    out = []
    for k in range(n):
        env.reset(seed=seed if k == 0 else None)
        out.append(env.unwrapped.scenario)
    return out


def test_random_targets_are_reached_in_simulation():
    """Every drawn target is reached, within the budget, by a simulated run of the tractive-envelope policy, and
    lies below 95 % of the top speed that a long simulated full-throttle run of the drawn conditions attains.

    The simulator, not the steady-state analysis that the draw uses, shows both. The budget is 180 s: the 95 %
    fraction bounds the top speed, not the time, and a few targets close to it need more than the default 60 s.
    """
    budget = 180.0
    drawn = drawn_scenarios({**WIDE, "time_budget_s": budget}, seed=1, n=20)
    # the draws cover the hard corners of the ranges
    assert max(sc.grade_pct for sc in drawn) > 20.0
    assert any(sc.soil == "soft" for sc in drawn) and any(sc.soil == "road" for sc in drawn)
    assert any(sc.payload_kg > 5000.0 for sc in drawn)
    assert any(sc.start_speed_kmh > 0.0 for sc in drawn) and any(sc.start_speed_kmh == 0.0 for sc in drawn)
    for sc in drawn:
        assert sc.time_limit_s == budget
        assert sc.target_speed_kmh >= sc.start_speed_kmh + 10.0
    res = accelerate(make_policy("tractive-envelope"), drawn)
    assert res.end_reason == ["target"] * len(drawn), [
        (sc.grade_pct, sc.soil, sc.payload_kg, sc.target_speed_kmh) for sc, r in zip(drawn, res.end_reason, strict=True)
        if r != "target"]
    assert np.all(res.target_time <= budget)
    # the top speed: 120 s at full throttle towards an unreachable target settles within 0.2 % of it
    flat_out = [Scenario(grade_pct=sc.grade_pct, soil=sc.soil, payload_kg=sc.payload_kg, target_speed_kmh=199.0,
                         time_limit_s=120.0) for sc in drawn]
    top_kmh = accelerate(make_policy("tractive-envelope"), flat_out).trace["speed"].max(axis=0) * M_S_TO_KMH
    targets = np.array([sc.target_speed_kmh for sc in drawn])
    assert np.all(targets <= 0.95 * top_kmh * 1.002), targets / top_kmh
    assert np.max(targets / top_kmh) > 0.9  # some targets are close to the bound


def test_random_draws_follow_the_configured_ranges():
    """The ``random_*`` ranges of ``EnvConfig``: uniform grade, payload and start speed within them, soils from
    the list, target at least 10 km/h above the start and below the range's top, half the starts at rest."""
    drawn = drawn_scenarios(WIDE, seed=2, n=80)
    for sc in drawn:
        assert 0.0 <= sc.grade_pct <= 40.0 and sc.soil in ("road", "soft") and 0.0 <= sc.payload_kg <= 8000.0
        assert 0.0 <= sc.start_speed_kmh <= 30.0
        assert sc.start_speed_kmh + 10.0 <= sc.target_speed_kmh <= 80.0
        assert (sc.start_gear == 1) if sc.start_speed_kmh == 0.0 else (1 <= sc.start_gear <= 6)
    standing = sum(sc.start_speed_kmh == 0.0 for sc in drawn)
    assert 25 <= standing <= 55  # binomial(80, 0.5): mean 40, sd 4.5; the range is +-3.3 sd
    assert len({sc.grade_pct for sc in drawn}) == len(drawn)  # a continuous draw, fresh each episode
    with pytest.raises(ConfigError, match="no target the vehicle can reach"):
        gym.make("tcenv/Acceleration-v0", config={**WIDE, "random_grade_pct": [90.0, 100.0]}).reset(seed=0)


#: flat road, standing starts, targets 12-48 km/h, all below paper-14t's top speed: only the target's own draw acts
FLAT_TARGETS = {"randomize": True, "random_grade_pct": [0.0, 0.0], "random_soils": ["road"],
                "random_payload_kg": [0.0, 0.0], "random_target_speed_kmh": [12.0, 48.0]}


@pytest.mark.parametrize("first", [0.0, 1.0])
def test_log_uniform_targets_weigh_each_doubling_alike(first):
    """``random_target_distribution = "log-uniform"``: 12-24 and 24-48 km/h are drawn equally often (uniform: one
    third and two thirds), in both draws (target first or grade first), and every target stays in its range."""
    base = {**FLAT_TARGETS, "random_target_first_probability": first}
    n = 300
    for dist, low_share in (("uniform", 1 / 3), ("log-uniform", 1 / 2)):
        targets = np.array([sc.target_speed_kmh for sc in
                            drawn_scenarios({**base, "random_target_distribution": dist}, seed=3, n=n)])
        assert np.all((12.0 <= targets) & (targets <= 48.0))
        share = np.mean(targets < 24.0)
        sd = np.sqrt(low_share * (1 - low_share) / n)  # binomial: 0.027-0.029
        assert abs(share - low_share) < 4 * sd, (dist, share)
        if dist == "log-uniform":  # the logarithm uniform: its quartiles at 12 * 4^(k/4)
            np.testing.assert_allclose(np.quantile(targets, [0.25, 0.5, 0.75]), 12.0 * 4.0 ** np.array(
                [0.25, 0.5, 0.75]), rtol=0.08)
    # "uniform" is every version's draw: naming it changes no scenario
    assert _as_json(drawn_scenarios({**WIDE, "random_target_distribution": "uniform"}, seed=5, n=6)) == _as_json(
        drawn_scenarios(WIDE, seed=5, n=6))
    with pytest.raises(ConfigError, match=r"env\.random_target_distribution"):
        gym.make("tcenv/Acceleration-v0", config={"random_target_distribution": "log"})


def _as_json(scenarios):
    return json.dumps([sc.to_mapping() for sc in scenarios])


SEED_7_IN_A_FRESH_PROCESS = f"""
import json
import gymnasium as gym
import tcenv
env = gym.make("tcenv/Acceleration-v0", config={WIDE!r})
out = []
for k in range(6):
    env.reset(seed=7 if k == 0 else None)
    out.append(env.unwrapped.scenario.to_mapping())
print(json.dumps(out))
"""


def test_same_seed_same_scenarios_in_this_and_other_processes():
    here = _as_json(drawn_scenarios(WIDE, seed=7, n=6))
    assert here == _as_json(drawn_scenarios(WIDE, seed=7, n=6))
    root = Path(__file__).resolve().parents[2]
    # string hashing differs between the two processes: set(["road", "soft"]) iterates in the other order in
    # each, so one of them differs from this process too
    for hash_seed in ("0", "2"):
        out = subprocess.run([sys.executable, "-c", SEED_7_IN_A_FRESH_PROCESS], cwd=root, capture_output=True,
                             text=True, check=True, timeout=120,
                             env={**os.environ, "PYTHONHASHSEED": hash_seed}).stdout
        assert out.strip() == here  # floats printed by json round-trip exactly: bit for bit
    other = drawn_scenarios(WIDE, seed=8, n=6)
    mine = drawn_scenarios(WIDE, seed=7, n=6)
    for a, b in zip(mine, other, strict=True):
        assert a.grade_pct != b.grade_pct and a.payload_kg != b.payload_kg and a.target_speed_kmh != b.target_speed_kmh
    # an unseeded reset continues the generator: the episodes of one env differ from each other
    assert len({sc.target_speed_kmh for sc in mine}) == len(mine)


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


@pytest.mark.parametrize("bad", [[6, 0, 0], [-1, 0, 0], [0, 2, 0], [0, 0, -1], [0, 0, 11]])
def test_actions_outside_the_discrete_space_are_refused(bad):
    env = gym.make("tcenv/Acceleration-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"outside MultiDiscrete\(\[6, 2, 11\]\)"):
        env.step(np.array(bad))
    _, _, _, _, info = env.step(np.array([5, 0, 10]))  # the refused action did not advance the env
    assert info["time_s"] == pytest.approx(0.1, abs=1e-12) and info["throttle"] == 1.0
    coarse = gym.make("tcenv/Acceleration-v0", config={"throttle_levels": 5})
    coarse.reset(seed=0)
    with pytest.raises(ValueError, match=r"outside MultiDiscrete\(\[6, 2, 5\]\)"):
        coarse.step(np.array([0, 0, 5]))
    assert coarse.step(np.array([0, 0, 3]))[4]["throttle"] == 0.75  # level 3 of 0..4


def test_continuous_actions_outside_the_box_act_as_the_nearest_box_point():
    """The docstring's decoding (gear from a0 in six equal bins, lock-up when a1 > 0, throttle (a2 + 1)/2) of
    the action clipped to Box(-1, 1): beyond the box the command is the one at the box's edge."""
    env = gym.make("tcenv/AccelerationContinuous-v0")
    env.reset(seed=0)
    obs, _, _, _, info = env.step(np.array([5.0, 3.0, 9.0], dtype=np.float32))
    assert (obs[5], obs[7], info["throttle"]) == (1.0, 1.0, 1.0)  # target gear 6 = (6 - 1)/5, lock-up, full
    env.reset(seed=0)
    obs, _, _, _, info = env.step(np.array([-7.0, -2.0, -4.0], dtype=np.float32))
    assert (obs[5], obs[7], info["throttle"]) == (0.0, 0.0, 0.0)  # 1st gear, released, no throttle
    # a trajectory of out-of-box actions is, bit for bit, the one of the clipped actions
    rng = np.random.default_rng(3)
    actions = rng.uniform(-3.0, 3.0, (60, 3)).astype(np.float32)
    actions[:, 1] = -np.abs(actions[:, 1])  # no lock-up: the run drives rather than stalls
    runs = []
    for acts in (actions, np.clip(actions, -1.0, 1.0)):
        env = gym.make("tcenv/AccelerationContinuous-v0", config={"scenario": {"target_speed_kmh": 90.0}})
        env.reset(seed=0)
        runs.append([(env.step(a)[0], env.unwrapped.core.commands[0].copy()) for a in acts])
    for (o1, c1), (o2, c2) in zip(*runs, strict=True):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(c1, c2)
    throttles = np.array([c[2] for _, c in runs[0]])
    assert throttles.min() == 0.0 and throttles.max() == 1.0  # the clip was needed at both ends


@pytest.mark.filterwarnings("ignore:.*not in the possible render_modes")  # gym.make's own warning
@pytest.mark.parametrize("mode", ["ansi", "rgb"])
def test_an_unknown_render_mode_names_the_allowed_ones(mode):
    with pytest.raises(ValueError, match=rf"render_mode = '{mode}': allowed None or one of \['rgb_array'\]"):
        gym.make("tcenv/Acceleration-v0", render_mode=mode)
    from tcenv.envs.acceleration import AccelerationContinuousEnv

    with pytest.raises(ValueError, match=r"render_mode = 'human': allowed None or one of \['rgb_array'\]"):
        AccelerationContinuousEnv(render_mode="human")  # gym.make would wrap "human" around rgb_array frames


def test_render_rgb_array():
    env = gym.make("tcenv/Acceleration-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([0, 0, 10]))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 5  # something is drawn


@pytest.mark.parametrize(("env_id", "action", "message"), [
    ("tcenv/Acceleration-v0", [np.nan, 0, 3], r"\[nan, 0\.0, 3\.0\]+ is not integer: allowed MultiDiscrete"),
    ("tcenv/Acceleration-v0", [0.7, 0, 3], r"is not integer: allowed MultiDiscrete\(\[6, 2, 11\]\), integers"),
    ("tcenv/Acceleration-v0", [np.inf, 0, 3], "is not integer"),
    ("tcenv/Acceleration-v0", [0, 0], r"action \[0, 0\]: allowed 3 numbers in MultiDiscrete"),
    ("tcenv/AccelerationContinuous-v0", [0.0, np.nan, 0.0],
     r"contains NaN or infinity: allowed Box\(-1, 1, \(3,\)\), finite"),
    ("tcenv/AccelerationContinuous-v0", [0.0, 0.0], r"allowed 3 numbers in Box"),
])
def test_bad_actions_are_refused_naming_the_action_and_the_space(env_id, action, message):
    for make in (lambda: gym.make(env_id), lambda: gym.make_vec(env_id, num_envs=2)):
        env = make()
        env.reset(seed=0)
        batch = np.array([action, action]) if hasattr(env, "num_envs") else np.array(action)
        if hasattr(env, "num_envs") and len(action) != 3:
            message_here = r"actions of shape \(2, 2\): allowed \(2, 3\)"
        else:
            message_here = message
        with pytest.raises(ValueError, match=message_here):
            env.step(batch)
        env.close()
