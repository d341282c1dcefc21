"""scripts/from_scratch.py: its hyperparameter files, its table, and its validation of saved runs."""

import inspect
import json
from pathlib import Path

import numpy as np
import pytest
from extras import require
from script_module import load_script

require("stable_baselines3")

ROOT = Path(__file__).resolve().parents[2]
ABLATION = ROOT / "agents" / "rl" / "hyperparams" / "ablations" / "sb3_cleanrl_vf.yml"


def _script():
    return load_script("from_scratch")


def test_v3s_recipe_file_has_v1s_settings():
    fs = _script()
    v1, v3 = fs.hyperparameters("ppo"), fs.hyperparameters("ppo", env_id="tcenv/Acceleration-v3")
    assert v3 == v1 and fs.RECIPE_FILES[("ppo", "tcenv/Acceleration-v3")] == "from_scratch_v3.yml"
    # v4's, v5's and v6's recipes are v3's settings on their ids (the recipe is not what v4-v6 change)
    for env_id in ("tcenv/Acceleration-v4", "tcenv/Acceleration-v5", "tcenv/Acceleration-v6"):
        assert fs.hyperparameters("ppo", env_id=env_id) == v3


def test_the_rate_ablation_changes_the_rate_only_and_every_ablation_file_holds_ppos_keys():
    import yaml
    from stable_baselines3 import PPO

    fs = _script()
    for version in (3, 6):
        env_id = f"tcenv/Acceleration-v{version}"
        recipe = fs.hyperparameters("ppo", env_id=env_id)
        lr = fs.hyperparameters("ppo", ROOT / f"agents/rl/hyperparams/ablations/v{version}_lr_1e-3.yml", env_id)
        assert {k: v for k, v in lr.items() if recipe.get(k) != v} == {"learning_rate": 1e-3}
    # every ablation file is an RL Zoo entry whose keys SB3's PPO takes (the vector size, length, policy and
    # normalisation are RL Zoo's own keys)
    accepted = set(inspect.signature(PPO).parameters)
    zoo_keys = {"n_envs", "n_timesteps", "policy", "normalize", "env_kwargs"}
    for path in sorted((ROOT / "agents/rl/hyperparams/ablations").glob("*.yml")):
        for env_id, entry in yaml.safe_load(path.read_text()).items():
            assert set(entry) - zoo_keys <= accepted, (path.name, env_id)


def test_checkpoints_are_checked():
    fs = _script()
    assert fs._checkpoints("1e6, 2e6") == (1_000_000, 2_000_000) and fs._checkpoints("") == ()
    for bad in ("1M", "0"):
        with pytest.raises(SystemExit, match="--checkpoints"):
            fs._checkpoints(bad)


def test_final_sets_are_checked():
    fs = _script()
    assert fs._final_sets("default, heldout") == ("default", "heldout")
    for bad in ("default,validation", ""):
        with pytest.raises(SystemExit, match="allowed a comma-separated choice of default, heldout, test"):
            fs._final_sets(bad)


def test_hyperparams_file_replaces_the_algorithms_own():
    fs = _script()
    own = fs.hyperparameters("ppo")
    assert (own["n_steps"], own["batch_size"]) == (128, 1024) and "clip_range_vf" not in own
    abl = fs.hyperparameters("ppo", ABLATION)
    assert abl["clip_range_vf"] == 0.2 and abl["n_epochs"] == 4 and abl["ent_coef"] == 0.01
    # RL Zoo's "lin_" schedule: SB3 calls it with the remaining progress, 1 at the start and 0 at the end
    assert abl["learning_rate"](1.0) == 2.5e-4 and abl["learning_rate"](0.0) == 0.0
    assert abl["normalize"] == {"norm_obs": True, "norm_reward": False}


