"""scripts/rlgames_ppo.py: rl_games' PPO trainer on the native vector env, kept and reloaded by ``RunKeeper``."""

import csv

import gymnasium as gym
import numpy as np
import pytest
from extras import require
from gymnasium.vector import AutoresetMode
from library_run import check_also_validate_from_the_command_line, check_kept_models, import_script, patched_script

require("rl_games")

JOINT = {"observation_lockup_reach": True, "action_shape": "joint"}


def test_vec_env_is_the_native_one_with_truncations_as_time_outs(monkeypatch):
    rg = import_script("rlgames_ppo", monkeypatch)
    # a 6 s budget with targets of 10-40 km/h under random actions: truncations mostly, some targets reached
    cfg = {**JOINT, "time_budget_s": 6.0, "random_target_speed_kmh": [10.0, 40.0]}
    wrapped = rg.RlGamesVecEnv(3, "tcenv/Acceleration-v3", cfg, seed=5)
    ref = gym.make_vec("tcenv/Acceleration-v3", num_envs=3, vectorization_mode="vector_entry_point", config=cfg,
                       autoreset_mode=AutoresetMode.SAME_STEP)
    obs = wrapped.reset()
    ref_obs, _ = ref.reset(seed=5)
    np.testing.assert_array_equal(obs, ref_obs.astype(np.float32))
    info = wrapped.get_env_info()
    assert info["action_space"] == ref.single_action_space and info["agents"] == 1
    rng = np.random.default_rng(0)
    kinds = set()
    for _ in range(60):
        a = rng.integers(0, ref.single_action_space.n, 3)
        obs, rew, dones, infos = wrapped.step(a)
        ref_obs, ref_rew, term, trunc, _ = ref.step(a)
        np.testing.assert_array_equal(obs, ref_obs.astype(np.float32))
        np.testing.assert_allclose(rew, ref_rew, rtol=1e-6)
        assert dones.tolist() == (term | trunc).astype(np.uint8).tolist()
        assert infos["time_outs"].tolist() == (trunc & ~term).tolist()
        kinds |= {"terminated"} if term.any() else set()
        kinds |= {"truncated"} if (trunc & ~term).any() else set()
    assert kinds == {"terminated", "truncated"}
    wrapped.close()


def test_rl_games_params_carry_the_recipes_settings(monkeypatch, tmp_path):
    rg = import_script("rlgames_ppo", monkeypatch)
    fs = import_script("from_scratch", monkeypatch)
    hp = {**fs.SB3_PPO_DEFAULTS, "n_envs": 32, "n_steps": 128, "batch_size": 1024, "ent_coef": 0.01}
    cfg = rg.rlgames_params(hp, 3, 10_000, tmp_path)["params"]["config"]
    assert (cfg["num_actors"], cfg["horizon_length"], cfg["minibatch_size"], cfg["mini_epochs"]) == (32, 128, 1024, 10)
    # rl_games' loss: a_loss + 0.5 * critic_coef * (v - R)^2; SB3's: vf_coef * mean((v - R)^2) with vf_coef 0.5
    assert 0.5 * cfg["critic_coef"] == hp["vf_coef"]
    assert (cfg["tau"], cfg["e_clip"], cfg["entropy_coef"], cfg["grad_norm"]) == (0.95, 0.2, 0.01, 0.5)


def test_two_epochs_keep_the_best_model_which_reloads_to_the_same_times(tmp_path, monkeypatch):
    rg, seen = patched_script("rlgames_ppo", monkeypatch)
    rec = rg.train(0, 10.0, 4096, tmp_path / "run", "tcenv/Acceleration-v3", JOINT, timesteps=8192,
                   checkpoints=(4000,))
    check_kept_models(rec, seen, 4096)
    assert rec["algo"] == "rl_games-ppo"
    rows = list(csv.DictReader((tmp_path / "run" / "learning_curve.csv").open()))
    assert [int(r["timesteps"]) for r in rows] == [4096, 8192]
    assert (tmp_path / "run" / "checkpoint_4000_model.pt").is_file()


def test_a_factored_action_is_refused_clearly(tmp_path, monkeypatch):
    rg, _ = patched_script("rlgames_ppo", monkeypatch)
    with pytest.raises(ValueError, match="takes a Discrete one"):
        rg.train(0, 1.0, 4096, tmp_path / "run", "tcenv/Acceleration-v3", timesteps=4096)



def test_also_validate_goes_from_the_command_line_to_the_run(monkeypatch, tmp_path):
    check_also_validate_from_the_command_line("rlgames_ppo", monkeypatch, tmp_path)
