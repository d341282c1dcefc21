"""scripts/newcomer.py: a newcomer's run is SB3 PPO with SB3's own defaults on make_vec_env of the id."""

import inspect
import json

from extras import require
from script_module import load_script

require("stable_baselines3")


def test_a_newcomer_run_has_sb3s_defaults_and_records_its_checkpoints(tmp_path):
    import stable_baselines3
    import torch
    from stable_baselines3 import PPO

    nc = load_script("newcomer")
    run = nc.train("tcenv/Acceleration-v3", seed=1, n_envs=2, timesteps=4096, every=2048, out=tmp_path)
    record = json.loads((run / "record.json").read_text())
    # one rollout of SB3's default 2048 steps per env: 4096 steps, a checkpoint every 2048
    assert record["timesteps"] == 4096 and record["n_envs"] == 2
    assert [c["timesteps"] for c in record["checkpoints"]] == [2048, 4096]
    assert record["libraries"]["stable_baselines3"] == stable_baselines3.__version__
    assert record["libraries"]["torch_cpu_capability"] == torch.backends.cpu.get_cpu_capability()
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


def test_the_table_gives_medians_over_the_seeds_and_each_seeds_last_validation(tmp_path):
    nc = load_script("newcomer")

    def figures(gap, failed=0, over=0):
        return {"gap_of_mean_pct": gap, "mean_scenario_gap_pct": 2 * gap, "failed": failed, "over_goal": over}

    # three seeds of one ablation, written out of seed order, and a run not yet evaluated (no "final")
    for seed, gap in ((2, 8.0), (0, 1.0), (1, 2.0)):
        curve = [{"timesteps": 500_000, "wall_s": 600.0, **figures(10.0)},
                 {"timesteps": 1_000_000, "wall_s": 1200.0, **figures(gap / 2)}]
        final = {"default": figures(gap), "heldout": figures(gap + 1, over=seed), "test": figures(gap + 2, seed)}
        record = {"env_id": "tcenv/Acceleration-v6", "seed": seed, "steps_per_s": 400.0 + seed,
                  "config_overrides": None, "ppo_changes": {"n_steps": 256}, "curve": curve, "final": final}
        (tmp_path / f"run{2 - seed}").mkdir()
        (tmp_path / f"run{2 - seed}" / "record.json").write_text(json.dumps(record))
    (tmp_path / "unevaluated").mkdir()
    (tmp_path / "unevaluated" / "record.json").write_text(json.dumps({"env_id": "tcenv/Acceleration-v6"}))
    header, rule, row = nc.table(tmp_path).splitlines()
    assert header.count("|") == rule.count("|") == row.count("|")
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[:3] == ["tcenv/Acceleration-v6 n_steps=256", "3", "401"]
    # within 5 % (mean per-scenario gap 2 * gap / 2 = gap) at 1 M steps, 20 min, for seeds 0 and 1 only
    assert cells[3].startswith("2/3 seeds") and cells[3].count("seeds") == 3
    assert cells[4] == "+1.00 / +2.00 / +8.00 %"  # each seed's last validation, in seed order
    assert cells[5:8] == ["+2.00 % / +4.00 %", "+3.00 % / +6.00 %", "+4.00 % / +8.00 %"]  # medians: seed 1's
    assert cells[8:] == ["0/0/0, 0/0/0, 0/1/2", "0/0/0, 0/1/2, 0/0/0"]
