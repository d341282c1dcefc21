# From-scratch PPO on tcenv/Acceleration-v4 (many vehicles) in the RL Zoo format (0.16.0): v3's recipe
# (from_scratch_v3.yml, v1's settings) unchanged, on make_vec_env's envs (v4's vector env is Gymnasium's
# sync one: the native vector env batches one vehicle):
#   python scripts/from_scratch.py --env-id tcenv/Acceleration-v4 --seed S --select-on mean_scenario_gap
#   python -m rl_zoo3.train --algo ppo --env tcenv/Acceleration-v4 --gym-packages tcenv -conf agents/rl/hyperparams/from_scratch_v4.yml
tcenv/Acceleration-v4:
  n_envs: 32
  n_timesteps: !!float 5.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  ent_coef: 0.01
