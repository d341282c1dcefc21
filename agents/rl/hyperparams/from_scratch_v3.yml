# From-scratch PPO on tcenv/Acceleration-v3 in the RL Zoo format (0.15.0): from_scratch.yml's settings for v1,
# unchanged, on the id made cheaper to learn (0.5 s steps, the tractive features, two throttle levels,
# target-first draws):
#   python scripts/from_scratch.py --env-id tcenv/Acceleration-v3 --native --seed S --select-on mean_scenario_gap
#   python -m rl_zoo3.train --algo ppo --env tcenv/Acceleration-v3 --gym-packages tcenv -conf agents/rl/hyperparams/from_scratch_v3.yml
# --native trains on the native vector env (one batched simulator, 2.2 times make_vec_env's steps/s,
# docs/results.md 0.15.0); RL Zoo builds make_vec_env's DummyVecEnv.
tcenv/Acceleration-v3:
  n_envs: 32
  n_timesteps: !!float 5.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  ent_coef: 0.01
