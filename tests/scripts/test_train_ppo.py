"""scripts/train_ppo.py: installing a from-scratch run as the shipped v1 policy."""

import json

import numpy as np
import pytest
from extras import require
from script_module import load_script

require("stable_baselines3")

TINY = ("tcenv/Acceleration-v1:\n  n_envs: 1\n  n_timesteps: 192\n  policy: 'MlpPolicy'\n"
        "  normalize: \"{'norm_obs': True, 'norm_reward': False}\"\n  n_steps: 64\n  batch_size: 64\n")


def _from_scratch_run(tmp_path, monkeypatch, name, per_scenario_times, select_on="mean_scenario_gap",
                      oracle_s=(2.0, 20.0), config=None, also_validate=()):
    """A real (tiny) scripts/from_scratch.py run whose three validation runs take the scripted times.

    Two validation scenarios with the default 60 s limit, the oracle's times ``oracle_s`` (the same two in each of
    ``also_validate``'s sets).
    """
    from agents.rl.validation import EvaluationSet
    from tcenv.config.presets import load_preset
    from tcenv.config.scenario import Scenario

    fs = load_script("from_scratch")
    hp = tmp_path / "tiny.yml"
    hp.write_text(TINY)
    scripted = iter(per_scenario_times)
    monkeypatch.setattr(fs, "evaluation_set", lambda config: EvaluationSet.on_vehicle(
        "validation", load_preset("paper-14t"), [Scenario(target_speed_kmh=10.0), Scenario(target_speed_kmh=60.0)]))
    monkeypatch.setattr(fs, "set_oracle_times", lambda es, config: np.array(oracle_s))
    monkeypatch.setattr(fs, "policy_times", lambda policy, es, config: next(scripted))
    monkeypatch.setattr(fs, "suite_figures", lambda policy, config, sets: {})
    fs.train("ppo", 0, 10.0, 64, tmp_path / name, config=config, hyperparams=hp, select_on=select_on,
             also_validate=also_validate)
    return tmp_path / name


def test_from_scratch_metadata_is_the_shipped_format_and_names_the_chosen_evaluation(tmp_path, monkeypatch):
    from agents.rl.ppo import PPOPolicy
    from tcenv.envs.config import V1_DEFAULTS

    tp = load_script("train_ppo")
    # per-scenario gaps 25 %, 27.5 % and 15 % (mean times 16.0, 12.0, 13.1 s against the oracle's 11 s)
    run = _from_scratch_run(tmp_path, monkeypatch, "run", [np.array([2.0, 30.0]), np.array([3.0, 21.0]),
                                                            np.array([2.2, 24.0])])
    meta = tp.from_scratch_metadata(run)
    assert meta["best_eval_timesteps"] == 192.0 and meta["best_eval_mean_time_s"] == pytest.approx(13.1)
    assert meta["evaluations"]["mean_scenario_gap_pct"] == pytest.approx([25.0, 27.5, 15.0])
    assert meta["evaluations"]["gap_mean_time_pct"] == pytest.approx([100 * (16 / 11 - 1), 100 * (12 / 11 - 1),
                                                                      100 * (13.1 / 11 - 1)])
    assert meta["env_id"] == "tcenv/Acceleration-v1" and meta["selected_on"] == "reached_then_gap"
    assert meta["env_config"]["gear_action"] == V1_DEFAULTS["gear_action"] and meta["env_config"]["protections"]
    assert "no warm start" in meta["training"] and meta["n_envs"] == 1 and meta["clip_obs"] == 10.0
    # the libraries the run trained with, from its record, not the installing machine's
    record = json.loads((run / "record.json").read_text())
    assert meta["libraries"] == record["libraries"] and "torch_cpu_capability" in meta["libraries"]
    record["libraries"] = {**record["libraries"], "torch_cpu_capability": "AVX2 (the training machine's)"}
    (run / "record.json").write_text(json.dumps(record))
    assert tp.from_scratch_metadata(run)["libraries"]["torch_cpu_capability"] == "AVX2 (the training machine's)"
    # with it beside the weights the run directory drives the simulator as a policy
    (run / "best_model.zip").rename(run / "model.zip")
    (run / "metadata.json").write_text(json.dumps(meta))
    assert PPOPolicy(run).env_config.protections


