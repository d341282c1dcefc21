# sb3_small_batch.yml (from_scratch.yml of 0.8.0-0.10.0) with RL Zoo's linear learning-rate decay (lin_3e-4,
# to 0 at n_timesteps = 2.8 M, about what 10 minutes on 2 cores give). Tried in 0.11.0, not adopted
# (docs/results.md); those runs evaluated every 100k steps:
#   python scripts/from_scratch.py --seed 0 --hyperparams agents/rl/hyperparams/ablations/sb3_lin_lr.yml \
#       --eval-every 100000
tcenv/Acceleration-v1:
  n_envs: 16
  n_timesteps: !!float 2.8e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 256
  gamma: 0.99
  ent_coef: 0.01
  learning_rate: lin_3e-4
