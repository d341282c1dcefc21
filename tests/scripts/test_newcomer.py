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


def test_evaluate_runs_each_set_on_its_vehicles_where_the_id_drives_many(tmp_path, monkeypatch):
    import numpy as np

    import agents.rl.evaluation as evaluation
    from agents.rl.validation import FLEET_TEST_SIZE, FLEET_VALIDATION_SIZE

    nc = load_script("newcomer")
    run = nc.train("tcenv/Acceleration-v5", seed=0, n_envs=1, timesteps=2048, every=1024, out=tmp_path)
    seen = []

    def times(policy, es, cfg):  # half the limit: reached, at twice the oracle's time below
        seen.append((es.name, len(es), len(es.groups())))
        return es.limits * 0.5

    monkeypatch.setattr(evaluation, "policy_times", times)
    monkeypatch.setattr(evaluation, "set_oracle_times", lambda es, cfg: es.limits * 0.25)
    record = nc.evaluate(run)
    # every checkpoint on the validation set of many vehicles, the last model on the suites and the test set
    assert [s[:2] for s in seen] == [("validation", FLEET_VALIDATION_SIZE)] * 2 + [
        ("default", 10), ("heldout", 6), ("test", FLEET_TEST_SIZE)]
    assert seen[0][2] > 1 and seen[-1][2] > 1 and seen[2][2] == 1  # the suites on the id's preset alone
    for f in [*record["curve"], *record["final"].values()]:
        assert f["gap_of_mean_pct"] == 100.0 and f["mean_scenario_gap_pct"] == 100.0 and f["failed"] == 0
    # twice the oracle's time is over issue 27's 10 % on every scenario of every set
    assert [f["over_goal"] for f in record["final"].values()] == [10, 6, FLEET_TEST_SIZE]
    assert np.isclose(record["final"]["test"]["worst_scenario_gap_pct"], 100.0)


def test_a_newcomer_may_change_n_steps_batch_size_and_gamma_only(tmp_path):
    import pytest
    from stable_baselines3 import PPO

    nc = load_script("newcomer")
    run = nc.train("tcenv/Acceleration-v3", seed=0, n_envs=2, timesteps=512, every=256, out=tmp_path,
                   ppo={"n_steps": 128, "batch_size": 32, "gamma": 0.995})
    record = json.loads((run / "record.json").read_text())
    # two rollouts of 2 x 128 steps; the record names the changes, the model has them and SB3's other defaults
    assert record["timesteps"] == 512 and record["ppo_changes"] == {"n_steps": 128, "batch_size": 32, "gamma": 0.995}
    model = PPO.load(run / "checkpoints" / "model_512", device="cpu")
    assert (model.n_steps, model.batch_size, model.gamma) == (128, 32, 0.995)
    assert model.n_epochs == inspect.signature(PPO.__init__).parameters["n_epochs"].default
    with pytest.raises(ValueError, match="ent_coef"):
        nc.train("tcenv/Acceleration-v3", seed=0, n_envs=1, timesteps=256, every=256, out=tmp_path,
                 ppo={"n_steps": 128, "ent_coef": 0.01})
