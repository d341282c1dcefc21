"""The PPO pipeline: a CI-sized training run, resume, artifacts, the shipped model, metadata checks.

No test here asserts a training outcome that depends on luck: they check plumbing and contracts.
"""

import json
import os
import shutil
import time

import numpy as np
import pytest

from agents.rl import training
from agents.rl.ppo import SHIPPED, ModelMismatchError, PPOPolicy, check_metadata, load_ppo
from agents.rl.training import HYPERPARAMS, HYPERPARAMS_V0, load_hyperparams, train
from agents.rl.validation import VALIDATION_SIZE
from tcenv.config.scenario import Scenario
from tcenv.envs.config import EnvConfig
from tcenv.sim.run import accelerate
from tcenv.sim.simulator import Simulator

SMALL = dict(n_envs=8, eval_freq=2048, checkpoint_freq=2048, progress_bar=False)


@pytest.fixture(scope="module")
def hyperparams(tmp_path_factory):
    """The shipped hyperparameters with a CI-sized warm start and rollouts (8 envs x 128 steps)."""
    small = {"n_steps: 512": "n_steps: 128", "batch_size: 4096": "batch_size: 512",
             "pretrain_scenarios: 256": "pretrain_scenarios: 6", "pretrain_epochs: 30": "pretrain_epochs: 3",
             "pretrain_dagger_rounds: 8": "pretrain_dagger_rounds: 1",
             "pretrain_dagger_epochs: 10": "pretrain_dagger_epochs: 2",
             "critic_warmup_steps: 65536": "critic_warmup_steps: 1024"}
    text = HYPERPARAMS.read_text()
    for old, new in small.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path_factory.mktemp("hp") / "ppo.yml"
    path.write_text(text)
    return path


#: stands in for the oracle's times on the validation set (its search is minutes, too long for CI)
FAKE_ORACLE_S = np.linspace(3.0, 9.0, VALIDATION_SIZE)


@pytest.fixture(scope="module")
def trained(tmp_path_factory, hyperparams):
    run = tmp_path_factory.mktemp("ppo_run")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(training, "oracle_times", lambda scenarios, config: FAKE_ORACLE_S[:len(scenarios)])
        meta = train(run, timesteps=4096, seed=1, hyperparams=hyperparams, **SMALL)
    return run, meta


def test_the_libraries_name_the_cpu_kernels_torch_runs_and_atens_variable_sets_them():
    import subprocess
    import sys

    import torch

    assert training.library_versions()["torch_cpu_capability"] == torch.backends.cpu.get_cpu_capability()
    # torch's ATEN_CPU_CAPABILITY picks the kernels (docs/interop.md: a record reproduced on another CPU); "default",
    # the plain kernels, runs on every CPU
    probe = "from agents.rl.training import library_versions; print(library_versions()['torch_cpu_capability'])"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True,
                         env={**os.environ, "ATEN_CPU_CAPABILITY": "default"})
    assert out.stdout.strip() == "DEFAULT"