def test_from_scratch_metadata_counts_the_observation_of_the_runs_config(tmp_path, monkeypatch):
    # a run with the lock-up reach (v5's entry) observes 19 entries; the policy's check of the metadata agrees
    from agents.rl.ppo import PPOPolicy

    tp = load_script("train_ppo")
    run = _from_scratch_run(tmp_path, monkeypatch, "run", [np.array([2.0, 30.0])] * 3,
                            config={"observation_lockup_reach": True})
    meta = tp.from_scratch_metadata(run)
    assert meta["env_config"]["observation_lockup_reach"] and meta["observation_size"] == 19
    (run / "best_model.zip").rename(run / "model.zip")
    (run / "metadata.json").write_text(json.dumps(meta))
    assert PPOPolicy(run).env_config.observation_lockup_reach


@pytest.mark.parametrize(("select_on", "chosen"), [("reached_then_gap", 3), ("mean_scenario_gap", 2)])
def test_the_criterion_of_the_run_picks_the_installed_evaluation(tmp_path, monkeypatch, select_on, chosen):
    tp = load_script("train_ppo")
    # per-scenario gaps against the oracle's 2 s and 55 s: +20 / +1.8 %, then 0 % and the 55 s run failed at the
    # 60 s limit (+9.1 %: the lowest mean, 4.5 %), then +10 / +3.6 %: the best of those that reach both targets
    times = [np.array([2.4, 56.0]), np.array([2.0, 60.0]), np.array([2.2, 57.0])]
    run = _from_scratch_run(tmp_path, monkeypatch, "run", times, select_on=select_on, oracle_s=(2.0, 55.0))
    meta = tp.from_scratch_metadata(run, select_on)
    assert meta["evaluations"]["reached"] == [2.0, 1.0, 2.0]
    assert meta["evaluations"]["mean_scenario_gap_pct"][1] == pytest.approx(50 * 5 / 55)
    assert meta["best_eval_timesteps"] == 64.0 * chosen and meta["selected_on"] == select_on
    # only the run's own pick was saved: by the other criterion it cannot be installed
    other = next(c for c in tp.SHIPPED_SELECT_ON if c != select_on)
    with pytest.raises(ValueError, match=f"the best by '{other}' is at {64 * (5 - chosen)} "):
        tp.from_scratch_metadata(run, other)
    with pytest.raises(ValueError, match="select_on = 'mean_time'"):
        tp.from_scratch_metadata(run, "mean_time")


def test_install_from_scratch_takes_the_run_best_on_validation_and_leaves_no_warm_start(tmp_path, monkeypatch):
    tp = load_script("train_ppo")
    worse = _from_scratch_run(tmp_path, monkeypatch, "worse", [np.array([2.4, 24.0])] * 3)  # +20 % per scenario
    better = _from_scratch_run(tmp_path, monkeypatch, "better", [np.array([3.0, 30.0]), np.array([2.2, 22.0]),
                                                                  np.array([2.6, 26.0])])  # +50, +10, +30 %
    shipped = tmp_path / "shipped"
    shipped.mkdir()
    (shipped / "warm_start_model.zip").write_text("an earlier model's warm start")
    monkeypatch.setattr(tp, "SHIPPED_V1", shipped)
    monkeypatch.setattr(tp, "reference_times", lambda suite, config: {"oracle": 11.0})
    run, meta = tp.install_from_scratch([worse, better])
    assert run == better and meta["best_eval_timesteps"] == 128.0
    assert sorted(p.name for p in shipped.iterdir()) == sorted(tp.FROM_SCRATCH_ARTIFACTS)
    assert json.loads((shipped / "metadata.json").read_text()) == meta


def test_a_run_of_one_vehicle_is_not_installed_as_the_general_model(tmp_path, monkeypatch):
    tp = load_script("train_ppo")
    run = _from_scratch_run(tmp_path, monkeypatch, "v1run", [np.array([2.4, 24.0])] * 3)
    general = tmp_path / "general"
    monkeypatch.setattr(tp, "SHIPPED_GENERAL", general)
    with pytest.raises(ValueError, match=r"one vehicle\) cannot be installed in general"):
        tp.install_from_scratch([run], dest=general)
    assert not general.exists()


def test_a_run_chosen_on_several_validation_sets_says_so_and_ranks_only_beside_its_like(tmp_path, monkeypatch):
    tp = load_script("train_ppo")
    fmtv = ({"preset": "fmtv"},)
    # per-scenario gaps +20, +20, 0, 0 %: 10 % over the joined four
    joint = _from_scratch_run(tmp_path, monkeypatch, "joint", [np.array([2.4, 24.0, 2.0, 20.0])] * 3,
                              also_validate=fmtv)
    meta = tp.from_scratch_metadata(joint)
    assert meta["evaluations"]["mean_scenario_gap_pct"] == pytest.approx([10.0] * 3)
    assert meta["evaluation_set"]["size"] == 4 and meta["evaluation_set"]["oracle_mean_time_s"] == 11.0
    assert [(v["label"], v["overrides"]) for v in meta["evaluation_set"]["sets"]] == [("paper-14t", {}),
                                                                                     ("fmtv", fmtv[0])]
    own = _from_scratch_run(tmp_path, monkeypatch, "own", [np.array([2.4, 24.0])] * 3)
    assert "sets" not in tp.from_scratch_metadata(own)["evaluation_set"]
    monkeypatch.setattr(tp, "SHIPPED_V1", tmp_path / "shipped")
    with pytest.raises(ValueError, match=r"different validation sets: .*joint: \['paper-14t', 'fmtv'\]"):
        tp.install_from_scratch([joint, own])
    assert not (tmp_path / "shipped").exists()


