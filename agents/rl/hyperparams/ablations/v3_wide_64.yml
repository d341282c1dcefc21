# from_scratch_v3.yml with the same rollout of 4096 steps spread over 64 envs x 64 steps (the recipe: 32 x 128),
# an ablation of issue 27's lever 1: the native vector env steps 64 vehicles in one call, so the Python of each
# call is paid once per 64 samples (0.18.0):
#   python scripts/bench_training.py --variants native --hyperparams recipe,agents/rl/hyperparams/ablations/v3_wide_64.yml
#   python scripts/from_scratch.py --env-id tcenv/Acceleration-v3 --native --seed S --select-on mean_scenario_gap \
#       --hyperparams agents/rl/hyperparams/ablations/v3_wide_64.yml --config '{"observation_lockup_reach": true}'
# docs/results.md (0.18.0) has the result.
tcenv/Acceleration-v3:
  n_envs: 64
  n_timesteps: !!float 5.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 64
  batch_size: 1024
  gamma: 0.99
  ent_coef: 0.01