def test_smoke_training_saves_reloads_and_evaluates(trained):
    run, meta = trained
    for name in ("model.zip", "vecnormalize.pkl", "metadata.json", "evaluations.npz"):
        assert (run / name).is_file(), name
    assert meta["timesteps"] == 4096 and meta["seed"] == 1 and meta["env_id"] == "tcenv/Acceleration-v1"
    assert EnvConfig.from_mapping(meta["env_config"]).protections  # v1's defaults
    assert {"torch", "stable_baselines3", "gymnasium", "numpy", "tcenv"} <= set(meta["libraries"])
    assert meta["wall_time_s"] > 0 and len(meta["evaluations"]["timesteps"]) >= 2
    assert list((run / "tb").iterdir())  # TensorBoard logs
    pre = json.loads((run / "pretrain.json").read_text())
    assert pre["teacher"] == "envelope-search" and pre["samples"] > 100 and pre["scenarios"] == 6
    assert pre["loss"][-1] < pre["loss"][0]  # the clone fits its demonstrations
    assert len(pre["dagger_rounds"]) == 1 and pre["dagger_rounds"][0]["samples"] > 0
    # the warm start is evaluated before PPO changes it, at timestep 0
    assert meta["evaluations"]["timesteps"][0] == 0.0
    ev = meta["evaluations"]
    # chosen on the validation set by the mean of the per-scenario gaps, whose figures are the oracle's
    assert meta["selected_on"] == "mean_scenario_gap_pct"
    assert meta["evaluation_set"] == {"name": "validation", "scenarios": VALIDATION_SIZE, "seed": 2026,
                                      "size": VALIDATION_SIZE, "oracle_mean_time_s": pytest.approx(6.0)}
    assert meta["best_eval_timesteps"] == ev["timesteps"][int(np.argmin(ev["mean_scenario_gap_pct"]))]
    for mean, gap in zip(ev["mean_time_s"], ev["gap_mean_time_pct"], strict=True):
        assert gap == pytest.approx(100.0 * (mean / 6.0 - 1.0))
    assert all(np.isfinite(ev["mean_scenario_gap_pct"]))
    # PPO kept the observation statistics the clone was fitted to (the teacher's demonstrations)
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.rl.sb3_vec_env import NativeVecEnv

    vn = VecNormalize.load(str(run / "vecnormalize.pkl"), NativeVecEnv(1, relative_gear=True))
    assert vn.obs_rms.count == pre["teacher_samples"] < pre["samples"]
    res = accelerate(PPOPolicy(run), [Scenario(target_speed_kmh=20.0), Scenario(grade_pct=10.0, target_speed_kmh=10.0)],
                     protections=True)
    assert res.commands.shape[1:] == (2, 3)


def test_critic_warmup_leaves_the_policy_alone():
    from stable_baselines3 import PPO

    from agents.rl.sb3_vec_env import NativeVecEnv
    from agents.rl.training import _frozen_actor

    model = PPO("MlpPolicy", NativeVecEnv(4, relative_gear=True), n_steps=64, batch_size=64, n_epochs=2, seed=0,
                device="cpu")
    pol = model.policy
    actor = [p.detach().clone() for m in (pol.mlp_extractor.policy_net, pol.action_net) for p in m.parameters()]
    critic = [p.detach().clone() for m in (pol.mlp_extractor.value_net, pol.value_net) for p in m.parameters()]
    with _frozen_actor(model):
        model.learn(256)
    after_actor = [p for m in (pol.mlp_extractor.policy_net, pol.action_net) for p in m.parameters()]
    after_critic = [p for m in (pol.mlp_extractor.value_net, pol.value_net) for p in m.parameters()]
    assert all(np.array_equal(a.numpy(), b.detach().numpy()) for a, b in zip(actor, after_actor, strict=True))
    assert not all(np.array_equal(a.numpy(), b.detach().numpy()) for a, b in zip(critic, after_critic, strict=True))
    assert all(p.requires_grad for p in after_actor)  # unfrozen again after the block


