"""scripts/from_scratch.py's hyperparameter files: its own, and another one given for an ablation."""

import importlib.util
import json
from pathlib import Path

from extras import require

require("stable_baselines3")

ROOT = Path(__file__).resolve().parents[2]
ABLATION = ROOT / "agents" / "rl" / "hyperparams" / "ablations" / "sb3_cleanrl_vf.yml"


def _script():
    spec = importlib.util.spec_from_file_location("from_scratch", ROOT / "scripts" / "from_scratch.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_hyperparams_file_replaces_the_algorithms_own():
    fs = _script()
    own = fs.hyperparameters("ppo")
    assert (own["n_steps"], own["batch_size"]) == (256, 256) and "clip_range_vf" not in own
    abl = fs.hyperparameters("ppo", ABLATION)
    assert abl["clip_range_vf"] == 0.2 and abl["n_epochs"] == 4 and abl["ent_coef"] == 0.01
    # RL Zoo's "lin_" schedule: SB3 calls it with the remaining progress, 1 at the start and 0 at the end
    assert abl["learning_rate"](1.0) == 2.5e-4 and abl["learning_rate"](0.0) == 0.0
    assert abl["normalize"] == {"norm_obs": True, "norm_reward": False}


def test_table_names_the_env_version_and_an_ablations_overrides(tmp_path):
    fs = _script()
    figures = {"gap_mean_time_pct": 1.234, "mean_scenario_gap_pct": -0.5, "failed": 1}
    suites = {s: figures for s in ("default", "heldout")}
    for name, overrides in (("a", {}), ("b", {"shaping_potential": "envelope"})):
        (tmp_path / name).mkdir()
        (tmp_path / name / "record.json").write_text(json.dumps(
            {"algo": "sb3-ppo", "env_id": "tcenv/Acceleration-v1", "config_overrides": overrides, "seed": 3,
             "timesteps": 1234567, "total_wall_s": 600.0, "suites": suites}))
    rows = fs.table(tmp_path).splitlines()
    assert rows[2] == "| sb3-ppo | v1 | 3 | 1,234,567 | 10.0 min | +1.23 % / -0.50 % / 1 | +1.23 % / -0.50 % / 1 |"
    assert rows[3].startswith("| sb3-ppo | v1 shaping_potential=envelope | 3 |")