@pytest.mark.parametrize("path", sorted(ABLATION.parent.glob("*.yml")), ids=lambda p: p.stem)
def test_every_ablation_file_is_an_rl_zoo_entry_of_a_registered_id_that_sb3_accepts(path):
    import gymnasium as gym
    import yaml
    from stable_baselines3 import PPO

    import tcenv  # noqa: F401

    fs = _script()
    (env_id,) = yaml.safe_load(path.read_text())  # one entry, under an id the env registers
    assert env_id in gym.registry
    hp = fs.hyperparameters("ppo", path, env_id)
    # what train() takes out before the rest goes to the algorithm's constructor
    assert int(hp.pop("n_envs")) >= 1 and float(hp.pop("n_timesteps")) > 0 and hp.pop("policy") == "MlpPolicy"
    hp.pop("normalize")
    unknown = set(hp) - set(inspect.signature(PPO.__init__).parameters)
    assert not unknown, f"{path.name}: not PPO arguments: {sorted(unknown)}"
    assert not isinstance(hp.get("learning_rate"), str)  # RL Zoo's "lin_" strings are parsed to schedules


def test_table_names_the_env_version_and_an_ablations_overrides(tmp_path):
    fs = _script()
    figures = {"gap_mean_time_pct": 1.234, "mean_scenario_gap_pct": -0.5, "failed": 1}
    suites = {s: figures for s in ("default", "heldout")}
    for name, overrides, hp in (("a", {}, "from_scratch.yml"), ("b", {"shaping_potential": "envelope"}, None),
                                ("c", {}, str(ABLATION))):
        (tmp_path / name).mkdir()
        (tmp_path / name / "record.json").write_text(json.dumps(
            {"algo": "sb3-ppo", "env_id": "tcenv/Acceleration-v1", "config_overrides": overrides, "seed": 3,
             "timesteps": 1234567, "total_wall_s": 600.0, "suites": suites, "hyperparams": hp}))
    rows = fs.table(tmp_path).splitlines()
    # a record before 0.15.0 has no test set: "-" there
    assert rows[2] == ("| sb3-ppo | v1 | 3 | 1,234,567 | 10.0 min | +1.23 % / -0.50 % / 1 | +1.23 % / -0.50 % / 1 "
                       "| - |")
    assert rows[3].startswith("| sb3-ppo | v1 shaping_potential=envelope | 3 |")
    assert rows[4].startswith("| sb3-ppo (sb3_cleanrl_vf) | v1 | 3 |")  # an ablation names its file
    record = json.loads((tmp_path / "a" / "record.json").read_text())
    assert fs._algo_label({**record, "weight_average_decay": 0.95}) == "sb3-ppo (weight average 0.95)"
    # v3's own recipe file is no ablation; its test set is a column
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "record.json").write_text(json.dumps(
        {"algo": "sb3-ppo", "env_id": "tcenv/Acceleration-v3", "config_overrides": {}, "seed": 0, "timesteps": 10,
         "total_wall_s": 60.0, "suites": {**suites, "test": {**figures, "failed": 9}},
         "hyperparams": "from_scratch_v3.yml"}))
    assert fs.table(tmp_path).splitlines()[5] == ("| sb3-ppo | v3 | 0 | 10 | 1.0 min | +1.23 % / -0.50 % / 1 | "
                                                  "+1.23 % / -0.50 % / 1 | +1.23 % / -0.50 % / 9 |")
    # no record kept a step budget's model: no second table; one that did gets a row per budget
    assert fs.checkpoint_table(tmp_path) == ""
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "record.json").write_text(json.dumps(
        {"algo": "sb3-ppo", "env_id": "tcenv/Acceleration-v3", "config_overrides": {"action_shape": "joint"},
         "seed": 1, "timesteps": 10, "total_wall_s": 60.0, "suites": suites, "hyperparams": str(ABLATION),
         "checkpoints": [{"budget_timesteps": 1000000, "timesteps": 1000064, "wall_s": 150.0,
                          "best_timesteps": 800000, "validation_best_mean_scenario_gap_pct": 2.5, "suites": suites}]}))
    assert fs.checkpoint_table(tmp_path).splitlines()[2] == (
        "| sb3-ppo (sb3_cleanrl_vf) | v3 action_shape=joint | 1 | 1,000,000 | 800,000 | 2.5 min | +2.50 % | "
        "+1.23 % / -0.50 % / 1 | +1.23 % / -0.50 % / 1 | - |")