def test_resume_continues_from_the_checkpoint(trained, hyperparams, tmp_path, monkeypatch):
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.rl.sb3_vec_env import NativeVecEnv

    run, first = trained
    copy = tmp_path / "resumed"
    shutil.copytree(run, copy)
    # the first run's stored wall time, raised to a figure that this run's own wall time cannot reach alone
    stored = json.loads((copy / "metadata.json").read_text())
    assert stored["wall_time_s"] == first["wall_time_s"] > 0
    stored["wall_time_s"] = 1e4
    (copy / "metadata.json").write_text(json.dumps(stored))
    # the latest checkpoint (not the shipped best model): its weights and observation statistics
    ckpt = PPO.load(copy / "checkpoints" / "rl_model_4096_steps.zip", device="cpu")
    ckpt_weights = ckpt.policy.state_dict()
    ckpt_mean = VecNormalize.load(str(copy / "checkpoints" / "rl_model_vecnormalize_4096_steps.pkl"),
                                  NativeVecEnv(1, relative_gear=True)).obs_rms.mean
    # the model as the first learn() call gets it, before any update
    seen = []
    learn = PPO.learn

    def spy(self, *args, **kwargs):
        if not seen:
            seen.append((int(self.num_timesteps), {k: v.detach().clone() for k, v in self.policy.state_dict().items()},
                         self.get_env().obs_rms.mean.copy()))
        return learn(self, *args, **kwargs)

    monkeypatch.setattr(PPO, "learn", spy)
    t0 = time.perf_counter()
    meta = train(copy, timesteps=8192, seed=1, resume=True, hyperparams=hyperparams, select_on="mean_time", **SMALL)
    elapsed = time.perf_counter() - t0
    start, weights, obs_mean = seen[0]
    assert start == 4096 and meta["timesteps"] == 8192
    assert weights.keys() == ckpt_weights.keys()
    assert all(torch.equal(weights[k], ckpt_weights[k]) for k in weights), "resume did not load the checkpoint"
    np.testing.assert_array_equal(obs_mean, ckpt_mean)
    # the evaluation history goes on: the first run's evaluations kept, new ones (6144, 8192) appended
    old, new = first["evaluations"], meta["evaluations"]
    n = len(old["timesteps"])
    assert old["timesteps"][0] == 0.0 and old["timesteps"][-1] == 4096.0
    assert {k: v[:n] for k, v in new.items()} == old
    assert np.isnan(new["mean_scenario_gap_pct"][n:]).all()  # selected on the mean time: no oracle figures
    assert set(new["timesteps"][n:]) == {6144.0, 8192.0}
    # the wall time is the stored one plus this run's
    assert 1e4 < meta["wall_time_s"] <= 1e4 + elapsed
    ckpts = sorted(p.name for p in (copy / "checkpoints").glob("rl_model_*_steps.zip"))
    assert "rl_model_8192_steps.zip" in ckpts and "rl_model_4096_steps.zip" in ckpts
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        train(tmp_path / "empty", timesteps=1024, resume=True, hyperparams=hyperparams, **SMALL)
    with pytest.raises(ValueError, match="select_on"):
        train(tmp_path / "bad", timesteps=1024, hyperparams=hyperparams, select_on="luck", **SMALL)


def test_shipped_model_loads_and_acts_deterministically():
    assert (SHIPPED / "model.zip").is_file(), "the shipped PPO model is missing from agents/rl/models"
    a = accelerate(PPOPolicy(), Scenario(target_speed_kmh=40.0))
    b = accelerate(PPOPolicy(), Scenario(target_speed_kmh=40.0))
    np.testing.assert_array_equal(a.commands, b.commands)
    import agents

    model, obs_rms, meta = agents.load_ppo()
    assert obs_rms is not None and model.observation_space.shape == (18,)
    assert meta["env_id"] == "tcenv/Acceleration-v0" and meta["timesteps"] > 0
    assert "heldout" not in json.dumps(meta["env_config"])  # never trained on the held-out suite


def test_shipped_v1_model_is_ppo_trained_from_scratch_and_chosen_on_the_validation_set():
    from agents.rl.ppo import SHIPPED_V1

    pol = PPOPolicy(SHIPPED_V1)
    meta = pol.meta
    assert meta["env_id"] == "tcenv/Acceleration-v1" and pol.env_config.protections
    assert pol.env_config.gear_action == "relative"
    # PPO from random weights with the RL Zoo file of the from-scratch runs: no teacher, no warm start beside it
    assert meta["hyperparameters"] == "from_scratch.yml" and "no warm start" in meta["training"]
    assert not load_hyperparams(HYPERPARAMS.parent / "from_scratch.yml")["pretrain"]
    assert not any((SHIPPED_V1 / name).exists() for name in ("warm_start_model.zip", "pretrain.json"))
    assert meta["best_eval_timesteps"] in meta["evaluations"]["timesteps"] and meta["best_eval_timesteps"] > 0
    # chosen on the validation set: the most targets reached, then the lowest mean per-scenario gap
    ev = meta["evaluations"]
    i = ev["timesteps"].index(meta["best_eval_timesteps"])
    assert meta["selected_on"] == "reached_then_gap" and ev["reached"][i] == max(ev["reached"])
    assert ev["mean_scenario_gap_pct"][i] == min(g for g, r in zip(ev["mean_scenario_gap_pct"], ev["reached"],
                                                                   strict=True) if r == ev["reached"][i])
    assert meta["evaluation_set"]["name"] == "validation" and meta["evaluation_set"]["seed"] == 2026
    assert "heldout" not in json.dumps(meta) and "default" not in json.dumps(meta["evaluation_set"])
    cmp = json.loads((SHIPPED_V1 / "comparison.json").read_text())
    assert cmp["start"] == "from scratch" and cmp["chosen_seed"] == meta["seed"]
    assert {"validation", "default", "heldout"} <= set(cmp)
    assert cmp["validation"]["ppo"]["mean_scenario_gap_pct"] == pytest.approx(ev["mean_scenario_gap_pct"][i])
    a = accelerate(pol, Scenario(grade_pct=12.0, target_speed_kmh=26.0), protections=True)
    assert a.reached[0]


