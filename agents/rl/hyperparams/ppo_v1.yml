# PPO hyperparameters of the shipped v1 policy in the RL Zoo format, read by `tcenv train` (agents/rl/training.py):
#   tcenv train --out runs/ppo_v1 --seed 0
# RL Zoo reads only the env-id entry: `python -m rl_zoo3.train --algo ppo --env tcenv/Acceleration-v1
# --gym-packages tcenv -conf agents/rl/hyperparams/ppo_v1.yml` trains PPO from scratch with these settings,
# without the warm start of the `tcenv:` entry (from_scratch.yml holds the from-scratch settings).
# v1's defaults are the training distribution: relative gear actions, the TCU protections, randomised
# grade, soil, payload, start and target speed, potential-based shaping with shaping_gamma = 1
# (tcenv.envs.config.V1_DEFAULTS); env_kwargs.config would override them.
tcenv/Acceleration-v1:
  n_envs: 64
  n_timesteps: !!float 6.0e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  # 32k-step rollouts (several hundred episodes) in minibatches of 4096: what PPO changes on a good clone is
  # a few tenths of a per cent of the time to target, so each update averages over many episodes. 0.5.0's
  # 8k-step rollouts over 1.5 M steps stopped improving on validation after 0.4 M steps (docs/results.md,
  # 0.6.0; rollout size and run length were changed together)
  n_steps: 512
  batch_size: 4096
  n_epochs: 5
  # the shaped reward is dense (the step's gain of speed), so a 10 s horizon sees what a shift costs
  gamma: 0.99
  gae_lambda: 0.95
  # fine-tuning a good clone: small steps, decaying to zero, so that a good phase is not undone later
  learning_rate: lin_1e-4
  ent_coef: 0.0
  clip_range: 0.1
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))"

# tcenv's own settings (RL Zoo reads only the env-id entry above)
tcenv:
  relative_gear: true
  # warm start (agents/rl/pretrain.py): behaviour clone of the envelope-search policy (the tractive
  # envelope's schedule tuned per scenario in the simulator, under the env's protections) on scenarios drawn
  # from the training distribution, then DAgger rounds in which the clone drives and the teacher labels
  # what it reaches
  pretrain_teacher: "envelope-search"
  pretrain_scenarios: 256
  pretrain_epochs: 30
  pretrain_dagger_rounds: 8
  pretrain_dagger_epochs: 10
  # PPO steps with the policy frozen, so that the value function fits the clone before it steers updates
  critic_warmup_steps: 65536
