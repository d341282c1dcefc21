# From-scratch PPO on tcenv/Acceleration-v1 in the RL Zoo format (no teacher, no warm start), read by
# scripts/from_scratch.py and by RL Zoo itself:
#   python -m rl_zoo3.train --algo ppo --env tcenv/Acceleration-v1 --gym-packages tcenv \
#       -conf agents/rl/hyperparams/from_scratch.yml
# v1's defaults do the rest: relative gear actions, the TCU protections, the randomised training
# distribution and potential-based shaping with shaping_gamma = 1 (tcenv.envs.config.V1_DEFAULTS).
# SB3's PPO defaults except the vector size, the rollout length and observation normalisation.
tcenv/Acceleration-v1:
  n_envs: 16
  n_timesteps: !!float 3.0e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 256
  gamma: 0.99
