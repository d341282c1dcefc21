# from_scratch_v3.yml with a learning rate of 1e-3 in place of SB3's 3e-4, an ablation of issue 27's lever 3
# (0.21.0): the recipe's updates are small (SB3's approximate KL per update 0.001-0.005 nats in its first
# 0.5 M steps), and its curve hovers around 2 % from 0.8 to 1.6 M steps, where it jumps; larger steps might
# carry it through that band sooner. Alone, and with --settle-lr 0.3 (back to about 3e-4 once validation is
# within 2 %):
#   python scripts/from_scratch.py --env-id tcenv/Acceleration-v3 --native --seed S --select-on mean_scenario_gap \
#       --hyperparams agents/rl/hyperparams/ablations/v3_lr_1e-3.yml \
#       --config '{"observation_lockup_reach": true, "action_shape": "joint"}' [--settle-lr 0.3]
# docs/results.md (0.21.0) has the result: alone it jumps further (to 3 %); with --average-weights 0.95
# --settle-lr 0.3 two seeds of three stay within 2 % after their first figure within it. With those two
# options it is the README's recipe since 0.22.0 (validation kept +0.57 % over five seeds, against +0.87 %
# for from_scratch_v3.yml alone); from_scratch_v3.yml stays 0.19.0's recipe, which the other libraries'
# scripts read (scripts/rlgames_ppo.py, scripts/torchrl_ppo.py).
tcenv/Acceleration-v3:
  n_envs: 32
  n_timesteps: !!float 5.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 128
  batch_size: 1024
  gamma: 0.99
  ent_coef: 0.01
  learning_rate: !!float 1e-3
