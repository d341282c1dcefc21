# from_scratch.yml as it was in tcenv 0.8.0-0.10.0 (16 envs x 256 steps, minibatches of 256), to reproduce
# those releases' from-scratch runs, which also evaluated every 100k steps (the script's default then):
#   python scripts/from_scratch.py --seed 0 --hyperparams agents/rl/hyperparams/ablations/sb3_small_batch.yml \
#       --eval-every 100000 [--config JSON]
# docs/results.md (0.11.0) compares it with from_scratch.yml.
tcenv/Acceleration-v1:
  n_envs: 16
  n_timesteps: !!float 3.0e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 256
  gamma: 0.99
  ent_coef: 0.01
