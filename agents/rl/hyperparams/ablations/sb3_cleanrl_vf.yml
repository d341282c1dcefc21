# Ablation, not a recommended setting: SB3 PPO from scratch with the settings of scripts/cleanrl_ppo.py
# (16 envs x 256 steps, 4 epochs of minibatch 1024, entropy bonus 0.01, learning rate 2.5e-4 decaying
# linearly to 0 over 5 M steps) and its value clipping (clip_range_vf = the policy's clip range):
#   python scripts/from_scratch.py --seed 0 --hyperparams agents/rl/hyperparams/ablations/sb3_cleanrl_vf.yml \
#       --out out/ablation_vf
# docs/results.md (0.6.0) has the result; from_scratch.yml keeps SB3's defaults.
tcenv/Acceleration-v1:
  n_envs: 16
  n_timesteps: !!float 5.0e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 1024
  n_epochs: 4
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_2.5e-4
  ent_coef: 0.01
  clip_range: 0.2
  clip_range_vf: 0.2
