# from_scratch.yml as it was in tcenv 0.4.0-0.7.0, without an entropy bonus (SB3's default ent_coef = 0),
# to reproduce those releases' from-scratch runs:
#   python scripts/from_scratch.py --seed 0 --hyperparams agents/rl/hyperparams/ablations/sb3_no_entropy.yml
# docs/results.md (0.8.0) compares it with from_scratch.yml.
tcenv/Acceleration-v1:
  n_envs: 16
  n_timesteps: !!float 3.0e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 256
  gamma: 0.99
