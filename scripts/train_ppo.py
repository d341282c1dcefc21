"""Train the shipped PPO policy and install it in agents/rl/models/ppo_acceleration.

    python scripts/train_ppo.py [--timesteps N] [--seed 0] [--out runs/ppo_shipped]

Trains with agents/rl/hyperparams/ppo.yml (domain randomisation over grade, soil, payload and target
speed; the held-out suite is never used), keeps the best model of the evaluations on the default
suite, writes the learning curve, copies model.zip, vecnormalize.pkl, metadata.json, pretrain.json
and learning_curve.png to agents/rl/models/ppo_acceleration, and prints the default and held-out
leaderboards with the new model.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from agents.rl.ppo import SHIPPED
from tcenv.cli import main as tcenv_main
from tcenv.commands.bench import DEFAULT_POLICIES

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    """Train, install the model and print the leaderboards (see the module docstring); returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--timesteps", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "ppo_shipped")
    args = ap.parse_args()
    argv = ["train", "--out", str(args.out), "--seed", str(args.seed), "--no-progress"]
    if args.timesteps:
        argv += ["--timesteps", str(args.timesteps)]
    rc = tcenv_main(argv)
    if rc:
        return rc
    SHIPPED.mkdir(parents=True, exist_ok=True)
    for name in ("model.zip", "vecnormalize.pkl", "metadata.json", "pretrain.json", "learning_curve.png"):
        shutil.copy2(args.out / name, SHIPPED / name)
    print(f"installed the model in {SHIPPED}")
    for suite in ("default", "heldout"):
        tcenv_main(["bench", "--suite", suite, "--policies", DEFAULT_POLICIES, "--out",
                    str(args.out / f"bench_{suite}"), "--no-progress"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
