"""``tcenv train --ray``: a 2-trial Tune sweep of tiny runs, each with the artifacts of ``tcenv train``."""

import json

import yaml
from extras import require

require("ray")

from tcenv.cli import main  # noqa: E402

TINY_HYPERPARAMS = {
    "tcenv/Acceleration-v1": {"n_envs": 4, "n_timesteps": 1024, "policy": "MlpPolicy",
                              "normalize": "{'norm_obs': True, 'norm_reward': False}", "n_steps": 128,
                              "batch_size": 256, "n_epochs": 1},
    "tcenv": {"relative_gear": True},
}
ONE_SCENARIO = """
name = "one"
version = "1"
preset = "paper-14t"

[[scenario]]
name = "flat-0-15"
target_speed_kmh = 15.0
"""


def test_a_two_trial_sweep_writes_two_runs(tmp_path, capsys):
    hp = tmp_path / "tiny.yml"
    hp.write_text(yaml.safe_dump(TINY_HYPERPARAMS))
    suite = tmp_path / "one.toml"
    suite.write_text(ONE_SCENARIO)
    out = tmp_path / "sweep"
    rc = main(["train", "--ray", "--seeds", "0,1", "--grid", "n_epochs=2", "--hyperparams", str(hp),
               "--eval-suite", str(suite), "--eval-freq", "512", "--out", str(out), "--no-progress"])
    assert rc == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines() if x.startswith("{")]
    assert [(x["seed"], x["n_epochs"]) for x in lines] == [(0, 2), (1, 2)]
    for seed in (0, 1):
        run = out / f"seed{seed}-n_epochs=2"
        for name in ("model.zip", "vecnormalize.pkl", "metadata.json", "learning_curve.png", "evaluations.npz"):
            assert (run / name).is_file(), (run, name)
        meta = json.loads((run / "metadata.json").read_text())
        assert meta["seed"] == seed and meta["timesteps"] == 1024 and meta["env_id"] == "tcenv/Acceleration-v1"
        # the grid's value went into the run's own hyperparameter file, which the run used
        assert yaml.safe_load((run / "hyperparams.yml").read_text())["tcenv/Acceleration-v1"]["n_epochs"] == 2
        assert meta["hyperparameters"] == str(run / "hyperparams.yml")
    assert (out / "tune" / "sweep").is_dir()  # Tune's own records
    import ray

    assert not ray.is_initialized()  # the sweep's own Ray instance ended with it
