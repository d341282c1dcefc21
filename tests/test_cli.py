"""The ``tcenv`` command line."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from tcenv.cli import main

ROOT = Path(__file__).resolve().parents[1]
SUBCOMMANDS = ["characteristics", "presets", "simulate", "bench", "train"]


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_help_of_each_subcommand(sub, capsys):
    with pytest.raises(SystemExit) as exc:
        main([sub, "--help"])
    assert exc.value.code == 0
    assert "usage: tcenv" in capsys.readouterr().out


def test_console_script_entry_point():
    out = subprocess.run([sys.executable, "-m", "tcenv", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.startswith("tcenv ")


def test_characteristics_writes_figures_and_json(tmp_path, capsys):
    from tcenv.analysis.matching import engine_net_torque
    from tcenv.config import load_preset
    from tcenv.units import RPM_TO_RAD_S

    assert main(["characteristics", "--preset", "paper-14t", "--out", str(tmp_path), "--grades", "20", "35"]) == 0
    text = capsys.readouterr().out
    data = json.loads((tmp_path / "characteristics.json").read_text())
    assert data["preset"] == "paper-14t"
    for name in data["figures"]:
        png = tmp_path / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data["figures"]) >= 8
    assert abs(data["converter"]["stall_speed_over_rated"] - 0.8) < 0.01
    # the printed stall speed is the one in the JSON ...
    rpm, ratio = re.search(r"full-throttle stall at (\d+) rpm \((\d\.\d{3}) x rated\)", text).groups()
    stall_rpm = data["converter"]["full_throttle_stall_speed_rpm"]
    assert rpm == f"{stall_rpm:.0f}" and ratio == f"{data['converter']['stall_speed_over_rated']:.3f}"
    # ... which is the stall of the preset by hand: the rated speed is 2300 rpm, and with the turbine at rest the
    # engine's full-throttle torque equals the impeller's omega^2 / K(0), K(0) = K0 + 1 = 42.45 (preset k0 41.45)
    assert data["converter"]["stall_speed_over_rated"] == pytest.approx(stall_rpm / 2300.0, rel=1e-12)
    engine = load_preset("paper-14t").build().engine
    w = stall_rpm * RPM_TO_RAD_S
    assert w**2 / engine_net_torque(engine, w, 1.0) == pytest.approx(41.45 + 1.0, rel=1e-9)
    # the printed top speed is the JSON's
    top = re.search(r"Top speed on level road: ([\d.]+) km/h", text).group(1)
    assert top == f"{data['top_speed_kmh']:.1f}"


def test_presets_lists_and_bad_preset_is_a_clear_error(capsys):
    assert main(["presets"]) == 0
    assert "paper-14t" in capsys.readouterr().out
    assert main(["presets", "paper-14t"]) == 0
    assert "paper:" in capsys.readouterr().out
    assert main(["characteristics", "--preset", "nope"]) == 2
    assert "not found" in capsys.readouterr().err


def test_simulate_paper_run_writes_trace_and_json(tmp_path, capsys):
    from agents.registry import make_policy
    from tcenv.config.scenario import Scenario
    from tcenv.sim.run import accelerate
    from tcenv.units import M_S_TO_KMH

    assert main(["simulate", "--preset", "paper-14t", "--schedule", "paper", "--target-kmh", "65",
                 "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    data = json.loads((tmp_path / "run.json").read_text())
    assert (tmp_path / "trace.png").read_bytes()[:4] == b"\x89PNG"
    assert data["scenario"]["target_speed_kmh"] == 65.0 and data["substep_s"] == 0.005
    # the numbers are those of a separate run of the paper policy on the same scenario
    direct = accelerate(make_policy("paper"), Scenario(target_speed_kmh=65.0), preset="paper-14t", substep_s=0.005)
    expected = {"time_0_20_kmh_s": direct.milestone_times[20.0][0], "time_0_40_kmh_s": direct.milestone_times[40.0][0],
                "time_0_60_kmh_s": direct.milestone_times[60.0][0], "time_to_target_s": direct.target_time[0]}
    assert data["end_reason"] == direct.end_reason[0] == "target"
    for key, value in expected.items():
        assert data[key] == float(value), key
        printed = re.search(rf"^{key}\s+(\S+) s$", text, re.MULTILINE)
        assert printed and printed.group(1) == f"{value:.2f}", key
    assert data["shifts"] == int(direct.shifts[0]) and data["fuel_kg"] == float(direct.fuel_kg[0])
    assert f"shifts {int(direct.shifts[0])}, fuel {float(direct.fuel_kg[0]):.3f} kg" in text
    # 0-60 km/h by hand from the run's trace: between the two control periods whose speeds straddle 60 km/h
    t, v = direct.trace["time"][:, 0], direct.trace["speed"][:, 0] * M_S_TO_KMH
    j = int(np.argmax(v >= 60.0))
    assert v[j - 1] < 60.0 <= v[j] and t[j - 1] < data["time_0_60_kmh_s"] <= t[j]
    by_hand = t[j - 1] + (t[j] - t[j - 1]) * (60.0 - v[j - 1]) / (v[j] - v[j - 1])
    assert data["time_0_60_kmh_s"] == pytest.approx(by_hand, rel=1e-12)
    assert 0 < data["time_0_20_kmh_s"] < data["time_0_40_kmh_s"] < data["time_0_60_kmh_s"] < data["time_to_target_s"]
    assert abs(data["energy_j"]["residual_relative"]) < 5e-3


@pytest.mark.parametrize(("args", "message"), [
    (["--schedule", "papr"], "policy 'papr' is unknown"),
    (["--target-kmh", "0"], "target_speed_kmh"),
    (["--target-kmh", "500"], "target_speed_kmh"),
    (["--grade", "200"], "grade_pct"),
])
def test_simulate_with_a_bad_schedule_or_target_is_a_clear_error(args, message, tmp_path, capsys):
    assert main(["simulate", *args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tcenv: error:") and message in err
    assert not (tmp_path / "out").exists()  # nothing ran, nothing written


def test_bench_with_a_bad_policy_fails_before_running(capsys):
    assert main(["bench", "--policies", "paper,papr", "--no-progress"]) == 2
    assert "policy 'papr' is unknown" in capsys.readouterr().err


TINY_SUITE = """
name = "tiny"
version = "1"
preset = "paper-14t"

