# From-scratch SAC on tcenv/AccelerationContinuous-v1 in the RL Zoo format, read by scripts/from_scratch.py:
#   python -m rl_zoo3.train --algo sac --env tcenv/AccelerationContinuous-v1 --gym-packages tcenv \
#       -conf agents/rl/hyperparams/from_scratch_sac.yml
# SB3's SAC defaults with observation normalisation, gamma as the env's shaping assumes, and four envs
# collecting (one gradient step per env step each).
tcenv/AccelerationContinuous-v1:
  n_envs: 4
  n_timesteps: !!float 1.0e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  gamma: 0.99
  learning_starts: 10000
  train_freq: 1
  gradient_steps: 4
