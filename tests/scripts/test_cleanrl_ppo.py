"""The single-file PPO over ``gym.make_vec`` (scripts/cleanrl_ppo.py) on a tiny budget: it runs as a user runs it."""

import csv
import math
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "cleanrl_ppo.py"


def test_cleanrl_style_ppo_runs_over_make_vec_and_records_episodes(tmp_path):
    torch = pytest.importorskip("torch")
    # 4 envs x 256 steps x 3 updates: 768 steps per env, more than an episode's 600, so every env ends an
    # episode, recorded by RecordEpisodeStatistics through the next-step autoreset
    out = subprocess.run([sys.executable, str(SCRIPT), "--num-envs", "4", "--num-steps", "256",
                          "--total-timesteps", "3072", "--out", str(tmp_path), "--seed", "1"],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    rows = list(csv.DictReader((tmp_path / "learning_curve.csv").open()))
    assert [int(r["timesteps"]) for r in rows] == [1024, 2048, 3072]
    assert sum(int(r["episodes"]) for r in rows) >= 4
    saved = torch.load(tmp_path / "agent.pt", weights_only=False)
    assert saved["env_id"] == "tcenv/Acceleration-v1" and saved["timesteps"] == 3072
    returns = [float(r["mean_return"]) for r in rows if int(r["episodes"]) > 0]
    # the return is minus the time plus the telescoped shaping: finite, within an episode's bounds
    assert returns and all(math.isfinite(x) and -200.0 < x < 50.0 for x in returns)
