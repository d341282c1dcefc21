"""``tcenv train``: train (or resume) the PPO shift policy (by default on ``tcenv/Acceleration-v1``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from agents.rl.defaults import CHECKPOINT_FREQ, EVAL_FREQ, EVAL_SUITE, VALIDATION


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``tcenv train`` to ``p``."""
    p.add_argument("--out", type=Path, default=Path("runs/ppo"), help="run directory (default runs/ppo)")
    p.add_argument("--timesteps", type=int, default=None, help="total timesteps (default: the YAML's n_timesteps)")
    p.add_argument("--hyperparams", type=Path, default=None,
                   help="RL-Zoo-format YAML naming the env id (default agents/rl/hyperparams/ppo_v1.yml; "
                        "ppo.yml is the shipped v0 model's)")
    p.add_argument("--config", type=_json_object, default=None, metavar="JSON",
                   help="env settings on top of the YAML's env_kwargs.config, say '{\"lockup_action\": "
                        "\"relative\"}' (the run's hyperparams.yml records them)")
    p.add_argument("--preset", default=None, metavar="NAME_OR_TOML",
                   help="the vehicle: a preset name or your own preset file (docs/presets.md); sets the env "
                        "config's preset, over the YAML's and --config's")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--n-envs", type=int, default=None, help="override the YAML's n_envs")
    p.add_argument("--eval-suite", default=EVAL_SUITE,
                   help=f"fixed evaluation set on which the shipped model is chosen: {VALIDATION!r} (randomised "
                        f"scenarios of the training distribution) or a suite name (default: {EVAL_SUITE})")
    p.add_argument("--eval-freq", type=int, default=EVAL_FREQ, help=f"timesteps between evaluations ({EVAL_FREQ})")
    p.add_argument("--checkpoint-freq", type=int, default=CHECKPOINT_FREQ,
                   help=f"timesteps between checkpoints ({CHECKPOINT_FREQ})")
    p.add_argument("--resume", action="store_true", help="continue from the latest checkpoint in --out")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                   help="run --seeds x --grid as Ray Tune trials, each a run into OUT/<trial> with the artifacts of "
                        "tcenv train (ADDRESS from `ray start --head`, or 'auto'; without it a local Ray instance). "
                        "Needs the ray extra")
    p.add_argument("--seeds", default=None, metavar="S1,S2", help="seeds of a --ray sweep (default: --seed)")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2",
                   help="a hyperparameter of the YAML's env-id entry and its values, for a --ray sweep (repeatable)")


def run(args: argparse.Namespace) -> int:
    """Run ``tcenv train`` with the parsed ``args`` (see the module docstring); returns the exit status."""
    try:
        import agents.rl.training  # noqa: F401  (the training extra: stable-baselines3, torch)
    except ImportError as exc:
        raise SystemExit(f"tcenv train needs the training extra: pip install -e '.[train]' ({exc})") from None
    if args.ray is not None:
        return _sweep(args)
    if args.seeds or args.grid:
        raise SystemExit("tcenv train: --seeds and --grid are for a --ray sweep")
    meta = train_one(args, args.seed, {}, Path(args.out))
    print(json.dumps({k: meta[k] for k in ("timesteps", "wall_time_s", "best_eval_mean_time_s")}, indent=2))
    print(f"references on {args.eval_suite}: " + ", ".join(f"{k} {v:.2f} s" for k, v in meta["references"].items()))
    print(f"wrote {Path(args.out) / 'model.zip'}, vecnormalize.pkl, metadata.json, learning_curve.png")
    return 0


def train_one(args: argparse.Namespace, seed: int, overrides: dict[str, Any], out: Path) -> dict[str, Any]:
    """One training run into ``out`` with ``overrides`` of the YAML's env-id entry; its metadata and references."""
    from agents.rl.training import HYPERPARAMS, reference_times, train
    from tcenv.envs.config import EnvConfig
    from tcenv.plots.learning import plot_learning_curve

    hyperparams = args.hyperparams
    config = dict(args.config or {})
    if args.preset:  # a file by its absolute path, so that the run's hyperparams.yml works from anywhere
        config["preset"] = str(Path(args.preset).resolve()) if args.preset.endswith(".toml") else args.preset
    if config:
        overrides = {**overrides, "env_kwargs": _env_kwargs(Path(args.hyperparams or HYPERPARAMS), config)}
    if overrides:
        out.mkdir(parents=True, exist_ok=True)
        hyperparams = _with_overrides(Path(args.hyperparams or HYPERPARAMS), overrides, out / "hyperparams.yml")
    meta = train(out, timesteps=args.timesteps, hyperparams=hyperparams, seed=seed, resume=args.resume,
                 eval_suite=args.eval_suite, eval_freq=args.eval_freq, checkpoint_freq=args.checkpoint_freq,
                 progress_bar=not args.no_progress, n_envs=args.n_envs)
    ev = meta["evaluations"]
    refs = reference_times(args.eval_suite, EnvConfig.from_mapping(meta["env_config"]))
    plot_learning_curve(ev["timesteps"], ev["mean_time_s"], refs, out / "learning_curve.png",
                        f"PPO on {meta['env_id']}, evaluation set {args.eval_suite}")
    return {**meta, "references": refs}


