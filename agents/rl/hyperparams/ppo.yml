# PPO hyperparameters for tcenv in the RL Zoo format, read by `tcenv train` (agents/rl/training.py):
#   python -m rl_zoo3.train --algo ppo --env tcenv/Acceleration-v0 --gym-packages tcenv -conf agents/rl/hyperparams/ppo.yml
# also runs with it, but RL Zoo reads only the env-id entry: it trains plain PPO with absolute gear
# actions, without the warm start of the `tcenv:` entry. env_kwargs.config is the EnvConfig of training.
# These settings produced the shipped model (scripts/train_ppo.py, seed 0); docs/results.md has its record.
tcenv/Acceleration-v0:
  n_envs: 64
  n_timesteps: !!float 1.0e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  gamma: 0.999
  gae_lambda: 0.95
  # fine-tuning a good clone: small steps, decaying to zero, so a good phase is not undone later
  learning_rate: lin_3e-5
  ent_coef: 0.0
  clip_range: 0.1
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_kwargs:
    config:
      randomize: true
      random_grade_pct: [0.0, 40.0]
      random_soils: ["road", "soft"]
      random_payload_kg: [0.0, 8000.0]
      random_start_speed_kmh: [0.0, 30.0]
      random_target_speed_kmh: [12.0, 80.0]
      # targets below 95 % of the steady top speed on the drawn grade and soil (default): every episode
      # can reach its target; half the episodes start at rest, as most suite scenarios do
      random_target_top_speed_fraction: 0.95
      random_standing_start_probability: 0.5
      # dense potential-based shaping (Phi = -(v_target - v)/a_ref, gamma as the agent's): without it every
      # early episode returns -60 (stall or time limit) and PPO sees no gradient; it leaves the optimum unchanged
      shaping: true
      shaping_gamma: 0.999
      shaping_accel_m_s2: 1.0

# tcenv's own settings (RL Zoo reads only the env-id entry above): the agent acts down/hold/up on the gear
# instead of choosing an absolute gear (see agents.rl.sb3_vec_env.NativeVecEnv)
tcenv:
  relative_gear: true
  # warm start (agents/rl/pretrain.py): behaviour clone of the envelope-search policy (the tractive
  # envelope's schedule tuned per scenario in the simulator, ~50 runs a scenario) on scenarios drawn from
  # the training ranges above, then DAgger rounds in which the clone drives and the teacher labels what
  # it reaches
  pretrain_teacher: "envelope-search"
  pretrain_scenarios: 256
  pretrain_epochs: 30
  pretrain_dagger_rounds: 8
  pretrain_dagger_epochs: 10
  # PPO steps with the policy frozen, so that the value function fits the clone before it steers updates
  critic_warmup_steps: 65536
