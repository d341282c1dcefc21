"""``tcenv/Acceleration-v1``: its defaults, the gear- and lock-up-action modes, one type per info value, bad actions.

v0 keeps its semantics (absolute gears, no protections, full info, ``target_time_s`` None before the
target); the vector env equals single envs bit for bit in v1 too (``test_vector.py``).
"""

import math
import re

import gymnasium as gym
import numpy as np
import pytest

import tcenv  # noqa: F401  (registers the ids)
from tcenv.config.fields import ConfigError
from tcenv.envs.actions import LOCKUP_ENGAGE, LOCKUP_HOLD, LOCKUP_RELEASE
from tcenv.envs.config import V1_DEFAULTS, V2_DEFAULTS, V3_DEFAULTS, EnvConfig
from tcenv.envs.registration import ENV_IDS, NEWEST_ENV_ID, env_version
from tcenv.envs.vector import AccelerationVectorEnv
from tcenv.sim import layout as L

V1, V1C = "tcenv/Acceleration-v1", "tcenv/AccelerationContinuous-v1"
FLAT = {"randomize": False, "scenario": {"name": "flat-0-60", "target_speed_kmh": 60.0}}


def test_ids_and_defaults():
    assert set(ENV_IDS) <= set(gym.registry) and NEWEST_ENV_ID == "tcenv/Acceleration-v6"
    # v6 changes the discrete action's shape only: no continuous twin
    assert "tcenv/AccelerationContinuous-v6" not in gym.registry and "tcenv/AccelerationContinuous-v5" in ENV_IDS
    v1 = gym.make(V1).unwrapped
    for key, value in V1_DEFAULTS.items():
        assert getattr(v1.config, key) == (tuple(value) if isinstance(value, tuple) else value), key
    assert v1.action_space == gym.spaces.MultiDiscrete([3, 2, 11])
    assert gym.make(V1C).action_space == gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    v0 = gym.make("tcenv/Acceleration-v0").unwrapped
    assert v0.config == EnvConfig() and v0.action_space == gym.spaces.MultiDiscrete([6, 2, 11])
    assert not v0.core.sim.protections and v1.core.sim.protections
    # a user's mapping overrides v1's defaults one by one
    assert gym.make(V1, config={"gear_action": "absolute"}).unwrapped.config.protections


def test_v2_is_v1_with_the_adaptive_integrator():
    v1, v2 = gym.make(V1).unwrapped, gym.make("tcenv/Acceleration-v2").unwrapped
    assert v1.config.integrator == "fixed" and v1.core.sim.integrator == "fixed"
    assert v2.config == v1.config.replace(integrator="adaptive") and v2.core.sim.integrator == "adaptive"
    assert v2.action_space == v1.action_space and v2.observation_space == v1.observation_space
    assert gym.make("tcenv/AccelerationContinuous-v2").unwrapped.core.sim.integrator == "adaptive"
    # the integrator is a setting like the others: v1's numerics in v2, v2's in v1
    assert gym.make("tcenv/Acceleration-v2", config={"integrator": "fixed"}).unwrapped.core.sim.integrator == "fixed"


def test_v3_is_v2_with_the_tractive_features_two_throttle_levels_and_target_first_draws():
    v2, v3 = gym.make("tcenv/Acceleration-v2").unwrapped, gym.make("tcenv/Acceleration-v3").unwrapped
    assert v3.config == v2.config.replace(**{k: v for k, v in V3_DEFAULTS.items() if k not in V2_DEFAULTS
                                             or V2_DEFAULTS[k] != v})
    assert (v3.config.observation_features, v3.config.throttle_levels) == ("tractive", 2)
    assert v3.config.random_target_first_probability == 0.5 and v3.core.sim.integrator == "adaptive"
    assert v3.observation_space.shape == (26,) and v2.observation_space.shape == (18,)
    assert v3.action_space == gym.spaces.MultiDiscrete([3, 2, 2])
    # the first 18 entries are v2's observation of the same state, bit for bit
    cfg = {"randomize": False, "scenario": {"grade_pct": 8.0, "target_speed_kmh": 40.0}}
    a = gym.make("tcenv/Acceleration-v3", config={**cfg, "control_period_s": v2.config.control_period_s})
    b = gym.make("tcenv/Acceleration-v2", config=cfg)
    oa, _ = a.reset(seed=0)
    ob, _ = b.reset(seed=0)
    for t in range(40):
        np.testing.assert_array_equal(oa[:18], ob, err_msg=f"step {t}")
        oa, *_ = a.step(np.array([1 if t % 15 else 2, int(t > 20), 1]))
        ob, *_ = b.step(np.array([1 if t % 15 else 2, int(t > 20), 10]))  # full throttle: level 1 of 2, 10 of 11
    # every id is registered with its own default time budget in its own control periods
    for version in range(4):
        for name in ("Acceleration", "AccelerationContinuous"):
            spec = gym.spec(f"tcenv/{name}-v{version}")
            assert spec.max_episode_steps == gym.make(spec.id).unwrapped.config.max_episode_steps, spec.id


