"""RLlib (new API stack): PPO on the newest id through ``register_env``, on a remote env runner.

The ray extra (``pip install -e '.[ray]'``); CI's interop stage runs it with the gymnasium that ray pins.
"""

import math

from extras import require

require("ray")
ppo = require("ray.rllib.algorithms.ppo")
tune_registry = require("ray.tune.registry")

from tcenv.envs.creator import make_env  # noqa: E402
from tcenv.envs.registration import NEWEST_ENV_ID  # noqa: E402


def test_the_creator_makes_the_newest_id_or_the_one_named():
    assert make_env({}).spec.id == NEWEST_ENV_ID
    env = make_env({"id": "tcenv/AccelerationContinuous-v1", "config": {"suite": "default"}})
    assert env.spec.id == "tcenv/AccelerationContinuous-v1" and env.unwrapped.config.suite == "default"


def test_rllib_ppo_trains_two_iterations_on_a_remote_env_runner():
    import ray

    # the creator goes to the remote runner by reference (tcenv.envs.creator), as a user's would
    tune_registry.register_env("tcenv-newest", make_env)
    assert not ray.is_initialized(), "an earlier test left its Ray instance up"
    ray.init(num_cpus=2, log_to_driver=False)
    try:
        config = (
            ppo.PPOConfig()
            .environment("tcenv-newest", env_config={})
            # one remote runner with 4 envs; 600 steps each per iteration, the longest episode
            .env_runners(num_env_runners=1, num_envs_per_env_runner=4)
            .training(train_batch_size_per_learner=2400, minibatch_size=600, num_epochs=1)
            .debugging(seed=0)
        )
        algo = config.build_algo()
        try:
            results = [algo.train() for _ in range(2)]
        finally:
            algo.stop()
    finally:
        ray.shutdown()
    assert [r["training_iteration"] for r in results] == [1, 2]
    runners = results[-1]["env_runners"]
    assert runners["num_episodes_lifetime"] >= 4  # every env finished an episode
    ret = runners["episode_return_mean"]
    # the undiscounted return is minus the episode's time plus the telescoped shaping: at most 60 s of -0.1 steps
    assert math.isfinite(ret) and -200.0 < ret < 50.0
    assert results[-1]["num_env_steps_sampled_lifetime"] >= 4800