def _json_object(text: str) -> dict[str, Any]:
    """``--config``: a JSON object."""
    value = json.loads(text)
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"{text!r}: allowed a JSON object of env settings")
    return value


def _env_kwargs(base: Path, config: dict[str, Any]) -> dict[str, Any]:
    """The YAML ``base``'s ``env_kwargs`` with ``config`` on top of its env config."""
    from agents.rl.training import load_hyperparams

    env_kwargs = dict(load_hyperparams(base).get("env_kwargs") or {})
    return {**env_kwargs, "config": {**(env_kwargs.get("config") or {}), **config}}


def _with_overrides(base: Path, overrides: dict[str, Any], path: Path) -> Path:
    """A copy of the RL-Zoo YAML ``base`` with ``overrides`` in its one env-id entry, written to ``path``."""
    import yaml

    from agents.rl.training import load_hyperparams

    env_id = load_hyperparams(base)["env_id"]
    data = yaml.safe_load(base.read_text())
    data[env_id] = {**data[env_id], **overrides}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    load_hyperparams(path)  # an unknown key fails here, before a trial starts
    return path


def parse_grid(items: list[str]) -> dict[str, list[Any]]:
    """``["learning_rate=lin_1e-4,lin_5e-5", "gamma=0.99"]`` -> ``{"learning_rate": [...], "gamma": [0.99]}``."""
    import yaml

    grid: dict[str, list[Any]] = {}
    for item in items:
        key, sep, values = item.partition("=")
        if not sep or not key or not values:
            raise SystemExit(f"tcenv train: --grid {item!r}: allowed KEY=V1,V2,...")
        grid[key.strip()] = [yaml.safe_load(v) for v in values.split(",")]
    return grid


def _sweep(args: argparse.Namespace) -> int:
    """``--ray``: every seed x grid point as a Tune trial; prints one line per trial."""
    try:
        from agents.cluster.tune import sweep
    except ImportError as exc:
        raise SystemExit(f"tcenv train --ray needs the ray extra: pip install -e '.[ray]' ({exc})") from None
    out = Path(args.out).resolve()
    # the trials may run elsewhere, in another working directory
    if args.hyperparams is not None:
        args.hyperparams = Path(args.hyperparams).resolve()
    if Path(args.eval_suite).suffix == ".toml":
        args.eval_suite = str(Path(args.eval_suite).resolve())
    seeds = [int(s) for s in args.seeds.split(",")] if args.seeds else [args.seed]
    grid = parse_grid(args.grid)
    if grid:  # every key checked before any trial starts
        import tempfile

        from agents.rl.training import HYPERPARAMS

        with tempfile.TemporaryDirectory() as tmp:
            _with_overrides(Path(args.hyperparams or HYPERPARAMS), {k: v[0] for k, v in grid.items()},
                            Path(tmp) / "hyperparams.yml")

    def trial(point: dict[str, Any]) -> dict[str, Any]:
        overrides = {k: point[k] for k in grid}
        meta = train_one(args, int(point["seed"]), overrides, out / trial_name(point["seed"], overrides))
        return {"timesteps": meta["timesteps"], "wall_time_s": meta["wall_time_s"],
                "best_eval_mean_time_s": meta["best_eval_mean_time_s"],
                "best_eval_timesteps": meta["best_eval_timesteps"]}

    rows = sweep(trial, {"seed": seeds, **grid}, out, address=args.ray or None)
    for row in rows:
        print(json.dumps({"run": str(out / trial_name(row["seed"], {k: row[k] for k in grid})),
                          **{k: row[k] for k in ("seed", *grid, "timesteps", "best_eval_mean_time_s")}}))
    return 0


def trial_name(seed: int, overrides: dict[str, Any]) -> str:
    """The run directory of one trial: ``seed0`` or ``seed0-gamma=0.99``."""
    return "-".join([f"seed{seed}", *(f"{k}={v}" for k, v in overrides.items())])
