# from_scratch_v6.yml with RL Zoo's linear learning-rate decay (lin_3e-4, to 0 at n_timesteps = 8 M: 37 minutes
# for two runs side by side on 2 cores in 0.29.0), an ablation of issue 27's lever 3 on many vehicles: at a
# constant 3e-4 the v6 recipe's validation curve scatters around 2 % per scenario from 3 M to 17 M steps, and
# the falling rate settles it 0.3-0.4 points lower:
#   python scripts/from_scratch.py --env-id tcenv/Acceleration-v6 --seed S --minutes 38 --select-on mean_scenario_gap \
#       --hyperparams agents/rl/hyperparams/ablations/v6_lin_lr.yml
# docs/results.md (0.29.0) has the result.
tcenv/Acceleration-v6:
  n_envs: 32
  n_timesteps: !!float 8.0e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  ent_coef: 0.01
  learning_rate: lin_3e-4
