"""scripts/newcomer.py: a newcomer's run is SB3 PPO with SB3's own defaults on make_vec_env of the id."""

import inspect
import json

from extras import require
from script_module import load_script

require("stable_baselines3")


def test_a_newcomer_run_has_sb3s_defaults_and_records_its_checkpoints(tmp_path):
    from stable_baselines3 import PPO

    nc = load_script("newcomer")
    run = nc.train("tcenv/Acceleration-v3", seed=1, n_envs=2, timesteps=4096, every=2048, out=tmp_path)
    record = json.loads((run / "record.json").read_text())
    # one rollout of SB3's default 2048 steps per env: 4096 steps, a checkpoint every 2048
    assert record["timesteps"] == 4096 and record["n_envs"] == 2
    assert [c["timesteps"] for c in record["checkpoints"]] == [2048, 4096]
    model = PPO.load(run / "checkpoints" / "model_4096", device="cpu")
    defaults = {k: p.default for k, p in inspect.signature(PPO.__init__).parameters.items()
                if k in ("n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "ent_coef", "vf_coef")}
    assert {k: getattr(model, k) for k in defaults} == defaults
    assert model.learning_rate == inspect.signature(PPO.__init__).parameters["learning_rate"].default
    assert model.observation_space.shape == (26,)
    # the id's own defaults reached the envs: v3's two throttle levels
    assert list(model.action_space.nvec) == [3, 2, 2]