def test_validate_runs_a_best_model_on_the_validation_set_of_the_given_overrides(tmp_path, monkeypatch):
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.rl import training
    from tcenv.config.scenario import Scenario

    fs = _script()
    venv = VecNormalize(make_vec_env("tcenv/Acceleration-v1", n_envs=2, seed=0), norm_reward=False)
    PPO("MlpPolicy", venv, n_steps=64, batch_size=64, seed=0, device="cpu").save(tmp_path / "best_model.zip")
    venv.save(str(tmp_path / "vecnormalize.pkl"))
    (tmp_path / "record.json").write_text(json.dumps({"algo": "sb3-ppo"}))
    drawn_for = []
    # 100 km/h in 5 s cannot be reached: a failure, counted at its 5 s limit
    scenarios = [Scenario(target_speed_kmh=10.0), Scenario(target_speed_kmh=100.0, time_limit_s=5.0)]
    monkeypatch.setattr(fs, "validation_scenarios", lambda config: drawn_for.append(config) or scenarios)
    monkeypatch.setattr(training, "oracle_times", lambda sc, config: np.array([2.0, 4.0]))
    f = fs.validation_figures(tmp_path, {"random_target_first_probability": 0.5})
    assert drawn_for[0].random_target_first_probability == 0.5 and drawn_for[0].protections  # v1 + the overrides
    assert f["failed"] == 1 and f["oracle_mean_time_s"] == 3.0
    first = 2.0 * f["mean_time_s"] - 5.0  # the reached scenario's time
    assert 0.0 < first < 60.0
    assert f["gap_mean_time_pct"] == pytest.approx(100.0 * (f["mean_time_s"] / 3.0 - 1.0))
    assert f["mean_scenario_gap_pct"] == pytest.approx(50.0 * (first / 2.0 - 1.0 + 5.0 / 4.0 - 1.0))


@pytest.mark.parametrize(("select_on", "chosen"), [("mean_scenario_gap", 3), ("mean_time", 2)])
def test_train_keeps_the_model_best_by_the_chosen_validation_figure(tmp_path, monkeypatch, select_on, chosen):
    from tcenv.config.scenario import Scenario

    fs = _script()
    hp = tmp_path / "tiny.yml"
    hp.write_text("tcenv/Acceleration-v1:\n  n_envs: 1\n  n_timesteps: 192\n  policy: 'MlpPolicy'\n"
                  "  normalize: \"{'norm_obs': True, 'norm_reward': False}\"\n  n_steps: 64\n  batch_size: 64\n")
    scenarios = [Scenario(target_speed_kmh=10.0), Scenario(target_speed_kmh=60.0)]
    oracle = np.array([2.0, 20.0])
    # by evaluation: mean times 16.0, 12.0 and 13.1 s; mean per-scenario gaps 25 %, 27.5 % and 15 %
    scripted = iter([np.array([2.0, 30.0]), np.array([3.0, 21.0]), np.array([2.2, 24.0])])
    from agents.rl.validation import EvaluationSet
    from tcenv.config.presets import load_preset

    monkeypatch.setattr(fs, "evaluation_set", lambda config: EvaluationSet.on_vehicle(
        "validation", load_preset("paper-14t"), scenarios))
    monkeypatch.setattr(fs, "set_oracle_times", lambda es, config: oracle)
    monkeypatch.setattr(fs, "policy_times", lambda policy, es, config: next(scripted))
    monkeypatch.setattr(fs, "suite_figures", lambda policy, config, sets: {})
    rec = fs.train("ppo", 0, 10.0, 64, tmp_path / "run", hyperparams=hp, select_on=select_on, checkpoints=(100,))
    assert rec["selected_on"] == select_on and rec["best_timesteps"] == 64 * chosen
    # the record names torch's CPU kernels: another set trains another policy from the same seed (0.29.0)
    import torch

    assert rec["libraries"]["torch_cpu_capability"] == torch.backends.cpu.get_cpu_capability()
    # a 100-step budget ends at the second evaluation (128 steps): the better of the first two by the figure
    (ck,) = rec["checkpoints"]
    by_then = {"mean_scenario_gap": 1, "mean_time": 2}[select_on]
    assert (ck["budget_timesteps"], ck["timesteps"], ck["best_timesteps"]) == (100, 128, 64 * by_then)
    assert ck["validation_best_mean_scenario_gap_pct"] == pytest.approx([25.0, 27.5][by_then - 1])
    assert ck["suites"] == {}
    assert (tmp_path / "run" / "checkpoint_100_best_model.zip").is_file()
    assert (tmp_path / "run" / "checkpoint_100_vecnormalize.pkl").is_file()
    assert rec["validation_best_mean_time_s"] == pytest.approx([16.0, 12.0, 13.1][chosen - 1])
    assert rec["validation_best_mean_scenario_gap_pct"] == pytest.approx([25.0, 27.5, 15.0][chosen - 1])
    curve = (tmp_path / "run" / "learning_curve.csv").read_text().splitlines()
    assert curve[0].endswith("validation_mean_scenario_gap_pct") and len(curve) == 4
    with pytest.raises(ValueError, match="select_on = 'fastest'"):
        fs.train("ppo", 0, 10.0, 64, tmp_path / "bad", hyperparams=hp, select_on="fastest")


