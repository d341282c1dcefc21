"""A user's own vehicle (docs/presets.md): the worked example loads and drives everywhere a preset does,
and a bad file is a clear error naming the file and the key."""

from pathlib import Path

import gymnasium as gym
import pytest

import tcenv  # noqa: F401  (registers the ids)
from agents.baselines.paper import PaperPolicy
from tcenv.cli import main
from tcenv.config import ConfigError, load_preset
from tcenv.config.scenario import Scenario
from tcenv.sim.run import accelerate

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "examples" / "my-truck.toml"


def test_the_worked_example_is_the_paper_vehicle_with_what_it_says_changed():
    mine, paper = load_preset(EXAMPLE), load_preset("paper-14t")
    assert mine.name == "my-truck"
    assert (mine.engine.max_power_kw, mine.engine.rated_speed_rpm) == (240.0, 2100.0)
    assert (mine.vehicle.mass_kg, mine.vehicle.payload_kg, mine.vehicle.wheel_radius_m) == (16000.0, 2000.0, 0.57)
    assert mine.gearbox.final_drive == 6.8
    assert mine.converter == paper.converter and mine.clutches == paper.clutches  # kept
    assert "docs/examples/my-truck.toml" in (ROOT / "docs" / "presets.md").read_text()


def test_the_worked_example_drives_in_the_simulator_the_env_and_the_benchmark(tmp_path, capsys):
    run = accelerate(PaperPolicy(), Scenario(name="s", target_speed_kmh=40.0), preset=load_preset(EXAMPLE))
    assert run.reached[0] and abs(run.energy["residual_relative"][0]) < 1e-4
    for env_id in ("tcenv/Acceleration-v2", "tcenv/Acceleration-v3"):  # v3: the tractive features of this vehicle
        env = gym.make(env_id, config={"preset": str(EXAMPLE)})
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        obs, *_ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        env.close()
    assert main(["bench", "--suite", "default", "--preset", str(EXAMPLE), "--policies", "paper,ppo-v1",
                 "--protections", "--out", str(tmp_path / "out"), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "preset " + str(EXAMPLE) in text and "| paper |" in text
    assert "| ppo-v1 |" in text  # the paper-14t model drives this vehicle zero-shot


@pytest.mark.parametrize(("old", "new", "message"), [
    ("mass_kg = 16000.0", "mass_kgg = 16000.0", "unknown key 'vehicle.mass_kgg'; did you mean 'mass_kg'?"),
    ("mass_kg = 16000.0", "mass_kg = -5.0", "vehicle.mass_kg = -5.0 is out of range: allowed 500.0 <= value"),
    ('"vehicle.mass_kg" = "assumption: kerb mass of the example truck"\n', "",
     "value 'vehicle.mass_kg' has no [provenance] entry"),
])
def test_a_bad_vehicle_file_names_the_file_and_the_key(tmp_path, old, new, message):
    text = EXAMPLE.read_text()
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new))
    with pytest.raises(ConfigError) as exc:
        load_preset(bad)
    assert str(exc.value).startswith(f"{bad}: ") and message in str(exc.value)
    with pytest.raises(ConfigError, match=r"vehicle\.mass_kg"):  # the env says the same, before any step
        gym.make("tcenv/Acceleration-v2", config={"preset": str(bad)})