def test_metadata_mismatch_is_refused(trained, tmp_path):
    run, meta = trained
    with pytest.raises(ModelMismatchError, match="trained on"):
        check_metadata({**meta, "env_id": "tcenv/AccelerationContinuous-v0"})
    cfg = EnvConfig.from_mapping(meta["env_config"]).replace(throttle_levels=5)
    with pytest.raises(ModelMismatchError, match="throttle_levels"):
        load_ppo(run, config=cfg)
    bad = tmp_path / "bad"
    shutil.copytree(run, bad)
    m = json.loads((bad / "metadata.json").read_text())
    m["observation_size"] = 12
    (bad / "metadata.json").write_text(json.dumps(m))
    with pytest.raises(ModelMismatchError, match="observations"):
        PPOPolicy(bad)
    pol = PPOPolicy(run)
    pol.reset(Simulator("fmtv", protections=True))  # another vehicle: the model drives it zero-shot
    assert pol.observe(pol._sim).shape == (1, meta["observation_size"])
    with pytest.raises(FileNotFoundError, match=r"metadata\.json"):
        load_ppo(tmp_path / "nothing")


def test_hyperparameter_file(tmp_path):
    hp = load_hyperparams()
    assert hp["env_id"] == "tcenv/Acceleration-v1" and "env_kwargs" not in hp  # v1's own defaults
    assert hp["policy_kwargs"] == {"net_arch": {"pi": [64, 64], "vf": [64, 64]}}
    assert hp["normalize"] == {"norm_obs": True, "norm_reward": False}
    assert hp["relative_gear"] and hp["pretrain"]["pretrain_teacher"] == "envelope-search"
    assert hp["critic_warmup_steps"] > 0
    scratch = load_hyperparams(HYPERPARAMS.parent / "from_scratch.yml")  # RL Zoo's file of the from-scratch runs
    assert scratch["env_id"] == "tcenv/Acceleration-v1" and not scratch["pretrain"]  # no warm start
    assert (scratch["n_envs"], scratch["n_steps"], scratch["batch_size"]) == (32, 128, 1024)  # SB3's defaults else
    assert scratch["ent_coef"] == 0.01  # RL Zoo's value for PPO on Atari and LunarLander
    assert not {"learning_rate", "n_epochs"} & set(scratch)
    v0 = load_hyperparams(HYPERPARAMS_V0)  # the shipped v0 model's file still loads
    assert v0["env_id"] == "tcenv/Acceleration-v0" and EnvConfig.from_mapping(v0["env_kwargs"]["config"]).randomize
    (tmp_path / "two.yml").write_text("tcenv/Acceleration-v0:\n  n_steps: 64\ntcenv/Acceleration-v1:\n  n_steps: 64\n")
    with pytest.raises(ValueError, match="exactly one"):
        load_hyperparams(tmp_path / "two.yml")
    (tmp_path / "bad.yml").write_text("tcenv/Acceleration-v0:\n  n_stepz: 64\n")
    with pytest.raises(ValueError, match="n_stepz"):
        load_hyperparams(tmp_path / "bad.yml")
    (tmp_path / "lin.yml").write_text("tcenv/Acceleration-v0:\n  learning_rate: lin_1e-4\n  clip_range: 0.1\n")
    lin = load_hyperparams(tmp_path / "lin.yml")
    assert lin["learning_rate"](1.0) == pytest.approx(1e-4) and lin["learning_rate"](0.25) == pytest.approx(2.5e-5)
    (tmp_path / "exp.yml").write_text("tcenv/Acceleration-v0:\n  learning_rate: exp_1e-4\n")
    with pytest.raises(ValueError, match="learning_rate"):
        load_hyperparams(tmp_path / "exp.yml")
    (tmp_path / "evil.yml").write_text("tcenv/Acceleration-v0:\n  policy_kwargs: \"__import__('os')\"\n")
    with pytest.raises(ValueError):
        load_hyperparams(tmp_path / "evil.yml")