def test_train_keeps_the_model_best_on_its_own_and_the_other_validation_sets_together(tmp_path, monkeypatch):
    """``also_validate``: the kept model is the best on the joined sets, every scenario counting alike, not the
    best on the run's own set; the curve and the record have each set's figure too."""
    from agents.rl.validation import EvaluationSet
    from tcenv.config.presets import load_preset
    from tcenv.config.scenario import Scenario

    fs = _script()
    hp = tmp_path / "tiny.yml"
    hp.write_text("tcenv/Acceleration-v1:\n  n_envs: 1\n  n_timesteps: 192\n  policy: 'MlpPolicy'\n"
                  "  normalize: \"{'norm_obs': True, 'norm_reward': False}\"\n  n_steps: 64\n  batch_size: 64\n")
    scenarios = [Scenario(target_speed_kmh=10.0), Scenario(target_speed_kmh=60.0)]
    oracle = {"paper-14t": [2.0, 20.0], "fmtv": [4.0, 40.0]}
    monkeypatch.setattr(fs, "evaluation_set", lambda config: EvaluationSet.on_vehicle(
        "validation", load_preset(config.preset), scenarios))
    monkeypatch.setattr(fs, "set_oracle_times", lambda es, config: np.array(oracle[config.preset]))
    ran_on = []
    # per-scenario gaps by evaluation, paper-14t's two then fmtv's two (the second fmtv run fails at its 60 s
    # limit): 0, 0, +100, +50 % (joint 37.5 %); +20, +20, +10, +10 % (15 %); +10, +10, +50, +50 % (30 %)
    scripted = iter([np.array([2.0, 20.0, 8.0, 60.0]), np.array([2.4, 24.0, 4.4, 44.0]),
                     np.array([2.2, 22.0, 6.0, 60.0])])
    monkeypatch.setattr(fs, "policy_times", lambda policy, es, config: ran_on.append(es) or next(scripted))
    monkeypatch.setattr(fs, "suite_figures", lambda policy, config, sets: {})
    rec = fs.train("ppo", 0, 10.0, 64, tmp_path / "run", hyperparams=hp, select_on="mean_scenario_gap",
                   checkpoints=(), also_validate=({"preset": "fmtv"},))
    assert [v.name for v in ran_on[0].vehicles] == ["paper-14t", "paper-14t", "fmtv", "fmtv"]
    # the joint figure chooses the second evaluation; paper-14t's alone would have kept the first
    assert rec["best_timesteps"] == 128 and rec["validation_best_mean_scenario_gap_pct"] == pytest.approx(15.0)
    assert rec["validation_best_mean_scenario_gap_pct_by_set"] == pytest.approx({"paper-14t": 20.0, "fmtv": 10.0})
    assert rec["validation_oracle_mean_time_s"] == pytest.approx(16.5)
    assert rec["validation_sets"] == [
        {"label": "paper-14t", "overrides": {}, "scenarios": 2, "oracle_mean_time_s": 11.0},
        {"label": "fmtv", "overrides": {"preset": "fmtv"}, "scenarios": 2, "oracle_mean_time_s": 22.0}]
    import csv

    rows = list(csv.DictReader((tmp_path / "run" / "learning_curve.csv").open()))
    assert [float(r["validation_mean_scenario_gap_pct"]) for r in rows] == pytest.approx([37.5, 15.0, 30.0])
    assert [float(r["validation_fmtv_mean_scenario_gap_pct"]) for r in rows] == pytest.approx([75.0, 10.0, 50.0])
    assert [int(r["validation_fmtv_reached"]) for r in rows] == [1, 2, 1]
    assert [int(r["validation_reached"]) for r in rows] == [3, 4, 3]
    assert "| sb3-ppo (tiny) (validated on paper-14t + fmtv) | v1 | 0 |" in fs.table(tmp_path)
    with pytest.raises(ValueError, match=r"repeat one"):  # a set twice would weigh its scenarios twice
        fs.train("ppo", 0, 10.0, 64, tmp_path / "twice", hyperparams=hp, also_validate=({"preset": "paper-14t"},))


