# From-scratch PPO on tcenv/Acceleration-v1 in the RL Zoo format (no teacher, no warm start), read by
# scripts/from_scratch.py and by RL Zoo itself:
#   python -m rl_zoo3.train --algo ppo --env tcenv/Acceleration-v1 --gym-packages tcenv \
#       -conf agents/rl/hyperparams/from_scratch.yml
# v1's defaults do the rest: relative gear actions, the TCU protections, the randomised training
# distribution and potential-based shaping with shaping_gamma = 1 (tcenv.envs.config.V1_DEFAULTS).
# SB3's PPO defaults except the vector size, the rollout length, the minibatch size, observation
# normalisation and the entropy bonus.
# - The entropy bonus is RL Zoo's value for PPO on Atari and LunarLander (SB3's default is 0). Without it
#   a gear command's probability can fall to nothing: a command the protections refuse is a hold, so
#   "down", "2nd gear" or "5th gear" at every step still drives, and one seed of three stayed in 2nd gear
#   at the governor; with it all three seeds reached every target (docs/results.md, 0.8.0).
# - 32 envs x 128 steps in minibatches of 1024 (0.8.0-0.10.0: 16 x 256 in minibatches of 256, now
#   ablations/sb3_small_batch.yml): on 2 cores SB3's update over 256-sample minibatches was half of a
#   step's cost, and this makes 1.8 times the steps in the same wall time. Chosen on the validation set
#   (docs/results.md, 0.11.0).
# - n_timesteps: a little more than 10 minutes on 2 cores give (5.0-5.1 M); scripts/from_scratch.py stops
#   at 10 minutes. The schedules are constant, so where it stops changes nothing before.
tcenv/Acceleration-v1:
  n_envs: 32
  n_timesteps: !!float 5.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  ent_coef: 0.01
