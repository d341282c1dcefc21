"""The reinforcement-learning stack (training extra: stable-baselines3 and torch).

``sb3_vec_env`` hands the native vector env to Stable-Baselines3, ``pretrain`` is the behaviour-clone
and DAgger warm start, ``training`` the reproducible PPO run behind ``tcenv train``, ``ppo`` loads a
trained model as a ``Policy``. ``hyperparams/`` holds the RL-Zoo-format YAML, ``models/`` the shipped
model.
"""
