# from_scratch_v6.yml with policy and value networks of two 256-unit layers in place of SB3's 64: an ablation of
# capacity for one policy of 10-126 t vehicles (train-mix; 0.24.0). The update of a 4096-step rollout takes
# about 0.9 s in place of 0.3 s on one torch thread:
#   python scripts/from_scratch.py --env-id tcenv/Acceleration-v6 --seed S --minutes 45 --timesteps 2e7 \
#       --select-on mean_scenario_gap --hyperparams agents/rl/hyperparams/ablations/v6_net256.yml \
#       --config '{"vehicles": "train-mix", "random_follow_vehicle": true, "observation_speed_scale": "vehicle"}'
# docs/results.md (0.24.0) has the result.
tcenv/Acceleration-v6:
  n_envs: 32
  n_timesteps: !!float 5.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  ent_coef: 0.01
  policy_kwargs: "dict(net_arch=[256, 256])"
