"""agents.rl.ppo.PPOPolicy with a MaskablePPO model: it chooses among the env's valid actions, as in training."""

from extras import require

torch = require("torch")
require("stable_baselines3")
sb3_contrib = require("sb3_contrib")

import gymnasium as gym  # noqa: E402

from agents.rl.ppo import PPOPolicy  # noqa: E402
from tcenv.config.scenario import Scenario  # noqa: E402
from tcenv.sim.run import accelerate  # noqa: E402

DOWN, HOLD, UP = 0, 1, 2


class Recording(sb3_contrib.MaskablePPO):
    """MaskablePPO that logs the masks it was given, its action and what it would have done unmasked."""

    log: list

    def predict(self, observation, state=None, episode_start=None, deterministic=False, action_masks=None):
        out = super().predict(observation, state, episode_start, deterministic, action_masks)
        unmasked, _ = super().predict(observation, state, episode_start, deterministic, None)
        self.log.append((action_masks, out[0], unmasked))
        return out


def _down_then_up_model(env_config):
    """A v1 model whose logits ignore the observation: down > up > hold, lock-up open, full throttle."""
    model = Recording("MlpPolicy", gym.make("tcenv/Acceleration-v1"), n_steps=64, batch_size=64, seed=0, device="cpu")
    model.log = []
    net = model.policy.action_net
    with torch.no_grad():
        net.weight.zero_()
        net.bias.zero_()
        net.bias[[DOWN, HOLD, UP]] = torch.tensor([5.0, 0.0, 3.0])
        net.bias[3] = 5.0  # lock-up open
        net.bias[3 + 2 + env_config.throttle_levels - 1] = 5.0  # full throttle
    return model


def test_maskable_model_acts_within_the_masks_and_would_not_unmasked():
    env_config = gym.make("tcenv/Acceleration-v1").unwrapped.config
    model = _down_then_up_model(env_config)
    policy = PPOPolicy.from_model(model, None, env_config, {"clip_obs": 10.0, "continuous": False})
    res = accelerate(policy, Scenario(target_speed_kmh=30.0), preset=env_config.preset, protections=True)
    assert model.log and all(masks is not None for masks, _, _ in model.log)
    for masks, action, _ in model.log:
        assert masks[0, action[0, 0]] and masks[0, 3 + action[0, 1]] and masks[0, 5 + action[0, 2]]
    # unmasked, "down" wins every step: from 1st gear it is a hold, so the vehicle would never leave 1st
    assert all(unmasked[0, 0] == DOWN for _, _, unmasked in model.log)
    # masked, "up" is taken wherever "down" is invalid and "up" valid: the vehicle leaves 1st gear
    taken_up = [a[0, 0] == UP for m, a, _ in model.log if not m[0, DOWN] and m[0, UP]]
    assert taken_up and all(taken_up)
    assert res.shifts[0] >= 1


def test_plain_ppo_model_gets_no_masks():
    from stable_baselines3 import PPO

    env_config = gym.make("tcenv/Acceleration-v1").unwrapped.config
    model = PPO("MlpPolicy", gym.make("tcenv/Acceleration-v1"), n_steps=64, batch_size=64, seed=0, device="cpu")
    policy = PPOPolicy.from_model(model, None, env_config, {"clip_obs": 10.0, "continuous": False})
    assert not policy._masked
    accelerate(policy, Scenario(target_speed_kmh=20.0), preset=env_config.preset, protections=True)


def test_a_maskable_model_of_joint_actions_acts_within_the_joint_masks():
    # v3 with the joint action: index (gear * 2 + lock-up) * 2 + throttle; "down, open, full" (1) beats
    # "up, open, full" (9), which beats "hold, open, full" (5); from 1st gear down is invalid, and up until
    # the protections allow it, so the masks make the vehicle drive off in 1st and then shift up
    env = gym.make("tcenv/Acceleration-v3", config={"action_shape": "joint"})
    env_config = env.unwrapped.config
    model = Recording("MlpPolicy", env, n_steps=64, batch_size=64, seed=0, device="cpu")
    model.log = []
    with torch.no_grad():
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()
        model.policy.action_net.bias[[1, 9, 5]] = torch.tensor([5.0, 3.0, 1.0])
    policy = PPOPolicy.from_model(model, None, env_config, {"clip_obs": 10.0, "continuous": False})
    res = accelerate(policy, Scenario(target_speed_kmh=30.0), preset=env_config.preset, protections=True,
                     integrator=env_config.integrator)
    assert model.log and all(masks.shape == (1, 12) for masks, _, _ in model.log)
    assert all(masks[0, action[0]] for masks, action, _ in model.log)
    assert all(unmasked[0] == 1 for _, _, unmasked in model.log)  # unmasked, "down" always
    assert res.shifts[0] >= 1
