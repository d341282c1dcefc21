"""The lock-up's engage offsets (``EnvConfig.lockup_engage_offsets_s``): engaged from a time inside the period.

Checked against the simulator driven by hand at the command period (the previous lock-up command for the
offset's command periods, then the engaged one), against the env without offsets where the offset is 0,
and between the env's three faces: the single env, the vector env and a policy driven by the benchmark's
runner (``tcenv.sim.run.accelerate``), which must give a model the same episode it trained on.
"""

import gymnasium as gym
import numpy as np
import pytest
from offset_runs import assert_benchmark_replays_the_env, assert_vector_steps_as_singles

import tcenv  # noqa: F401  (registers the ids)
from tcenv.config.scenario import Scenario
from tcenv.envs.actions import factored_to_joint, joint_to_factored, lockup_delay_periods, lockup_delays
from tcenv.sim import layout as L
from tcenv.sim.simulator import Simulator

OFFSETS = [0.0, 0.1, 0.2, 0.3, 0.4]  # every command period of v3's 0.5 s control period
SHORT_CLIMB = {"name": "soft-grade3-0-22", "grade_pct": 3.0, "soil": "soft", "target_speed_kmh": 22.0}
CONFIG = {"observation_lockup_reach": True, "action_shape": "joint", "lockup_engage_offsets_s": OFFSETS,
          "randomize": False, "scenario": SHORT_CLIMB}
NVEC = (3, 6, 2)  # relative gear, released + five engaged values, two throttle levels
HOLD, FULL = 1, 1  # the relative gear's hold, the full-throttle level


def joint(lockup_value: int, gear: int = HOLD, throttle: int = FULL) -> int:
    return int(factored_to_joint(np.array([[gear, lockup_value, throttle]]), NVEC)[0])


def test_the_space_has_an_engaged_value_per_offset():
    env = gym.make("tcenv/Acceleration-v3", config=CONFIG)
    assert env.action_space == gym.spaces.Discrete(36)
    factored = gym.make("tcenv/Acceleration-v3", config={**CONFIG, "action_shape": "factored"})
    assert factored.action_space == gym.spaces.MultiDiscrete([3, 6, 2])
    # the masks: a gear's block of C * K in the joint action, every lock-up value valid in the factored one
    env.reset(seed=0)
    factored.reset(seed=0)
    masks_f = factored.unwrapped.action_masks()
    assert masks_f.shape == (3 + 6 + 2,) and masks_f[3:].all()
    np.testing.assert_array_equal(env.unwrapped.action_masks(), np.repeat(masks_f[:3], 12))
    config = env.unwrapped.config
    np.testing.assert_array_equal(lockup_delay_periods(config), [0, 0, 1, 2, 3, 4])
    np.testing.assert_array_equal(lockup_delays(np.array([joint(0), joint(1), joint(4), joint(5)]), config),
                                  [0, 0, 3, 4])
    # every version's default: released / engaged from the period's start, no delays
    assert gym.make("tcenv/Acceleration-v6").unwrapped.config.lockup_engage_offsets_s == (0.0,)
    assert lockup_delays(np.array([3]), gym.make("tcenv/Acceleration-v6").unwrapped.config) is None


def drive_by_hand(config, lockup_per_command_period: list[float], periods: int) -> np.ndarray:
    """The simulator from the scenario's start, full throttle in 1st, the lock-up command per 0.1 s given."""
    sim = Simulator(config.preset, n=1, substep_s=config.substep_s, protections=config.protections,
                    integrator=config.integrator)
    sim.reset([Scenario.from_mapping(SHORT_CLIMB)])
    for k in range(periods):
        u = np.array([[1.0, lockup_per_command_period[k], 1.0]])
        sim.advance_valid(u, config.command_period_s)
    return sim.S[0].copy()


@pytest.mark.parametrize("value", [1, 2, 3, 4, 5])
def test_an_engaged_value_closes_the_lockup_from_its_offset(value):
    env = gym.make("tcenv/Acceleration-v3", config=CONFIG).unwrapped
    env.reset(seed=0)
    for _ in range(6):  # 3 s in 1st, released: the turbine is past the protections' minimum speed
        env.step(joint(0))
    env.step(joint(value))
    env.step(joint(value))  # engaged again: the command is already 1, no further delay shows
    delay = value - 1  # command periods
    by_hand = [0.0] * 30 + [0.0] * delay + [1.0] * (10 - delay)
    np.testing.assert_array_equal(env.core.sim.S[0], drive_by_hand(env.config, by_hand, 40))
    assert env.core.sim.I[0, L.I_LU_CMD] == 1
    if delay:  # the clutch did close: a delay shows in the state
        assert not np.array_equal(env.core.sim.S[0], drive_by_hand(env.config, [0.0] * 30 + [1.0] * 10, 40))


def test_the_first_offset_is_the_engage_of_an_env_without_offsets():
    with_offsets = gym.make("tcenv/Acceleration-v3", config=CONFIG)
    without = gym.make("tcenv/Acceleration-v3", config={**CONFIG, "lockup_engage_offsets_s": [0.0]})
    np.testing.assert_array_equal(with_offsets.reset(seed=0)[0], without.reset(seed=0)[0])
    rng = np.random.default_rng(2)
    for _ in range(60):
        gear, lockup = int(rng.choice([0, 1, 1, 2])), int(rng.integers(0, 2))
        a = with_offsets.step(joint(lockup, gear))
        b = without.step(int(factored_to_joint(np.array([[gear, lockup, FULL]]), (3, 2, 2))[0]))
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
        if a[2] or a[3]:
            break


def random_run(rng: np.random.Generator, length: int) -> np.ndarray:
    """Joint actions at full throttle that mostly hold the gear, with every lock-up value."""
    gears = rng.choice([HOLD, HOLD, HOLD, 2], length)
    return factored_to_joint(np.column_stack([gears, rng.integers(0, 6, length), np.full(length, FULL)]), NVEC)


def test_the_vector_env_steps_as_single_envs():
    rng = np.random.default_rng(4)
    assert_vector_steps_as_singles(CONFIG, [random_run(rng, 120) for _ in range(3)])


def test_the_benchmark_drives_a_policy_as_the_env_does():
    rng = np.random.default_rng(1)
    env = gym.make("tcenv/Acceleration-v3", config=CONFIG).unwrapped

    def delayed(a: int, before: np.ndarray, after: np.ndarray) -> bool:
        """An engagement with a delay taken while the lock-up was released."""
        return bool(before[L.I_LU_CMD] == 0 and joint_to_factored([a], NVEC)[0, 1] >= 2)

    outcomes = [assert_benchmark_replays_the_env(env, random_run(rng, 120), SHORT_CLIMB, delayed) for _ in range(4)]
    assert sum(f for f, _ in outcomes) >= 2 and sum(n for _, n in outcomes) >= 4
