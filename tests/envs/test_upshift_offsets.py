"""The upshift offsets (``EnvConfig.upshift_offsets_s``): an upshift that takes effect from a time inside the period.

Checked against the simulator driven by hand at the command period (the previous gear command for the
offset's command periods, then the next gear), against the env without offsets where the offset is 0, and
between the env's three faces: the single env, the vector env and a policy driven by the benchmark's runner
(``tcenv.sim.run.accelerate``), which must give a model the same episode it trained on. The gear and the
lock-up offsets together are checked the same way.
"""

import gymnasium as gym
import numpy as np
import pytest
from offset_runs import assert_benchmark_replays_the_env, assert_vector_steps_as_singles

import tcenv  # noqa: F401  (registers the ids)
from tcenv.config.scenario import Scenario
from tcenv.envs.actions import command_delays, factored_to_joint, upshift_delay_periods, upshift_delays
from tcenv.sim import layout as L
from tcenv.sim.simulator import Simulator

OFFSETS = [0.0, 0.1, 0.2, 0.3, 0.4]  # every command period of v3's 0.5 s control period
FLAT = {"name": "flat-0-40", "grade_pct": 0.0, "soil": "road", "target_speed_kmh": 40.0}
CONFIG = {"action_shape": "joint", "upshift_offsets_s": OFFSETS, "randomize": False, "scenario": FLAT}
NVEC = (7, 2, 2)  # down, hold, five up values; released / engaged; two throttle levels
DOWN, HOLD, UP, FULL = 0, 1, 2, 1


def joint(gear_value: int = HOLD, lockup: int = 0, throttle: int = FULL, nvec=NVEC) -> int:
    return int(factored_to_joint(np.array([[gear_value, lockup, throttle]]), nvec)[0])


def test_the_space_has_an_up_value_per_offset():
    env = gym.make("tcenv/Acceleration-v3", config=CONFIG)
    assert env.action_space == gym.spaces.Discrete(28)
    factored = gym.make("tcenv/Acceleration-v3", config={**CONFIG, "action_shape": "factored"})
    assert factored.action_space == gym.spaces.MultiDiscrete([7, 2, 2])
    env.reset(seed=0)
    factored.reset(seed=0)
    # at rest in 1st the protections refuse 2nd: down (past 1st) and every up value are invalid alike
    masks_f = factored.unwrapped.action_masks()
    np.testing.assert_array_equal(masks_f[:7], [False, True, False, False, False, False, False])
    np.testing.assert_array_equal(env.unwrapped.action_masks(), np.repeat(masks_f[:7], 4))
    config = env.unwrapped.config
    np.testing.assert_array_equal(upshift_delay_periods(config), [0, 0, 0, 1, 2, 3, 4])
    actions = np.array([joint(DOWN), joint(HOLD), joint(UP), joint(UP + 3, lockup=1)])
    np.testing.assert_array_equal(upshift_delays(actions, config), [0, 0, 0, 3])
    # no lock-up offsets: that column has no delays
    np.testing.assert_array_equal(command_delays(actions, config), [[0, 0], [0, 0], [0, 0], [3, 0]])
    # every version's default: down / hold / up from the period's start, no delays
    v6 = gym.make("tcenv/Acceleration-v6").unwrapped.config
    assert v6.upshift_offsets_s == (0.0,)
    assert upshift_delays(np.array([3]), v6) is None and command_delays(np.array([3]), v6) is None


