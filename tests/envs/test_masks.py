"""tcenv.envs.masks: a gear command is masked exactly when the simulator refuses it."""

import numpy as np
import pytest

from tcenv.config.scenario import Scenario
from tcenv.envs.masks import action_masks
from tcenv.envs.vector import AccelerationVectorEnv
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim import layout as L

FULL_THROTTLE_LEVEL = 10  # of v1's K = 11


@pytest.mark.parametrize("protections", [True, False])
@pytest.mark.parametrize("start_kmh", [0.0, 6.0, 15.0, 30.0, 50.0])
def test_absolute_masks_are_the_gears_the_simulator_carries_out(protections, start_kmh):
    # one vehicle per gear command, all in the same state; one step each: refused == masked
    config = {"randomize": False, "gear_action": "absolute", "protections": protections}
    # a rolling start in the gear the env's random starts would pick for that speed
    start_gear = AccelerationVectorEnv(num_envs=1, config=config, version=1).core._start_gear(start_kmh)
    config["scenario"] = {"start_speed_kmh": start_kmh, "start_gear": start_gear, "target_speed_kmh": start_kmh + 20.0}
    env = AccelerationVectorEnv(num_envs=N_GEARS, config=config, version=1)
    env.reset(seed=0)
    sim = env.core.sim
    masks = action_masks(sim, 11, "absolute")
    np.testing.assert_array_equal(masks, env.action_masks())
    assert np.all(masks == masks[0])  # the same state in every row
    before = sim.I[:, L.I_REJECTED].copy()
    env.step(np.column_stack([np.arange(N_GEARS), np.zeros(N_GEARS, int), np.full(N_GEARS, FULL_THROTTLE_LEVEL)]))
    refused = sim.I[:, L.I_REJECTED] > before
    np.testing.assert_array_equal(masks[0, :N_GEARS], ~refused)
    assert masks[0, N_GEARS:].all()  # lock-up and throttle: always valid


def test_upshifts_are_masked_below_the_minimum_speed_only_with_the_protections():
    # 6 km/h in 1st: 2nd gear would put the gearbox input under the 1000 rpm minimum
    on, off = ({"randomize": False, "gear_action": "absolute", "protections": p,
                "scenario": {"start_speed_kmh": 6.0, "target_speed_kmh": 30.0}} for p in (True, False))
    masks = {}
    for name, config in (("on", on), ("off", off)):
        env = AccelerationVectorEnv(num_envs=1, config=config, version=1)
        env.reset(seed=0)
        masks[name] = action_masks(env.core.sim, 11, "absolute")[0, :N_GEARS]
    assert masks["on"][0] and not masks["on"][1:].any()
    assert masks["off"].all()


def test_relative_masks_step_from_the_gear_the_simulator_heads_for():
    env = AccelerationVectorEnv(num_envs=3, config={"randomize": False,
                                                    "scenario": Scenario(start_speed_kmh=30.0, start_gear=3,
                                                                         target_speed_kmh=60.0)},
                                version=1)
    env.reset(seed=0)
    sim = env.core.sim
    masks = action_masks(sim, 11, "relative")
    assert masks.shape == (3, 3 + 2 + 11) and masks[:, 1].all()  # hold is always valid
    before = sim.I[:, L.I_REJECTED].copy()
    env.step(np.array([[0, 0, FULL_THROTTLE_LEVEL], [1, 0, FULL_THROTTLE_LEVEL], [2, 0, FULL_THROTTLE_LEVEL]]))
    refused = sim.I[:, L.I_REJECTED] > before
    np.testing.assert_array_equal(masks[[0, 2], [0, 2]], ~refused[[0, 2]])
