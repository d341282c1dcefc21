# from_scratch_v6.yml with a learning rate of 1e-3 in place of SB3's 3e-4: v3_lr_1e-3.yml's change on the
# many-vehicle recipe (0.22.0), with the weights' average and the settling rate of the recipe's steadier curve:
#   python scripts/from_scratch.py --env-id tcenv/Acceleration-v6 --seed S --minutes 12 --select-on mean_scenario_gap \
#       --hyperparams agents/rl/hyperparams/ablations/v6_lr_1e-3.yml --average-weights 0.95 --settle-lr 0.3
# docs/results.md (0.22.0) has the result.
tcenv/Acceleration-v6:
  n_envs: 32
  n_timesteps: !!float 5.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  ent_coef: 0.01
  learning_rate: !!float 1e-3