def test_a_command_period_must_divide_the_control_period():
    with pytest.raises(ConfigError, match=r"env.command_period_s = 0.3 is out of range: allowed a whole fraction of "
                                          r"control_period_s = 0.5"):
        gym.make("tcenv/Acceleration-v3", config={"command_period_s": 0.3})
    assert EnvConfig(control_period_s=0.5, command_period_s=0.1).submissions_per_period == 5
    assert EnvConfig().submissions_per_period == 1 and EnvConfig().command_period_s is None


def test_v0_info_is_unchanged_and_v1_thin():
    v0 = gym.make("tcenv/Acceleration-v0")
    _, info0 = v0.reset(seed=0)
    assert info0["target_time_s"] is None and "energy_residual" in info0 and "engine_rpm" in info0
    v1 = gym.make(V1)
    _, info1 = v1.reset(seed=0)
    assert info1["target_time_s"] == math.inf and "energy_residual" not in info1
    for key in ("is_success", "time_s", "speed_kmh", "stalled", "rejected_shifts", "overridden_lockup",
                "reward_time", "reward_shaping"):
        assert key in info1, key
    full = gym.make(V1, config={"info": "full"})
    assert "energy_residual" in full.reset(seed=0)[1]


@pytest.mark.parametrize("env_id", [V1, V1C, "tcenv/Acceleration-v0"])
def test_every_info_value_keeps_its_type_for_the_episode(env_id):
    env = gym.make(env_id, config={"time_budget_s": 30.0})
    env.action_space.seed(1)
    seen: dict[str, set] = {}
    for ep in range(3):
        _, info = env.reset(seed=ep)
        done = False
        while not done:
            for k, v in info.items():
                seen.setdefault(k, set()).add(type(v))
            _, _, te, tr, info = env.step(env.action_space.sample())
            done = te or tr
        for k, v in info.items():
            seen.setdefault(k, set()).add(type(v))
    changing = {k: t for k, t in seen.items() if len(t) > 1}
    if env_id.endswith("v0"):
        assert changing == {"target_time_s": {type(None), float}} or not changing  # v0's documented None
    else:
        assert not changing, changing


def _target(env):
    return int(env.unwrapped.core.sim.I[0, L.I_PENDING])


def test_relative_gear_steps_from_the_target_gear():
    env = gym.make(V1, config={**FLAT, "protections": False})
    env.reset(seed=0)
    assert _target(env) == 1
    env.step(np.array([0, 0, 10]))  # down at 1st holds
    assert _target(env) == 1
    env.step(np.array([2, 0, 10]))  # up: 2nd, a shift starts
    assert _target(env) == 2
    env.step(np.array([2, 0, 10]))  # up during the shift: 3rd is queued behind it
    assert _target(env) == 3
    env.step(np.array([1, 0, 10]))  # hold
    assert _target(env) == 3
    for _ in range(10):
        env.step(np.array([2, 0, 10]))
    assert _target(env) == 6  # up at 6th holds


@pytest.mark.parametrize(("a0", "gear"), [(-1.0, 1), (-0.34, 1), (-0.33, 2), (0.0, 2), (0.33, 2), (0.34, 3),
                                          (1.0, 3)])
def test_continuous_relative_thresholds(a0, gear):
    env = gym.make(V1C, config={**FLAT, "protections": False})
    env.reset(seed=0)
    env.step(np.array([1.0, -1.0, 1.0], dtype=np.float32))  # up to 2nd
    assert _target(env) == 2
    env.step(np.array([a0, -1.0, 1.0], dtype=np.float32))
    assert _target(env) == gear


def test_action_masks_mark_what_the_simulator_refuses():
    env = AccelerationVectorEnv(num_envs=1, config={**FLAT, "scenario": {"start_speed_kmh": 8.0}}, version=1)
    env.reset(seed=0)
    masks = env.action_masks()[0]
    down, hold, up = masks[:3]
    assert hold
    assert not down  # 1st gear: down would hold
    sim = env.core.sim
    before = int(sim.I[0, L.I_REJECTED])
    env.step(np.array([[2, 0, 10]]))
    refused = int(sim.I[0, L.I_REJECTED]) > before
    assert refused == (not up), (up, refused)  # the mask says up is invalid exactly when the upshift is refused


