# An ablation of from_scratch.yml (scripts/from_scratch.py --hyperparams this file): the same settings with
# the entropy bonus RL Zoo gives PPO on Atari and LunarLander, 0.01 (SB3's default is 0). Why: a command the
# protections refuse is a hold, so without an entropy bonus nothing stops a policy from putting all its
# probability on a refused command where holding pays, and it then has none left for that command where it
# is carried out (docs/results.md, 0.8.0).
tcenv/Acceleration-v1:
  n_envs: 16
  n_timesteps: !!float 3.0e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 256
  gamma: 0.99
  ent_coef: 0.01
