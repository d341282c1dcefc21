"""The ``tcenv`` command line: one subcommand per job (``tcenv SUBCOMMAND --help``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from tcenv import __version__


def _presets(args: argparse.Namespace) -> int:
    from tcenv.config import available_presets, load_preset_with_provenance

    if not args.name:
        for name in available_presets():
            cfg, _ = load_preset_with_provenance(name)
            print(f"{name:12s} {cfg.description}")
        return 0
    cfg, prov = load_preset_with_provenance(args.name)
    print(f"# {cfg.name}: {cfg.description}\n")
    for key, mark in prov.items():
        print(f"{key:40s} {mark}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``tcenv`` argument parser with its subcommands."""
    from tcenv.commands import bench, characteristics, simulate, train

    parser = argparse.ArgumentParser(prog="tcenv", description=__doc__)
    parser.add_argument("--version", action="version", version=f"tcenv {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="SUBCOMMAND")

    p = sub.add_parser("characteristics", help="steady-state characteristics and the paper's figures",
                       description="Engine-converter matching, tractive characteristics, slope and shift "
                                   "speeds, and the minimal-data model errors against a measured converter "
                                   "(paper Figures 3-9). Writes PNG figures and characteristics.json.")
    characteristics.add_arguments(p)
    p.set_defaults(func=characteristics.run)

    p = sub.add_parser("simulate", help="one acceleration run with a shift schedule: trace plot and JSON",
                       description="Run the time-domain simulator with a shift schedule (default: the paper's "
                                   "sequence) from rest to a target speed; writes trace.png and run.json with the "
                                   "0-20/0-40/0-60 km/h times and the energy audit.")
    simulate.add_arguments(p)
    p.set_defaults(func=simulate.run)

    p = sub.add_parser("bench", help="rank policies on a scenario suite: leaderboard, results, plots",
                       description="Run every policy on every scenario of a suite (batched, deterministic); print "
                                   "a Markdown leaderboard and write leaderboard.md, results.json, results.csv, "
                                   "gap_to_oracle.png and a trace plot.")
    bench.add_arguments(p)
    p.set_defaults(func=bench.run)

    p = sub.add_parser("train", help="train the PPO shift policy (needs the training extra)",
                       description="Train (or --resume) Stable-Baselines3 PPO on the env id of the hyperparameter "
                                   "file (tcenv/Acceleration-v1 by default) with the native vector env, VecNormalize, "
                                   "the warm start, evaluation on the fixed validation set, checkpoints, TensorBoard "
                                   "logs; writes model.zip, vecnormalize.pkl, metadata.json and learning_curve.png "
                                   "to --out.")
    train.add_arguments(p)
    p.set_defaults(func=train.run)

    p = sub.add_parser("presets", help="list presets or show one with the provenance of each value",
                       description="Without NAME, list the shipped presets; with NAME, print every value's "
                                   "provenance (paper, data, derived or assumption).")
    p.add_argument("name", nargs="?", help="preset name or TOML path")
    p.set_defaults(func=_presets)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``); returns the exit status (2 on a bad input)."""
    from tcenv.config import ConfigError

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ConfigError, ValueError, FileNotFoundError) as exc:
        print(f"tcenv: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