def drive_by_hand(config, gear_per_command_period: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """The simulator from the scenario's start at full throttle, released, the gear command per 0.1 s given."""
    sim = Simulator(config.preset, n=1, substep_s=config.substep_s, protections=config.protections,
                    integrator=config.integrator)
    sim.reset([Scenario.from_mapping(FLAT)])
    for gear in gear_per_command_period:
        sim.advance_valid(np.array([[gear, 0.0, 1.0]]), config.command_period_s)
    return sim.S[0].copy(), sim.I[0].copy()


@pytest.mark.parametrize("value", [2, 3, 4, 5, 6])
def test_an_up_value_shifts_from_its_offset(value):
    env = gym.make("tcenv/Acceleration-v3", config=CONFIG).unwrapped
    env.reset(seed=0)
    for _ in range(6):  # 3 s in 1st: the gearbox input is past the protections' minimum speed in 2nd
        env.step(joint(HOLD))
    env.step(joint(value))
    env.step(joint(HOLD))  # a hold heads for 2nd, where the up went: no further delay shows
    delay = value - UP  # command periods
    S, I = drive_by_hand(env.config, [1.0] * 30 + [1.0] * delay + [2.0] * (10 - delay))
    np.testing.assert_array_equal(env.core.sim.S[0], S)
    np.testing.assert_array_equal(env.core.sim.I[0], I)
    assert env.core.sim.I[0, L.I_PENDING] == 2 and env.core.sim.I[0, L.I_REJECTED] == 0
    if delay:  # the shift did start later: the delay shows in the state
        assert not np.array_equal(env.core.sim.S[0], drive_by_hand(env.config, [1.0] * 30 + [2.0] * 10)[0])


def test_the_first_offset_is_the_up_of_an_env_without_offsets():
    with_offsets = gym.make("tcenv/Acceleration-v3", config=CONFIG)
    without = gym.make("tcenv/Acceleration-v3", config={**CONFIG, "upshift_offsets_s": [0.0]})
    np.testing.assert_array_equal(with_offsets.reset(seed=0)[0], without.reset(seed=0)[0])
    rng = np.random.default_rng(2)
    for _ in range(120):
        gear, lockup = int(rng.choice([DOWN, HOLD, HOLD, HOLD, UP])), int(rng.integers(0, 2))
        a = with_offsets.step(joint(gear, lockup))
        b = without.step(joint(gear, lockup, nvec=(3, 2, 2)))
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
        if a[2] or a[3]:
            break
    assert with_offsets.unwrapped.core.sim.I[0, L.I_GA] >= 3  # the run did upshift


BOTH = {**CONFIG, "lockup_engage_offsets_s": [0.0, 0.2, 0.4]}
NVEC_BOTH = (7, 4, 2)


def random_run(rng: np.random.Generator, length: int, nvec=NVEC) -> np.ndarray:
    """Joint actions at full throttle that mostly hold the gear, with every up and lock-up value."""
    gears = np.where(rng.random(length) < 0.25, rng.integers(UP, nvec[0], length),
                     rng.choice([DOWN, HOLD, HOLD, HOLD, HOLD, HOLD], length))
    return factored_to_joint(np.column_stack([gears, rng.integers(0, nvec[1], length), np.full(length, FULL)]),
                             nvec)


@pytest.mark.parametrize(("config", "nvec"), [(CONFIG, NVEC), (BOTH, NVEC_BOTH)])
def test_the_vector_env_steps_as_single_envs(config, nvec):
    rng = np.random.default_rng(4)
    vector = assert_vector_steps_as_singles(config, [random_run(rng, 120, nvec) for _ in range(3)])
    assert vector.core.sim.I[:, L.I_SHIFTS].min() >= 2  # every row shifted


@pytest.mark.parametrize(("config", "nvec"), [(CONFIG, NVEC), (BOTH, NVEC_BOTH)])
def test_the_benchmark_drives_a_policy_as_the_env_does(config, nvec):
    rng = np.random.default_rng(1)
    env = gym.make("tcenv/Acceleration-v3", config=config).unwrapped

    def delayed(a: int, before: np.ndarray, after: np.ndarray) -> bool:
        """An upshift with a delay that the simulator carried out."""
        return bool(np.unravel_index(a, nvec)[0] > UP and after[L.I_SHIFTS] > before[L.I_SHIFTS])

    outcomes = [assert_benchmark_replays_the_env(env, random_run(rng, 120, nvec), FLAT, delayed) for _ in range(6)]
    assert sum(f for f, _ in outcomes) >= 3 and sum(n for _, n in outcomes) >= 4
