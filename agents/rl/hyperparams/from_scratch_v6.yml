# From-scratch PPO on tcenv/Acceleration-v6 (many vehicles, the lock-up reach, the joint action) in the RL Zoo
# format (0.18.0):
# v5's recipe (from_scratch_v5.yml: v3's and v1's settings) unchanged:
#   python scripts/from_scratch.py --env-id tcenv/Acceleration-v6 --seed S --select-on mean_scenario_gap
#   python -m rl_zoo3.train --algo ppo --env tcenv/Acceleration-v6 --gym-packages tcenv -conf agents/rl/hyperparams/from_scratch_v6.yml
tcenv/Acceleration-v6:
  n_envs: 32
  n_timesteps: !!float 5.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  ent_coef: 0.01
