"""``tcenv train``: train (or resume) the PPO shift policy."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from agents.rl.defaults import CHECKPOINT_FREQ, EVAL_FREQ, EVAL_SUITE


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``tcenv train`` to ``p``."""
    p.add_argument("--out", type=Path, default=Path("runs/ppo"), help="run directory (default runs/ppo)")
    p.add_argument("--timesteps", type=int, default=None, help="total timesteps (default: the YAML's n_timesteps)")
    p.add_argument("--hyperparams", type=Path, default=None,
                   help="RL-Zoo-format YAML (default agents/rl/hyperparams/ppo.yml)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--n-envs", type=int, default=None, help="override the YAML's n_envs")
    p.add_argument("--eval-suite", default=EVAL_SUITE, help=f"fixed evaluation suite (default: {EVAL_SUITE})")
    p.add_argument("--eval-freq", type=int, default=EVAL_FREQ, help=f"timesteps between evaluations ({EVAL_FREQ})")
    p.add_argument("--checkpoint-freq", type=int, default=CHECKPOINT_FREQ,
                   help=f"timesteps between checkpoints ({CHECKPOINT_FREQ})")
    p.add_argument("--resume", action="store_true", help="continue from the latest checkpoint in --out")
    p.add_argument("--no-progress", action="store_true")


def run(args: argparse.Namespace) -> int:
    """Run ``tcenv train`` with the parsed ``args`` (see the module docstring); returns the exit status."""
    try:
        from agents.rl.training import train
    except ImportError as exc:
        raise SystemExit(f"tcenv train needs the training extra: pip install -e '.[train]' ({exc})") from None
    from agents.rl.training import reference_times
    from tcenv.plots.learning import plot_learning_curve

    meta = train(args.out, timesteps=args.timesteps, hyperparams=args.hyperparams, seed=args.seed, resume=args.resume,
                 eval_suite=args.eval_suite, eval_freq=args.eval_freq, checkpoint_freq=args.checkpoint_freq,
                 progress_bar=not args.no_progress, n_envs=args.n_envs)
    ev = meta["evaluations"]
    refs = reference_times(args.eval_suite)
    png = plot_learning_curve(ev["timesteps"], ev["mean_time_s"], refs, Path(args.out) / "learning_curve.png",
                              f"PPO on tcenv/Acceleration-v0, evaluation suite {args.eval_suite}")
    print(json.dumps({k: meta[k] for k in ("timesteps", "wall_time_s", "best_eval_mean_time_s")}, indent=2))
    print(f"references on {args.eval_suite}: " + ", ".join(f"{k} {v:.2f} s" for k, v in refs.items()))
    print(f"wrote {Path(args.out) / 'model.zip'}, vecnormalize.pkl, metadata.json, {png}")
    return 0
