"""A PPO model decides once per its env's control period in the benchmark too, as it does in the env."""

import gymnasium as gym
import numpy as np
import pytest
from extras import require

from agents.rl.ppo import PPOPolicy
from tcenv.config.scenario import Scenario
from tcenv.sim.run import accelerate

require("stable_baselines3")


#: logits of a policy whose commands change at every decision: "up" always, the lock-up released, full
#: throttle; factored ([down, hold, up], lock-up [release, engage], throttle [off, full]) and joint (index
#: (gear * 2 + lock-up) * 2 + throttle: up, released, full = 9)
UP_RELEASED_FULL = {"factored": [0.0, 0.0, 5.0, 5.0, 0.0, 0.0, 5.0],
                    "joint": [5.0 if i == 9 else 0.0 for i in range(12)]}


@pytest.mark.parametrize("action_shape", ["factored", "joint"])
@pytest.mark.parametrize("scenario", [Scenario(target_speed_kmh=25.0), Scenario(grade_pct=8.0, target_speed_kmh=18.0)])
def test_a_v3_model_driven_at_the_benchmarks_period_holds_its_commands_as_the_env_does(scenario, action_shape):
    import torch
    from stable_baselines3 import PPO

    # the fixed 5 ms sub-steps: a 0.5 s period and five 0.1 s ones integrate the same steps, bit for bit
    env = gym.make("tcenv/Acceleration-v3", config={"integrator": "fixed", "action_shape": action_shape})
    model = PPO("MlpPolicy", env, seed=3, device="cpu")
    # so that a decision at every 0.1 s would shift faster
    net = model.policy.action_net
    with torch.no_grad():
        net.weight.zero_()
        net.bias.copy_(torch.tensor(UP_RELEASED_FULL[action_shape]))
    cfg = env.unwrapped.config
    assert cfg.control_period_s == 0.5
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    commands = []
    for _ in range(cfg.max_episode_steps):
        action, _ = model.predict(obs, deterministic=True)
        obs, _, term, trunc, info = env.step(action)
        commands.append(env.unwrapped.core.commands[0].copy())
        if term or trunc:
            break
    res = accelerate(PPOPolicy.from_model(model, None, cfg), scenario, preset=cfg.preset, protections=cfg.protections,
                     integrator=cfg.integrator)  # the benchmark's 0.1 s periods
    held = res.commands[:, 0]
    # five 0.1 s periods per decision, each decision the env's
    assert len(held) == pytest.approx(5 * len(commands), abs=4) and len(commands) >= 3
    for k in range(len(commands)):
        block = held[5 * k:5 * k + 5]
        np.testing.assert_array_equal(block, np.repeat(commands[k][None], len(block), axis=0), err_msg=f"{k}")
    assert info["is_success"] and res.target_time[0] == info["target_time_s"]