def test_train_validates_and_keeps_the_weight_average_and_trains_on_the_live_weights(tmp_path, monkeypatch):
    import copy

    import torch
    from stable_baselines3 import PPO

    from agents.rl.validation import EvaluationSet
    from tcenv.config.presets import load_preset
    from tcenv.config.scenario import Scenario

    fs = _script()
    hp = tmp_path / "tiny.yml"
    hp.write_text("tcenv/Acceleration-v1:\n  n_envs: 1\n  n_timesteps: 192\n  policy: 'MlpPolicy'\n"
                  "  normalize: \"{'norm_obs': True, 'norm_reward': False}\"\n  n_steps: 64\n  batch_size: 64\n")
    monkeypatch.setattr(fs, "evaluation_set", lambda config: EvaluationSet.on_vehicle(
        "validation", load_preset("paper-14t"), [Scenario(target_speed_kmh=10.0)]))
    monkeypatch.setattr(fs, "set_oracle_times", lambda es, config: np.array([2.0]))
    # each evaluation runs the live weights, then the average; the average's third figure is the best
    scripted = iter(np.array([t]) for t in (3.0, 3.0, 2.6, 2.8, 2.4, 2.2))
    monkeypatch.setattr(fs, "policy_times", lambda policy, es, config: next(scripted))
    monkeypatch.setattr(fs, "suite_figures", lambda policy, config, sets: {})
    evaluated, before, after = [], [], []
    sb3_policy = fs._sb3_policy

    def evaluated_weights(model, *args):
        evaluated.append(copy.deepcopy(model.policy.state_dict()))
        return sb3_policy(model, *args)

    ppo_train = PPO.train

    def recorded_train(self):
        before.append(copy.deepcopy(self.policy.state_dict()))
        ppo_train(self)
        after.append(copy.deepcopy(self.policy.state_dict()))

    monkeypatch.setattr(fs, "_sb3_policy", evaluated_weights)
    monkeypatch.setattr(PPO, "train", recorded_train)
    rec = fs.train("ppo", 0, 10.0, 64, tmp_path / "run", hyperparams=hp, select_on="mean_scenario_gap",
                   checkpoints=(), average_decay=0.25)
    assert rec["weight_average_decay"] == 0.25 and rec["best_timesteps"] == 192 and len(after) == 3
    curve = (tmp_path / "run" / "learning_curve.csv").read_text().splitlines()
    assert curve[0].split(",")[-2:] == ["validation_mean_scenario_gap_pct", "live_validation_mean_scenario_gap_pct"]
    assert [float(x) for row in curve[1:] for x in row.split(",")[-2:]] == pytest.approx([50, 50, 40, 30, 10, 20])
    live, evaluated = evaluated[0:6:2], evaluated[1:6:2]  # the seventh: the kept model's final sets
    kept_policy = PPO.load(tmp_path / "run" / "best_model.zip", device="cpu").policy
    kept, params = kept_policy.state_dict(), [k for k, _ in kept_policy.named_parameters()]
    for k in params:
        # at 64 steps nothing is averaged yet (the live initial weights); at 128 the first update's weights;
        # at 192 the EMA of the first two: 0.25 * W1 + 0.75 * W2
        assert torch.equal(evaluated[0][k], before[0][k]) and torch.equal(evaluated[1][k], after[0][k])
        assert torch.equal(live[1][k], after[0][k]) and torch.equal(live[2][k], after[1][k])
        ema = 0.25 * after[0][k] + 0.75 * after[1][k]
        assert torch.allclose(evaluated[2][k], ema) and torch.allclose(kept[k], ema)
        # the training goes on from its own weights, not the average swapped in for the evaluation between
        assert torch.equal(before[2][k], after[1][k])
    assert any(not torch.allclose(kept[k], after[1][k]) for k in params)