[[scenario]]
name = "flat-0-15"
target_speed_kmh = 15.0
"""


@pytest.fixture
def tiny_suite(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY_SUITE)
    return path


@pytest.fixture
def no_benchmark(monkeypatch):
    """``run_benchmark`` replaced by a failure: the command must stop before any simulation."""
    import agents.benchmark

    def ran(*args, **kwargs):
        pytest.fail("the benchmark ran before the bad option was noticed")

    monkeypatch.setattr(agents.benchmark, "run_benchmark", ran)


@pytest.mark.parametrize("policies", ["", " , "])
def test_bench_with_no_policy_is_a_clear_error(policies, tiny_suite, tmp_path, no_benchmark):
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--suite", str(tiny_suite), "--policies", policies, "--out", str(tmp_path / "out"),
              "--no-progress"])
    assert exc.value.code == "tcenv bench: --policies is empty"  # a message: the interpreter exits with status 1
    assert not (tmp_path / "out").exists()


def test_bench_with_a_trace_scenario_not_in_the_suite_fails_before_running(tiny_suite, tmp_path, no_benchmark):
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--suite", str(tiny_suite), "--policies", "paper", "--trace-scenario", "flat-0-16",
              "--out", str(tmp_path / "out"), "--no-progress"])
    assert "--trace-scenario 'flat-0-16' is not in suite 'tiny'" in str(exc.value.code)
    assert "flat-0-15" in str(exc.value.code)  # the allowed names
    assert not (tmp_path / "out").exists()


def test_bench_upshift_at_governor_needs_the_protections(tiny_suite, tmp_path, no_benchmark):
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--suite", str(tiny_suite), "--policies", "paper", "--upshift-at-governor",
              "--out", str(tmp_path / "out"), "--no-progress"])
    assert "--upshift-at-governor lifts one of the TCU protections: it needs --protections" in str(exc.value.code)
    assert not (tmp_path / "out").exists()


def test_bench_under_the_governor_rules_says_so(tiny_suite, tmp_path):
    out = tmp_path / "out"
    assert main(["bench", "--suite", str(tiny_suite), "--policies", "paper", "--protections",
                 "--upshift-at-governor", "--out", str(out), "--no-progress"]) == 0
    assert json.loads((out / "results.json").read_text())["protections"] == "governor"
    assert "TCU protections on (the upshift at the governor let through)" in (out / "leaderboard.md").read_text()


def test_train_without_the_training_extra_names_it(monkeypatch, tmp_path):
    # as if stable-baselines3 were not installed: every module that imports it has to be imported again
    for name in [m for m in sys.modules if m == "stable_baselines3" or m.startswith("stable_baselines3.")]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    for name in ("agents.rl.training", "agents.rl.sb3_vec_env"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    with pytest.raises(SystemExit) as exc:
        main(["train", "--out", str(tmp_path / "run"), "--timesteps", "64"])
    assert "tcenv train needs the training extra: pip install -e '.[train]'" in str(exc.value.code)
    assert "stable_baselines3" in str(exc.value.code)  # and what is missing
    assert not (tmp_path / "run").exists()


def test_train_runs_on_a_tiny_budget(tmp_path, monkeypatch, capsys, tiny_suite):
    pytest.importorskip("stable_baselines3")
    from agents.rl.ppo import load_ppo
    from agents.rl.training import HYPERPARAMS

    monkeypatch.setenv("TCENV_CACHE_DIR", str(tmp_path / "cache"))  # the references run the oracle
    hp = yaml.safe_load(HYPERPARAMS.read_text())
    hp["tcenv/Acceleration-v1"].update(n_envs=4, n_steps=32, batch_size=64, n_epochs=1)
    hp["tcenv"] = {"relative_gear": True}  # no warm start, no critic warm-up
    path = tmp_path / "ppo.yml"
    path.write_text(yaml.safe_dump(hp))
    run = tmp_path / "run"
    # 2 rollouts of 4 envs x 32 steps
    assert main(["train", "--out", str(run), "--timesteps", "256", "--hyperparams", str(path), "--eval-suite",
                 str(tiny_suite), "--eval-freq", "128", "--checkpoint-freq", "128", "--no-progress"]) == 0
    text = capsys.readouterr().out
    for name in ("model.zip", "vecnormalize.pkl", "metadata.json", "evaluations.npz"):
        assert (run / name).is_file(), name
    assert (run / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (run / "pretrain.json").exists()
    meta = json.loads((run / "metadata.json").read_text())
    assert meta["timesteps"] == 256 and meta["n_envs"] == 4 and meta["seed"] == 0
    assert meta["env_id"] == "tcenv/Acceleration-v1" and meta["selected_on"] == "mean_scenario_gap_pct"
    assert meta["evaluation_suite"] == str(tiny_suite) and meta["hyperparameters"] == str(path)
    assert '"timesteps": 256' in text
    # evaluated before learning, every 128 steps and at the end
    assert {0.0, 128.0, 256.0} == set(meta["evaluations"]["timesteps"]) and meta["evaluations"]["timesteps"][0] == 0
    assert {p.name for p in (run / "checkpoints").glob("rl_model_*_steps.zip")} == {"rl_model_128_steps.zip",
                                                                                   "rl_model_256_steps.zip"}
    model, obs_rms, _ = load_ppo(run)  # the YAML's settings, and the statistics saved beside the model
    assert (model.n_steps, model.batch_size, model.n_epochs) == (32, 64, 1) and obs_rms is not None


def test_train_config_sets_env_settings_and_the_run_records_them(tmp_path, monkeypatch, tiny_suite):
    pytest.importorskip("stable_baselines3")
    from agents.rl.training import HYPERPARAMS, load_hyperparams

    monkeypatch.setenv("TCENV_CACHE_DIR", str(tmp_path / "cache"))
    hp = yaml.safe_load(HYPERPARAMS.read_text())
    hp["tcenv/Acceleration-v1"].update(n_envs=2, n_steps=32, batch_size=64, n_epochs=1,
                                       env_kwargs={"config": {"throttle_levels": 5}})
    hp["tcenv"] = {"relative_gear": True}
    path = tmp_path / "ppo.yml"
    path.write_text(yaml.safe_dump(hp))
    run = tmp_path / "run"
    # a user's own vehicle (docs/presets.md): the paper's, 2 t heavier
    mine = tmp_path / "my_truck.toml"
    paper = (ROOT / "tcenv" / "presets" / "paper-14t.toml").read_text()
    mine.write_text(paper.replace('name = "paper-14t"', 'name = "my-truck"').replace("payload_kg = 0.0",
                                                                                      "payload_kg = 2000.0"))
    assert main(["train", "--out", str(run), "--timesteps", "64", "--hyperparams", str(path), "--eval-suite",
                 str(tiny_suite), "--eval-freq", "64", "--no-progress", "--config",
                 '{"lockup_action": "relative"}', "--preset", str(mine)]) == 0
    meta = json.loads((run / "metadata.json").read_text())
    # on top of the YAML's env settings, not instead of them; the run's own YAML reproduces it
    assert meta["env_config"]["lockup_action"] == "relative" and meta["env_config"]["throttle_levels"] == 5
    assert meta["env_config"]["preset"] == str(mine.resolve())
    assert meta["hyperparameters"] == str(run / "hyperparams.yml")
    assert load_hyperparams(run / "hyperparams.yml")["env_kwargs"]["config"] == {
        "throttle_levels": 5, "lockup_action": "relative", "preset": str(mine.resolve())}
    with pytest.raises(SystemExit):  # not a JSON object: argparse names the option
        main(["train", "--config", "[1]"])


def test_train_sweep_options_are_checked():
    from tcenv.commands.train import parse_grid, trial_name

    assert parse_grid(["learning_rate=lin_1e-4,lin_3e-5", "gamma=0.99"]) == {
        "learning_rate": ["lin_1e-4", "lin_3e-5"], "gamma": [0.99]}
    assert trial_name(3, {"gamma": 0.99}) == "seed3-gamma=0.99" and trial_name(0, {}) == "seed0"
    with pytest.raises(SystemExit, match="KEY=V1,V2"):
        parse_grid(["gamma"])
    pytest.importorskip("stable_baselines3")
    with pytest.raises(SystemExit, match="for a --ray sweep"):
        main(["train", "--seeds", "0,1"])


def test_ray_options_without_the_ray_extra_say_what_to_install(monkeypatch, tmp_path):
    import sys

    monkeypatch.setitem(sys.modules, "ray", None)  # as if the extra were not installed
    for name in [m for m in sys.modules if m.startswith("agents.cluster")]:
        monkeypatch.delitem(sys.modules, name)
    with pytest.raises(SystemExit, match=r"needs the ray extra: pip install -e '\.\[ray\]'"):
        main(["bench", "--suite", "default", "--policies", "paper", "--ray", "--out", str(tmp_path)])
    pytest.importorskip("stable_baselines3")
    with pytest.raises(SystemExit, match=r"needs the ray extra"):
        main(["train", "--ray", "--seeds", "0,1", "--out", str(tmp_path)])


def test_bench_out_naming_an_existing_file_is_a_clear_error(tiny_suite, tmp_path, no_benchmark):
    out = tmp_path / "results.json"
    out.write_text("{}")
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--suite", str(tiny_suite), "--policies", "paper", "--out", str(out), "--no-progress"])
    assert f"--out {str(out)!r} is a file: allowed a directory" in str(exc.value.code)
    assert out.read_text() == "{}"  # left alone