@pytest.mark.parametrize(("env_id", "action", "words"), [
    (V1C, np.array([np.nan, 0.0, 0.0], dtype=np.float32), "NaN"),
    (V1C, np.array([0.0, np.inf, 0.0], dtype=np.float32), "infinity"),
    (V1, np.array([1.0, np.nan, 3.0]), "not integer"),
    (V1, np.array([1.0, np.inf, 3.0]), "not integer"),
    (V1, np.array([1.5, 0.0, 3.0]), "not integer"),
    (V1, np.array([3, 0, 3]), "outside MultiDiscrete([3, 2, 11])"),
    (V1, np.array([1, 0]), "allowed 3 numbers"),
    (V1C, np.array([0.0, 0.0]), "allowed 3 numbers"),
])
def test_bad_actions_are_refused_clearly(env_id, action, words):
    env = gym.make(env_id)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=re.escape(words)):
        env.step(action)
    venv = AccelerationVectorEnv(num_envs=2, version=1)
    venv.reset(seed=0)
    if action.shape == (3,) and env_id == V1:
        with pytest.raises(ValueError, match=r"integer|outside"):
            venv.step(np.stack([action, action]))


def test_env_version_reads_the_registration():
    assert [env_version(i) for i in ENV_IDS] == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6]  # v6: no continuous id
    with pytest.raises(ValueError, match="not a tcenv id"):
        env_version("CartPole-v1")


RELATIVE_LOCKUP = {**FLAT, "lockup_action": "relative"}
RELEASE, HOLD, ENGAGE = LOCKUP_RELEASE, LOCKUP_HOLD, LOCKUP_ENGAGE


def _lockup(env):
    sim = env.unwrapped.core.sim
    return int(sim.I[0, L.I_LU_CMD]), float(sim.S[0, L.S_LUF])


def test_relative_lockup_steps_from_the_latest_command():
    env = gym.make(V1, config=RELATIVE_LOCKUP)
    assert env.action_space == gym.spaces.MultiDiscrete([3, 3, 11])
    env.reset(seed=0)
    assert _lockup(env) == (0, 0.0)
    env.step(np.array([1, HOLD, 10]))  # hold of a released clutch: released
    assert _lockup(env)[0] == 0
    env.step(np.array([1, ENGAGE, 10]))
    assert _lockup(env)[0] == 1
    env.step(np.array([1, ENGAGE, 10]))  # engage of an engaged clutch: engaged
    assert _lockup(env)[0] == 1
    for _ in range(30):  # one engage and then only holds: the command stays, and the TCU closes the clutch
        env.step(np.array([1, HOLD, 10]))  # once the turbine is fast enough (the protections)
    assert _lockup(env) == (1, 1.0)
    env.step(np.array([1, RELEASE, 10]))
    assert _lockup(env)[0] == 0
    env.step(np.array([1, RELEASE, 10]))  # release of a released clutch: released
    assert _lockup(env)[0] == 0
    env.step(np.array([1, ENGAGE, 10]))
    env.reset(seed=1)  # a new episode starts released
    assert _lockup(env) == (0, 0.0)


@pytest.mark.parametrize(("a1", "command"), [(-1.0, 0), (-0.34, 0), (-0.33, 1), (0.0, 1), (0.33, 1), (0.34, 1),
                                             (1.0, 1)])
def test_continuous_relative_lockup_thresholds_from_an_engaged_clutch(a1, command):
    env = gym.make(V1C, config=RELATIVE_LOCKUP)
    env.reset(seed=0)
    env.step(np.array([0.0, 1.0, 1.0], dtype=np.float32))  # engage
    env.step(np.array([0.0, a1, 1.0], dtype=np.float32))
    assert _lockup(env)[0] == command


@pytest.mark.parametrize(("a1", "command"), [(-1.0, 0), (-0.34, 0), (0.0, 0), (0.33, 0), (0.34, 1), (1.0, 1)])
def test_continuous_relative_lockup_thresholds_from_a_released_clutch(a1, command):
    env = gym.make(V1C, config=RELATIVE_LOCKUP)
    env.reset(seed=0)
    env.step(np.array([0.0, a1, 1.0], dtype=np.float32))
    assert _lockup(env)[0] == command


def test_relative_lockup_bad_actions_and_masks():
    env = gym.make(V1, config=RELATIVE_LOCKUP)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=re.escape("outside MultiDiscrete([3, 3, 11])")):
        env.step(np.array([1, 3, 10]))
    with pytest.raises(ValueError, match=re.escape("allowed 3 numbers in MultiDiscrete([3, 3, 11])")):
        env.step(np.array([1, 2]))
    masks = env.unwrapped.action_masks()
    assert masks.shape == (3 + 3 + 11,) and masks[3:6].all()  # every lock-up action is valid
    # the absolute lock-up of v1's default still has two values
    absolute = gym.make(V1)
    absolute.reset(seed=0)
    with pytest.raises(ValueError, match=re.escape("outside MultiDiscrete([3, 2, 11])")):
        absolute.step(np.array([1, 2, 10]))