def test_train_settles_the_learning_rate_after_the_first_validation_within_2_pct(tmp_path, monkeypatch):
    from stable_baselines3 import PPO

    from agents.rl.validation import EvaluationSet
    from tcenv.config.presets import load_preset
    from tcenv.config.scenario import Scenario

    fs = _script()
    hp = tmp_path / "tiny.yml"
    hp.write_text("tcenv/Acceleration-v1:\n  n_envs: 1\n  n_timesteps: 256\n  policy: 'MlpPolicy'\n"
                  "  normalize: \"{'norm_obs': True, 'norm_reward': False}\"\n  n_steps: 64\n  batch_size: 64\n"
                  "  learning_rate: 0.001\n  ent_coef: 0.01\n")
    monkeypatch.setattr(fs, "evaluation_set", lambda config: EvaluationSet.on_vehicle(
        "validation", load_preset("paper-14t"), [Scenario(target_speed_kmh=10.0)]))
    monkeypatch.setattr(fs, "set_oracle_times", lambda es, config: np.array([2.0]))
    # the evaluations at 64, 128, 192 and 256 steps: +10 %, +1.5 % (the first within 2 %), +10 %, +5 %
    scripted = iter(np.array([t]) for t in (2.2, 2.03, 2.2, 2.1))
    monkeypatch.setattr(fs, "policy_times", lambda policy, es, config: next(scripted))
    monkeypatch.setattr(fs, "suite_figures", lambda policy, config, sets: {})
    rates, ent = [], []
    ppo_train = PPO.train

    def recorded_train(self):
        ppo_train(self)  # SB3 sets the optimizer's rate from lr_schedule at the start of each update
        rates.append(self.policy.optimizer.param_groups[0]["lr"])
        ent.append(self.ent_coef)

    monkeypatch.setattr(PPO, "train", recorded_train)
    rec = fs.train("ppo", 0, 10.0, 64, tmp_path / "run", hyperparams=hp, select_on="mean_scenario_gap",
                   checkpoints=(), settle=(0.25, 0.0))
    # the first update follows the +10 % evaluation, the three after it the +1.5 % one and later
    assert rates == pytest.approx([1e-3, 2.5e-4, 2.5e-4, 2.5e-4]) and ent == [0.01, 0.0, 0.0, 0.0]
    assert (rec["settle_lr_factor"], rec["settle_ent_factor"], rec["settle_within_pct"],
            rec["settled_at_timesteps"]) == (0.25, 0.0, 2.0, 128)
    rows = (tmp_path / "run" / "learning_curve.csv").read_text().splitlines()
    assert rows[0].endswith(",learning_rate,ent_coef")
    assert [float(x) for r in rows[1:] for x in r.split(",")[-2:]] == pytest.approx(
        [1e-3, 0.01, 1e-3, 0.01, 2.5e-4, 0.0, 2.5e-4, 0.0])
    assert fs._algo_label(rec).endswith("(learning rate x0.25, entropy x0 within 2 %)")
    assert fs._algo_label({**rec, "settle_lr_factor": 1.0}).endswith("(entropy x0 within 2 %)")
    with pytest.raises(ValueError, match="settle: an option of PPO's"):  # SAC tunes its own entropy
        fs.train("sac", 0, 10.0, 64, tmp_path / "sac", settle=(0.5, 1.0))


def test_breakdown_bands_the_per_scenario_gaps_by_the_oracles_time_and_lists_the_worst():
    from tcenv.config.scenario import Scenario

    fs = _script()
    oracle = np.array([2.0, 4.0, 5.0, 30.0])
    times = np.array([3.0, 4.4, 5.0, 30.3])  # +50 %, +10 %, 0 %, +1 %
    scenarios = [Scenario(name=f"s{i}", target_speed_kmh=10.0 + i) for i in range(4)]
    lines = fs.breakdown(scenarios, times, oracle, worst=2).splitlines()
    assert lines[2] == "| 0-3 s | 1 | +50.00 % | +50.00 % | +50.00 % |"
    assert lines[3] == "| 3-6 s | 2 | +5.00 % | +5.00 % | +10.00 % |"
    assert lines[4] == "| 20 s and more | 1 | +1.00 % | +1.00 % | +1.00 % |"  # empty bands have no row
    worst = [line.split("|")[1].strip() for line in lines[8:]]
    assert worst == ["s0", "s1"]


