# From-scratch PPO on tcenv/Acceleration-v1 in the RL Zoo format (no teacher, no warm start), read by
# scripts/from_scratch.py and by RL Zoo itself:
#   python -m rl_zoo3.train --algo ppo --env tcenv/Acceleration-v1 --gym-packages tcenv \
#       -conf agents/rl/hyperparams/from_scratch.yml
# v1's defaults do the rest: relative gear actions, the TCU protections, the randomised training
# distribution and potential-based shaping with shaping_gamma = 1 (tcenv.envs.config.V1_DEFAULTS).
# SB3's PPO defaults except the vector size, the rollout length, observation normalisation and the entropy
# bonus, RL Zoo's value for PPO on Atari and LunarLander (SB3's default is 0). Without it a gear command's
# probability can fall to nothing: a command the protections refuse is a hold, so "down", "2nd gear" or
# "5th gear" at every step still drives, and one seed of three stayed in 2nd gear at the governor; with it
# all three seeds reached every target (docs/results.md, 0.8.0).
tcenv/Acceleration-v1:
  n_envs: 16
  n_timesteps: !!float 3.0e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 256
  gamma: 0.99
  ent_coef: 0.01
