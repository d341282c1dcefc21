"""scripts/action_probabilities.py: its greedy action is the library's own, its probabilities are distributions."""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
from extras import require
from script_module import load_script

torch = require("torch")
require("stable_baselines3")

ROOT = Path(__file__).resolve().parents[2]


def _script():
    return load_script("action_probabilities")


def _sb3_run(tmp_path: Path, overrides: dict) -> Path:
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(make_vec_env("tcenv/Acceleration-v1", n_envs=2, seed=0, env_kwargs={"config": overrides}),
                        norm_reward=False)
    venv.reset()
    for _ in range(50):  # observation statistics away from their initial (0, 1)
        venv.step(np.array([venv.action_space.sample() for _ in range(2)]))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, seed=0, device="cpu")
    model.save(tmp_path / "best_model.zip")
    venv.save(str(tmp_path / "vecnormalize.pkl"))
    (tmp_path / "record.json").write_text(json.dumps({"env_id": "tcenv/Acceleration-v1",
                                                      "config_overrides": overrides}))
    return tmp_path


def _rows(lines: list[str]) -> list[list[str]]:
    return [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:] if line.startswith("| ")]


def test_sb3_greedy_action_is_predict_deterministic_and_rows_hold_distributions(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    ap = _script()
    run = _sb3_run(tmp_path, {})
    env = gym.make("tcenv/Acceleration-v1")
    probabilities = ap.sb3_probabilities(run, env)
    model = PPO.load(run / "best_model.zip", device="cpu")
    vn = VecNormalize.load(str(run / "vecnormalize.pkl"), DummyVecEnv([lambda: env]))
    obs, _ = env.reset(seed=3)
    for _ in range(20):
        p = probabilities(obs)
        greedy = np.array([int(np.argmax(q)) for q in p])
        predicted, _ = model.predict(vn.normalize_obs(obs[None]), deterministic=True)
        assert np.array_equal(greedy, predicted[0])
        assert [len(q) for q in p] == [3, 2, 11] and all(abs(q.sum() - 1.0) < 1e-6 for q in p)
        obs, *_ = env.step(greedy)

    lines = ap.trace(run, "default", "grade10-0-30", every=50)
    rows = _rows(lines)
    assert lines[0].startswith("| step |") and "down / hold / up" in lines[0]
    assert [int(r[0]) for r in rows] == list(range(0, 50 * len(rows), 50))
    for r in rows:
        gear_p = [float(x) for x in r[5].split(" / ")]
        # SB3 starts the action head at gain 0.01: an untrained policy is near uniform over down / hold / up
        assert abs(sum(gear_p) - 1.0) < 2e-3 and all(abs(x - 1 / 3) < 0.05 for x in gear_p)
    assert lines[-1].strip().startswith("grade10-0-30: ")


def test_absolute_gear_runs_show_a_probability_per_gear(tmp_path):
    ap = _script()
    run = _sb3_run(tmp_path, {"gear_action": "absolute"})
    lines = ap.trace(run, "default", "grade10-0-30", every=100)
    assert "p(gear: 1 / 2 / 3 / 4 / 5 / 6)" in lines[0]
    assert all(len(r[5].split(" / ")) == 6 for r in _rows(lines))


def test_cleanrl_agent_is_read_with_its_own_observation_statistics(tmp_path):
    import sys

    sys.path.insert(0, str(ROOT / "scripts"))
    from cleanrl_ppo import Agent

    ap = _script()
    agent = Agent(18, np.array([3, 2, 11]))
    torch.save({"agent": agent.state_dict(), "obs_mean": np.zeros(18), "obs_var": np.ones(18), "nvec": [3, 2, 11],
                "env_id": "tcenv/Acceleration-v1", "timesteps": 0, "wall_s": 0.0}, tmp_path / "agent.pt")
    env_id, probabilities = ap.cleanrl_probabilities(tmp_path)
    assert env_id == "tcenv/Acceleration-v1"
    obs, _ = gym.make(env_id).reset(seed=0)
    p = probabilities(obs)
    with torch.no_grad():
        logits = agent.actor(torch.as_tensor(obs[None], dtype=torch.float32))[0, :3]
    np.testing.assert_allclose(p[0], torch.softmax(logits, -1).numpy(), rtol=1e-6)
    lines = ap.trace(tmp_path, "default", "grade10-0-30", every=100)
    assert len(_rows(lines)) >= 1 and lines[-1].strip().startswith("grade10-0-30: ")


def test_validation_index_runs_that_scenario_of_the_named_validation_set(tmp_path):
    import pytest

    from agents.rl.validation import validation_scenarios

    ap = _script()
    overrides = {"random_target_first_probability": 0.5}
    run = _sb3_run(tmp_path, overrides)
    drawn = validation_scenarios(gym.make("tcenv/Acceleration-v1", config=overrides).unwrapped.config)
    picked = next(i for i, s in enumerate(drawn) if s.start_speed_kmh > 5.0)  # a start the first row can show
    # the run trained with the overrides; the scenario comes from the set drawn with them, not from v1's
    lines = ap.trace(run, "default", "flat-0-80", every=1000, validation=picked, validation_config=overrides)
    assert lines[-1].strip().startswith(f"validation-{picked:03d}: ")
    first = _rows(lines)[0]
    assert abs(float(first[1]) - drawn[picked].start_speed_kmh) <= 0.05 + 1e-6  # the column rounds to 0.1 km/h
    v1_set = validation_scenarios(gym.make("tcenv/Acceleration-v1").unwrapped.config)
    assert v1_set[picked].start_speed_kmh != drawn[picked].start_speed_kmh
    lines = ap.trace(run, "default", "flat-0-80", every=1000, validation=picked)
    assert abs(float(_rows(lines)[0][1]) - v1_set[picked].start_speed_kmh) <= 0.05 + 1e-6
    with pytest.raises(SystemExit, match="allowed 0"):
        ap.trace(run, "default", "flat-0-80", every=1000, validation=len(drawn))