def test_lockup_near_target_closes_the_lock_up_exactly_within_the_margin():
    from tcenv.config.scenario import Scenario
    from tcenv.sim.run import accelerate

    fs = _script()

    class FirstGearConverter:  # never closes the lock-up itself
        def reset(self, sim):
            self.n = sim.n

        def act(self, readout):
            return np.tile([1.0, 0.0, 1.0], (self.n, 1))

    scenarios = [Scenario(target_speed_kmh=12.0), Scenario(target_speed_kmh=15.0, grade_pct=10.0)]
    res = accelerate(fs.LockupNearTarget(FirstGearConverter(), within_kmh=1.5), scenarios, protections=True)
    assert res.reached.all()
    for k, s in enumerate(scenarios):
        rows = res.end_index[k]
        speed_kmh = res.trace["speed"][:rows, k] * 3.6  # the speed each period's command was given at
        np.testing.assert_array_equal(res.commands[:rows, k, 1], (speed_kmh >= s.target_speed_kmh - 1.5))
        assert res.commands[:rows, k, 1].any() and not res.commands[:rows, k, 1].all()


def test_best_model_times_runs_a_named_suite_and_wraps_the_model_on_request(tmp_path, monkeypatch):
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from agents.rl import training
    from tcenv.config.suites import load_suite

    fs = _script()
    PPO("MlpPolicy", make_vec_env("tcenv/Acceleration-v1", n_envs=1), n_steps=64, batch_size=64,
        device="cpu").save(tmp_path / "best_model.zip")
    (tmp_path / "record.json").write_text(json.dumps({"algo": "sb3-ppo"}))
    seen = []
    monkeypatch.setattr(fs, "_run_times", lambda policy, sc, config: seen.append(policy) or np.ones(len(sc)))
    monkeypatch.setattr(training, "oracle_times", lambda sc, config: np.full(len(sc), 2.0))
    scenarios, times, oracle = fs.best_model_times(tmp_path, None, "default", lockup_within_kmh=0.5)
    assert [s.name for s in scenarios] == [s.name for s in load_suite("default").scenarios]
    assert (times == 1.0).all() and (oracle == 2.0).all()
    assert isinstance(seen[0], fs.LockupNearTarget) and seen[0].within_m_s == pytest.approx(0.5 / 3.6)
    fs.best_model_times(tmp_path, None, "heldout")
    assert not isinstance(seen[1], fs.LockupNearTarget)
    with pytest.raises(ValueError, match="allowed validation, default, heldout, test"):
        fs.best_model_times(tmp_path, None, "hills")
    # the test set: the fresh scenarios of the training distribution (they choose nothing), beside their oracle
    from agents.rl.validation import fresh_test_scenarios
    from tcenv.envs.config import V1_DEFAULTS, env_config

    monkeypatch.setattr(fs, "policy_times", lambda policy, es, config: np.ones(len(es.scenarios)))
    monkeypatch.setattr(fs, "set_oracle_times", lambda es, config: np.full(len(es.scenarios), 2.0))
    scenarios, times, oracle = fs.best_model_times(tmp_path, None, "test")
    assert scenarios == fresh_test_scenarios(env_config(V1_DEFAULTS, 1)) and len(scenarios) == 200
    assert (times == 1.0).all() and (oracle == 2.0).all()


def test_best_model_times_at_a_budget_runs_the_model_kept_by_then(tmp_path, monkeypatch):
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from agents.rl import training

    fs = _script()
    venv = make_vec_env("tcenv/Acceleration-v1", n_envs=1)
    # two models of different weights: the final one and the one kept by 100 steps
    PPO("MlpPolicy", venv, n_steps=64, batch_size=64, device="cpu", seed=1).save(tmp_path / "best_model.zip")
    early = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, device="cpu", seed=2)
    early.save(tmp_path / "checkpoint_100_best_model.zip")
    (tmp_path / "record.json").write_text(json.dumps({"algo": "sb3-ppo", "checkpoints": [{"budget_timesteps": 100}]}))
    seen = []
    monkeypatch.setattr(fs, "_run_times", lambda policy, sc, config: seen.append(policy) or np.ones(len(sc)))
    monkeypatch.setattr(training, "oracle_times", lambda sc, config: np.full(len(sc), 2.0))
    fs.best_model_times(tmp_path, None, "default", budget=100)
    fs.best_model_times(tmp_path, None, "default")
    weights = [{k: v.detach().numpy() for k, v in p.model.policy.state_dict().items()} for p in seen]
    for k, v in early.policy.state_dict().items():
        np.testing.assert_array_equal(weights[0][k], v.detach().numpy())
    assert any((weights[1][k] != v.detach().numpy()).any() for k, v in early.policy.state_dict().items())
    with pytest.raises(SystemExit, match=r"no model kept by 200 steps: allowed --budget one of \[100\]"):
        fs.best_model_times(tmp_path, None, "default", budget=200)


