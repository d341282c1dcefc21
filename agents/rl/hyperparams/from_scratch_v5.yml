# From-scratch PPO on tcenv/Acceleration-v5 (many vehicles, the lock-up reach) in the RL Zoo format (0.17.0):
# v4's recipe (from_scratch_v4.yml, v3's and v1's settings) unchanged:
#   python scripts/from_scratch.py --env-id tcenv/Acceleration-v5 --seed S --select-on mean_scenario_gap
#   python -m rl_zoo3.train --algo ppo --env tcenv/Acceleration-v5 --gym-packages tcenv -conf agents/rl/hyperparams/from_scratch_v5.yml
tcenv/Acceleration-v5:
  n_envs: 32
  n_timesteps: !!float 5.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  ent_coef: 0.01
