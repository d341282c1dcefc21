"""Train the shipped v1 PPO policy and install it in agents/rl/models/ppo_acceleration_v1.

    python scripts/train_ppo.py [--seeds 0,1] [--ray] [--out runs/ppo_v1_shipped] [--config JSON]

Trains ``tcenv train`` with agents/rl/hyperparams/ppo_v1.yml once per seed (as Ray Tune trials with
``--ray``): the warm start (behaviour clone of envelope-search with DAgger), then PPO, each run keeping
its best model on the validation set (agents.rl.validation: randomised scenarios of the training
distribution; the default and held-out suites are never used to choose). Of the seeds, the run with the
best validation figure (the mean of the per-scenario gaps to the oracle) is installed. Then its PPO
weights and its warm start run the validation set, the default suite and the held-out suite once, under
the protections, beside the oracle; both gap figures go to ``comparison.json`` beside the model and to
stdout, followed by the default and held-out leaderboards of ``tcenv bench --protections``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np

from agents.gaps import gaps
from agents.rl.ppo import SHIPPED_V1
from agents.rl.sb3_vec_env import NativeVecEnv
from agents.rl.training import evaluate_on_suite, evaluation_scenarios, oracle_times
from tcenv.cli import main as tcenv_main
from tcenv.commands.bench import DEFAULT_POLICIES
from tcenv.envs.config import EnvConfig

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = ("model.zip", "vecnormalize.pkl", "metadata.json", "pretrain.json", "learning_curve.png",
             "warm_start_model.zip", "warm_start_vecnormalize.pkl")


def compare(run: Path) -> dict[str, Any]:
    """Both gap figures of the shipped weights and of the warm start on validation, default and held-out."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    meta = json.loads((run / "metadata.json").read_text())
    cfg = EnvConfig.from_mapping(meta["env_config"])
    models = {name: (PPO.load(run / zip_name, device="cpu"),
                     VecNormalize.load(str(run / pkl), NativeVecEnv(1, config=cfg, version=1)).obs_rms)
              for name, zip_name, pkl in (("ppo", "model.zip", "vecnormalize.pkl"),
                                          ("warm start", "warm_start_model.zip", "warm_start_vecnormalize.pkl"))}
    out: dict[str, Any] = {}
    for suite in ("validation", "default", "heldout"):
        scenarios = evaluation_scenarios(suite, cfg)
        oracle = oracle_times(scenarios, cfg)
        limits = np.array([s.time_limit_s for s in scenarios])
        out[suite] = {"scenarios": len(scenarios), "oracle_mean_time_s": float(oracle.mean())}
        for name, (model, rms) in models.items():
            _, t, reached = evaluate_on_suite(model, rms, cfg, scenarios, float(meta["clip_obs"]), True)
            out[suite][name] = {**gaps(np.where(reached, t, limits), oracle), "failed": int(np.sum(~reached))}
    return out


def main() -> int:
    """Train, choose, install, compare and print (see the module docstring); returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--ray", action="store_true", help="the seeds as Ray Tune trials on a local Ray instance")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "ppo_v1_shipped")
    ap.add_argument("--config", default=None, metavar="JSON",
                    help="env settings on top of ppo_v1.yml's, as in `tcenv train --config`")
    ap.add_argument("--eval-freq", type=int, default=65536,
                    help="timesteps between validation runs (default 65536: every other 32k-step rollout)")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    common = ["--eval-freq", str(args.eval_freq), "--no-progress", *(["--config", args.config] if args.config else [])]
    if args.ray:
        rc = tcenv_main(["train", "--ray", "--seeds", args.seeds, "--out", str(args.out), *common])
    else:
        rc = 0
        for s in seeds:
            rc = rc or tcenv_main(["train", "--seed", str(s), "--out", str(args.out / f"seed{s}"), *common])
    if rc:
        return rc
    runs = {s: json.loads((args.out / f"seed{s}" / "metadata.json").read_text()) for s in seeds}
    # the seeds' best validation figures: the one choice made between runs, on the validation set only
    best = min(seeds, key=lambda s: min(runs[s]["evaluations"]["mean_scenario_gap_pct"]))
    run = args.out / f"seed{best}"
    print("validation mean per-scenario gap of each seed's best model: " + ", ".join(
        f"seed {s}: {min(runs[s]['evaluations']['mean_scenario_gap_pct']):+.3f} %" for s in seeds)
        + f"; installing seed {best}")
    SHIPPED_V1.mkdir(parents=True, exist_ok=True)
    for name in ARTIFACTS:
        shutil.copy2(run / name, SHIPPED_V1 / name)
    comparison = {"seeds": seeds, "chosen_seed": best, "run": str(run.relative_to(ROOT) if run.is_relative_to(ROOT)
                                                                    else run), **compare(SHIPPED_V1)}
    (SHIPPED_V1 / "comparison.json").write_text(json.dumps(comparison, indent=2))
    print(f"installed seed {best} in {SHIPPED_V1}")
    print("| set | weights | gap of the mean time | mean per-scenario gap | failed |")
    print("|---|---|---|---|---|")
    for suite in ("validation", "default", "heldout"):
        for name in ("warm start", "ppo"):
            r = comparison[suite][name]
            print(f"| {suite} ({comparison[suite]['scenarios']}) | {name} | {r['gap_mean_time_pct']:+.3f} % | "
                  f"{r['mean_scenario_gap_pct']:+.3f} % | {r['failed']} |")
    for suite in ("default", "heldout"):
        tcenv_main(["bench", "--suite", suite, "--protections", "--policies", DEFAULT_POLICIES, "--out",
                    str(args.out / f"bench_{suite}"), "--no-progress"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
