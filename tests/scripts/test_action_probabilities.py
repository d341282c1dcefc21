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


def test_upshift_offsets_show_a_probability_per_up_value(tmp_path):
    ap = _script()
    run = _sb3_run(tmp_path, {"control_period_s": 0.5, "command_period_s": 0.1, "upshift_offsets_s": [0.0, 0.2]})
    lines = ap.trace(run, "default", "grade10-0-30", every=20)
    assert "p(gear: down / hold / up +0.0 s / up +0.2 s)" in lines[0]
    for r in _rows(lines):
        gear_p = [float(x) for x in r[5].split(" / ")]
        assert len(gear_p) == 4 and abs(sum(gear_p) - 1.0) < 2e-3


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


def test_joint_components_are_the_marginals_and_the_greedy_index_is_the_joint_mode():
    ap = _script()
    nvec = (3, 2, 2)
    joint = np.zeros(12)
    # index = (gear * C + lock-up) * K + throttle: (up, released, full) alone is the most probable index, but
    # hold's two indices together outweigh it, so the marginals' modes (hold) differ from the greedy triple
    joint[(2 * 2 + 0) * 2 + 1] = 0.40
    joint[(1 * 2 + 0) * 2 + 1] = 0.30
    joint[(1 * 2 + 1) * 2 + 1] = 0.30
    p, action, chosen, p_chosen = ap.components([joint], nvec, joint=True)
    assert action == 9 and chosen.tolist() == [2, 0, 1] and p_chosen == 0.40
    np.testing.assert_allclose(p[0], [0.0, 0.6, 0.4])
    np.testing.assert_allclose(p[1], [0.7, 0.3])
    np.testing.assert_allclose(p[2], [0.0, 1.0])
    factored = [np.array([0.2, 0.5, 0.3]), np.array([0.6, 0.4]), np.array([0.1, 0.9])]
    p, action, chosen, p_chosen = ap.components(factored, nvec, joint=False)
    assert action.tolist() == chosen.tolist() == [1, 0, 1] and abs(p_chosen - 0.5 * 0.6 * 0.9) < 1e-12


def test_a_joint_action_model_installed_is_traced_with_its_own_greedy_action_and_on_another_preset(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    ap = _script()
    env_id = "tcenv/Acceleration-v6"
    config = {"vehicles": None}  # one vehicle: the test needs no fleet draw
    model = PPO("MlpPolicy", make_vec_env(env_id, n_envs=1, seed=0, env_kwargs={"config": config}),
                n_steps=64, batch_size=64, seed=0, device="cpu")
    model.save(tmp_path / "model.zip")  # an installed model's files (agents/rl/models/*): no normalisation file
    (tmp_path / "metadata.json").write_text(json.dumps({"env_id": env_id, "env_config": config}))
    env = gym.make(env_id, config=config)
    probabilities = ap.sb3_probabilities(tmp_path, env)
    nvec = ap.config_nvec(env.unwrapped.config)
    obs, _ = env.reset(seed=1)
    for _ in range(10):
        p, action, chosen, _ = ap.components(probabilities(obs), nvec, joint=True)
        predicted, _ = model.predict(obs[None], deterministic=True)
        assert action == int(predicted[0]) and [len(q) for q in p] == [3, 2, 2]
        assert ap.joint_to_factored(action, nvec)[0].tolist() == chosen.tolist()
        obs, *_ = env.step(action)

    lines = ap.trace(tmp_path, "hauler", "soft-0-5", every=1, preset="vi-heavy")
    assert "greedy action (p)" in lines[0] and lines[-1].strip().startswith("soft-0-5: ")
    assert all(len(r[-1].split(" (")[0].split(" / ")) == 3 for r in _rows(lines))
    # the same greedy run in an env of vi-heavy itself ends as the trace does, and paper-14t's ends otherwise
    vi = gym.make(env_id, config={**config, "preset": "vi-heavy"})
    obs, _ = vi.reset(seed=0, options={"scenario": next(s for s in ap.load_suite("hauler").scenarios
                                                        if s.name == "soft-0-5")})
    for _ in range(vi.unwrapped.config.max_episode_steps):
        obs, _, terminated, truncated, info = vi.step(ap.components(probabilities(obs), nvec, joint=True)[1])
        if terminated or truncated:
            break
    assert vi.unwrapped.core.sim.config.name == "vi-heavy"
    outcome = (f"reached in {info['target_time_s']:.2f} s" if info["is_success"]
               else f"not reached ({info['speed_kmh']:.1f} km/h)")
    assert lines[-1].strip().startswith(f"soft-0-5: {outcome};")
    assert ap.trace(tmp_path, "hauler", "soft-0-5", every=1)[-1] != lines[-1]