def test_best_model_times_acts_in_the_runs_own_action_modes(tmp_path, monkeypatch):
    # a run trained with the relative lock-up, validated on v1's own set: the set is v1's, the actions the run's
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from agents.rl import training

    fs = _script()
    own = {"lockup_action": "relative"}
    PPO("MlpPolicy", make_vec_env("tcenv/Acceleration-v1", n_envs=1, env_kwargs={"config": own}), n_steps=64,
        batch_size=64, device="cpu").save(tmp_path / "best_model.zip")
    (tmp_path / "record.json").write_text(json.dumps({"algo": "sb3-ppo", "config_overrides": own}))
    seen = []
    monkeypatch.setattr(fs, "_run_times", lambda policy, sc, config: seen.append((policy, config)) or np.ones(len(sc)))
    monkeypatch.setattr(training, "oracle_times", lambda sc, config: np.full(len(sc), 2.0))
    fs.best_model_times(tmp_path, None, "validation")
    policy, set_config = seen[0]
    assert policy.env_config.lockup_action == "relative" and set_config.lockup_action == "absolute"


def test_summary_gives_each_recipes_medians_over_its_seeds(tmp_path):
    fs = _script()

    def figures(gap):
        return {"gap_mean_time_pct": gap, "mean_scenario_gap_pct": 2.0 * gap, "failed": 0}

    # three seeds of one recipe: validation curves (timesteps, wall s, per-scenario gap %) and final figures
    curves = {0: [(2e5, 60, 9.0), (4e5, 120, 4.0), (6e5, 180, 1.5), (8e5, 240, 2.5), (1e6, 300, 1.2)],
              1: [(2e5, 30, 4.5), (4e5, 60, 1.9)], 2: [(2e5, 90, 6.0), (4e5, 180, 3.0), (6e5, 270, 0.9)]}
    for seed, curve in curves.items():
        run = tmp_path / f"s{seed}"
        run.mkdir()
        (run / "learning_curve.csv").write_text("timesteps,wall_s,validation_mean_scenario_gap_pct\n" + "".join(
            f"{int(t)},{w},{g}\n" for t, w, g in curve))
        suites = {"default": figures(1.0 + seed), "heldout": figures(3.0 - seed)}
        (run / "record.json").write_text(json.dumps(
            {"algo": "sb3-ppo", "env_id": "tcenv/Acceleration-v3", "config_overrides": {"action_shape": "joint"},
             "seed": seed, "timesteps": 600_000 * (seed + 1), "train_wall_s": 600.0, "suites": suites,
             "validation_best_mean_scenario_gap_pct": curve[-1][2], "hyperparams": "from_scratch_v3.yml",
             "checkpoints": [{"budget_timesteps": 1_000_000, "suites": {"default": figures(5.0 + seed)}}]}))
    row = fs.summary(tmp_path).splitlines()[2]
    # steps/s 1000, 2000, 3000; within 5 % at 0.4, 0.2 and 0.4 M steps (2, 0.5 and 3 min); within 2 % all
    # three (0.6, 0.4, 0.6 M); within 1 % one of three; at 1 M steps only the default suite was run; after
    # its first within 2 % seed 0 goes back to 2.5 %, the others have no later evaluation
    assert row == ("| sb3-ppo | v3 action_shape=joint | 3 | 2000 | 0.4 M, 2.0 min / 0.6 M, 3.0 min / 1 of 3 seeds | "
                   "+1.20 % | +6.00 % / +12.00 % | - | +2.00 % / +4.00 % | +2.00 % / +4.00 % | - | 2.50 / - / - % |")
