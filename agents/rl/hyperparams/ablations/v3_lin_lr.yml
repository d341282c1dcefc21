# from_scratch_v3.yml with RL Zoo's linear learning-rate decay (lin_3e-4, to 0 at n_timesteps = 4.0 M, about
# what 10 minutes give two runs side by side on 2 cores), an ablation of issue 27's lever 3 (0.18.0):
#   python scripts/from_scratch.py --env-id tcenv/Acceleration-v3 --native --seed S --select-on mean_scenario_gap \
#       --hyperparams agents/rl/hyperparams/ablations/v3_lin_lr.yml --config '{"observation_lockup_reach": true}'
# docs/results.md (0.18.0) has the result.
tcenv/Acceleration-v3:
  n_envs: 32
  n_timesteps: !!float 4.0e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  ent_coef: 0.01
  learning_rate: lin_3e-4
