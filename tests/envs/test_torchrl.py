"""TorchRL consumes the v1 envs: ``check_env_specs`` single and batched, with a rollout.

TorchRL reads ``info`` into specs from a dummy rollout and stacks the values of a batch; v1's info is
numbers only, each of one type for the whole episode. (v0's single env gives ``target_time_s`` None
before the target, which TorchRL's batched reader cannot stack: use v1 there.)
"""

import numpy as np
import pytest

torchrl_envs = pytest.importorskip("torchrl.envs")
from torchrl.envs.utils import check_env_specs  # noqa: E402

import tcenv  # noqa: E402,F401  (registers the ids)


@pytest.mark.parametrize("env_id", ["tcenv/Acceleration-v1", "tcenv/AccelerationContinuous-v1"])
def test_single_env_passes_check_env_specs(env_id):
    env = torchrl_envs.GymEnv(env_id, categorical_action_encoding=True)
    check_env_specs(env)
    td = env.rollout(30)
    assert td["next", "reward"].shape == (30, 1)
    assert np.isfinite(td["next", "reward"].numpy()).all()


# batched: TorchRL steps gymnasium's AsyncVectorEnv, whose worker processes import nothing by themselves; the
# "module:id" form makes gymnasium import tcenv there (a bare id fails with "Namespace tcenv not found")
@pytest.mark.parametrize("env_id", ["tcenv:tcenv/Acceleration-v1", "tcenv:tcenv/AccelerationContinuous-v1"])
def test_batched_env_passes_check_env_specs(env_id):
    env = torchrl_envs.GymEnv(env_id, num_envs=3, categorical_action_encoding=True)
    check_env_specs(env)
    td = env.rollout(30)
    assert td.batch_size == (3, 30)
    assert td["next", "time_s"].shape == (3, 30)
    assert np.isfinite(td["next", "reward"].numpy()).all()


@pytest.mark.parametrize("info", ["thin", "none"])
def test_native_vector_env_with_same_step_autoreset_passes_check_env_specs(info):
    """``GymWrapper`` of the native vector env (scripts/torchrl_ppo.py's): its final observation at episode ends.

    A 3 s budget ends every row in the same step (the case that once gave a 2-D ``final_obs``); at an end
    ``("next", "observation")`` is the episode's last observation and the next step starts from a reset one.
    """
    from gymnasium.vector import AutoresetMode

    from tcenv.envs.creator import make_vector_env

    venv = make_vector_env("tcenv/Acceleration-v3", 3, {"time_budget_s": 3.0, "action_shape": "joint", "info": info},
                           AutoresetMode.SAME_STEP)
    env = torchrl_envs.GymWrapper(venv, categorical_action_encoding=True)
    check_env_specs(env)
    td = env.rollout(20, break_when_any_done=False)
    done = td["next", "done"].squeeze(-1).numpy()
    assert done[:, 5].all() and done.sum() == 3 * 3  # 6 steps of 0.5 s per episode
    nxt, cur = td["next", "observation"][:, :-1].numpy(), td["observation"][:, 1:].numpy()
    same = (nxt == cur).all(-1)
    assert same[~done[:, :-1]].all() and not same[done[:, :-1]].any()
