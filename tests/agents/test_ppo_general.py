"""The shipped general model (v6): its metadata, its choice on validation, and any vehicle driven zero-shot."""

import json

import gymnasium as gym
import numpy as np
import pytest
from extras import require

from tcenv.analysis.vehicle_draw import vehicle_set_members
from tcenv.config.presets import load_preset
from tcenv.config.scenario import Scenario
from tcenv.config.vehicle_sets import load_vehicle_set
from tcenv.envs.observation import observation_entries
from tcenv.sim.run import accelerate

require("stable_baselines3")


def test_the_general_model_is_v6s_chosen_on_validation_across_vehicles_light_and_heavy():
    from agents.rl.ppo import SHIPPED_GENERAL, PPOPolicy

    meta = json.loads((SHIPPED_GENERAL / "metadata.json").read_text())
    assert meta["env_id"] == "tcenv/Acceleration-v6" and meta["env_config"]["vehicles"] == "train"
    assert meta["env_config"]["action_shape"] == "joint"
    assert meta["observation_size"] == len(observation_entries("tractive", context=True, lockup_reach=True)) == 33
    ev = meta["evaluations"]
    i = ev["timesteps"].index(meta["best_eval_timesteps"])
    # kept by the mean per-scenario gap on the validation set of many vehicles, the best evaluation of the run
    assert meta["selected_on"] == "mean_scenario_gap" and ev["mean_scenario_gap_pct"][i] == min(
        ev["mean_scenario_gap_pct"])
    # on train's 64 validation scenarios and train-wide's 64 (its heavy vehicles) joined (0.30.0's choice)
    sets = meta["evaluation_set"]["sets"]
    assert meta["evaluation_set"]["vehicles"] == "train" and [v["label"] for v in sets] == ["train", "train-wide"]
    assert meta["evaluation_set"]["size"] == sum(v["scenarios"] for v in sets) == 128
    cmp = json.loads((SHIPPED_GENERAL / "comparison.json").read_text())
    assert cmp["validation"]["ppo"]["mean_scenario_gap_pct"] == pytest.approx(ev["mean_scenario_gap_pct"][i])
    policy = PPOPolicy(SHIPPED_GENERAL)
    config = policy.env_config
    assert config.observation_context and config.observation_lockup_reach and config.action_shape == "joint"
    # it times its upshifts on the 0.1 s grid (0.31.0's opt-in offsets): gear down, hold and up at 5 offsets,
    # times 2 lock-up and 2 throttle commands
    assert config.upshift_offsets_s == (0.0, 0.1, 0.2, 0.3, 0.4)
    assert policy.model.action_space.n == (2 + 5) * 2 * 2
    # and the env its metadata names is the one it drives: a user's SB3 run of it needs no other setting
    env = gym.make(meta["env_id"], config=meta["env_config"])
    assert env.action_space == policy.model.action_space
    assert env.observation_space.shape == policy.model.observation_space.shape


@pytest.mark.parametrize("vehicle", ["fmtv", "interpolation-003"])
def test_the_general_model_drives_a_vehicle_it_never_saw(vehicle):
    from agents.registry import make_policy

    cfg = (load_preset(vehicle) if vehicle == "fmtv" else
           vehicle_set_members(load_vehicle_set("interpolation"), load_preset("paper-14t"))[3].config)
    res = accelerate(make_policy("ppo-general"), [Scenario(target_speed_kmh=40.0), Scenario(grade_pct=8.0,
                     target_speed_kmh=20.0)], preset=cfg, protections=True, integrator="adaptive")
    assert np.all(res.reached)
    with pytest.raises(ValueError, match="protections"):
        accelerate(make_policy("ppo-general"), Scenario(target_speed_kmh=40.0), preset=cfg)