def test_the_comparison_of_a_model_chosen_on_joined_sets_runs_them_joined_and_each_alone(monkeypatch, tmp_path):
    from agents.rl.validation import EvaluationSet
    from tcenv.config.presets import load_preset
    from tcenv.config.scenario import Scenario
    from tcenv.envs.config import env_config

    tp = load_script("train_ppo")
    drawn_for = []
    two = [Scenario(target_speed_kmh=10.0), Scenario(target_speed_kmh=60.0)]
    monkeypatch.setattr(tp, "PPOPolicy", lambda run: "the model")
    monkeypatch.setattr(tp, "evaluation_set", lambda c: drawn_for.append(c.vehicles) or EvaluationSet.on_vehicle(
        "validation", load_preset("paper-14t"), two))
    oracle = {"train": [2.0, 20.0], "train-wide": [4.0, 40.0], None: [10.0] * 10}
    monkeypatch.setattr(tp, "set_oracle_times", lambda es, c: np.array(
        oracle[c.vehicles] if len(es) == 2 else oracle[None][:len(es)]))
    # +10 % on each of train's, +50 % on each of train-wide's; 11 s on every suite's scenario
    monkeypatch.setattr(tp, "policy_times", lambda policy, es, c: np.array(
        [2.2, 22.0, 6.0, 60.0][:len(es)] if es.name == "validation" else [11.0] * len(es)))
    sets = [{"label": "train", "overrides": {}}, {"label": "train-wide", "overrides": {
        "vehicles": "train-wide", "random_follow_vehicle": True}}]
    out = tp.compare_fleet("run", env_config({}, 6), sets)
    assert drawn_for == ["train", "train-wide"] and out["validation"]["scenarios"] == 4
    assert out["validation"]["ppo"]["mean_scenario_gap_pct"] == pytest.approx(30.0)
    assert out["validation"]["by_set"]["train"]["mean_scenario_gap_pct"] == pytest.approx(10.0)
    assert out["validation"]["by_set"]["train-wide"]["gap_mean_time_pct"] == pytest.approx(50.0)
    assert out["default"]["ppo"]["mean_scenario_gap_pct"] == pytest.approx(10.0)
    assert "by_set" not in tp.compare_fleet("run", env_config({}, 6))["validation"]  # the run's own set alone
    # a model of one vehicle chosen on several sets is compared on them too
    run = tmp_path / "one-vehicle"
    run.mkdir()
    (run / "metadata.json").write_text(json.dumps({"env_config": env_config({}, 1).to_mapping(),
                                                   "evaluation_set": {"sets": sets}}))
    routed = []
    monkeypatch.setattr(tp, "compare_fleet", lambda r, c, chosen_on: routed.append((r, c.vehicles, chosen_on)))
    tp.compare(run)
    assert routed == [(run, None, sets)]


def test_a_records_hyperparameter_file_is_found_from_the_root_by_name_or_absolute(tmp_path, monkeypatch):
    from agents.rl.training import HYPERPARAMS_DIR

    tp = load_script("train_ppo")
    monkeypatch.chdir(tmp_path)  # a run started in the project root, installed from elsewhere
    # --hyperparams as the documented commands give it, relative to the project root
    ablation = "agents/rl/hyperparams/ablations/v6_lin_lr.yml"
    assert tp.hyperparameter_file(ablation) == tp.ROOT / ablation
    # a recipe's own file, recorded by its name
    assert tp.hyperparameter_file("from_scratch_v6.yml") == HYPERPARAMS_DIR / "from_scratch_v6.yml"
    own = tmp_path / "mine.yml"
    own.write_text(TINY)
    assert tp.hyperparameter_file(str(own)) == own
    assert tp.hyperparameter_file("mine.yml") == own  # relative to where the run started
    with pytest.raises(FileNotFoundError, match=r"nowhere\.yml"):
        tp.hyperparameter_file("nowhere.yml")
