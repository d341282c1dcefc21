"""Train the shipped v1 PPO policy and install it in agents/rl/models/ppo_acceleration_v1.

    python scripts/train_ppo.py [--seeds 0,1] [--ray] [--out runs/ppo_v1_shipped] [--config JSON]
    python scripts/train_ppo.py --from-scratch RUN [RUN ...]
    python scripts/train_ppo.py --from-scratch RUN [RUN ...] --dest general   # a v6 run: the general model

With a warm start (the first form): trains ``tcenv train`` with agents/rl/hyperparams/ppo_v1.yml once
per seed (as Ray Tune trials with ``--ray``): the warm start (behaviour clone of envelope-search with
DAgger), then PPO, each run keeping its best model on the validation set (agents.rl.validation:
randomised scenarios of the training distribution; the default and held-out suites are never used to
choose). Of the seeds, the run with the best validation figure (the mean of the per-scenario gaps to the
oracle) is installed.

From scratch (``--from-scratch``): installs the best on validation (``--select-on``, by default the most
targets reached, then the lowest mean per-scenario gap) of finished runs of ``scripts/from_scratch.py``
whose saved model is the best by that criterion (SB3 PPO with the RL Zoo file
agents/rl/hyperparams/from_scratch.yml: no teacher, no demonstrations, no warm start), with a
``metadata.json`` written from the run's record and learning curve. ``--dest general`` installs a run of
many vehicles (``tcenv/Acceleration-v6``, or v4, v5) as the general model, ``agents/rl/models/ppo_general_v6``.

Then the installed weights (and a warm start's, where there is one) run the validation set, the default
suite and the held-out suite once, under the protections, beside the oracle; both gap figures go to
``comparison.json`` beside the model and to stdout, followed by the default and held-out leaderboards of
``tcenv bench --protections``.
"""

from __future__ import annotations

import argparse
import csv
import json
import pickle
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np

from agents.gaps import gap_of_mean_time_pct, gaps
from agents.rl.evaluation import policy_times, set_oracle_times
from agents.rl.ppo import SHIPPED_GENERAL, SHIPPED_V1, PPOPolicy
from agents.rl.sb3_vec_env import NativeVecEnv
from agents.rl.selection import selection_key
from agents.rl.training import (
    HYPERPARAMS_DIR,
    evaluate_on_suite,
    evaluation_scenarios,
    library_versions,
    load_hyperparams,
    oracle_times,
    reference_times,
)
from agents.rl.validation import (
    FLEET_VALIDATION_SIZE,
    SCENARIOS_PER_VEHICLE,
    VALIDATION_SIZE,
    EvaluationSet,
    evaluation_set,
    validation_configs,
)
from tcenv import __version__
from tcenv.cli import main as tcenv_main
from tcenv.commands.bench import DEFAULT_POLICIES
from tcenv.config.presets import load_preset
from tcenv.config.suites import load_suite
from tcenv.envs.config import EnvConfig
from tcenv.envs.observation import config_observation_entries
from tcenv.plots.learning import plot_learning_curve

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = ("model.zip", "vecnormalize.pkl", "metadata.json", "pretrain.json", "learning_curve.png",
             "warm_start_model.zip", "warm_start_vecnormalize.pkl")
#: what a from-scratch run installs (no pretraining record, no warm start)
FROM_SCRATCH_ARTIFACTS = ("model.zip", "vecnormalize.pkl", "metadata.json", "learning_curve.png",
                          "learning_curve.csv")
#: the validation criteria a from-scratch model may be installed by: the targets reached first (the default), or
#: the mean per-scenario gap alone, as ``tcenv train`` chooses
SHIPPED_SELECT_ON = ("reached_then_gap", "mean_scenario_gap")
#: the (name, weights, observation statistics) that ``compare`` runs where the files are there
WEIGHTS = (("ppo", "model.zip", "vecnormalize.pkl"),
           ("warm start", "warm_start_model.zip", "warm_start_vecnormalize.pkl"))


def compare(run: Path) -> dict[str, Any]:
    """Both gap figures of the shipped weights (and of a warm start) on validation, default and held-out.

    A model of many vehicles, or one chosen on several validation sets joined: ``compare_fleet``.
    """
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    meta = json.loads((run / "metadata.json").read_text())
    cfg = EnvConfig.from_mapping(meta["env_config"])
    if cfg.vehicles is not None or "sets" in meta["evaluation_set"]:  # validation across vehicles
        return compare_fleet(run, cfg, meta["evaluation_set"].get("sets"))
    models = {name: (PPO.load(run / zip_name, device="cpu"),
                     VecNormalize.load(str(run / pkl), NativeVecEnv(1, config=cfg, version=1)).obs_rms)
              for name, zip_name, pkl in WEIGHTS if (run / zip_name).is_file()}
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


def compare_fleet(run: Path, cfg: EnvConfig, chosen_on: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """``compare`` for a model of many vehicles: the validation set across its vehicles, the suites on its preset.

    ``chosen_on``: the metadata's validation sets (``evaluation_set["sets"]``) where the run chose on several
    joined (of one vehicle or many): the validation figure is on all of them, as the run's was.
    """
    policy = PPOPolicy(run)
    preset = load_preset(cfg.preset)
    drawn = [(label, evaluation_set(c), c) for label, c in validation_configs(
        cfg, [v["overrides"] for v in (chosen_on or [])[1:]])]
    out: dict[str, Any] = {}
    for name in ("validation", "default", "heldout"):
        if name == "validation":
            es = EvaluationSet.joined(name, [e for _, e, _ in drawn])
            oracle = np.concatenate([set_oracle_times(e, c) for _, e, c in drawn])
        else:
            es = EvaluationSet.on_vehicle(name, preset, load_suite(name).scenarios)
            oracle = set_oracle_times(es, cfg)
        t = policy_times(policy, es, cfg)
        out[name] = {"scenarios": len(es), "oracle_mean_time_s": float(oracle.mean()),
                     "ppo": {**gaps(t, oracle), "failed": int(np.sum(t >= es.limits))}}
        if name == "validation" and len(drawn) > 1:  # each set's own figure beside the joint one
            parts = EvaluationSet.parts([e for _, e, _ in drawn])
            out[name]["by_set"] = {label: gaps(t[part], oracle[part])
                                   for (label, _, _), part in zip(drawn, parts, strict=True)}
    return out


def _key(select_on: str, evaluations: dict[str, list[float]], i: int) -> tuple[float, float]:
    """``selection_key`` of the ``i``-th evaluation of a run's ``evaluations`` (metadata.json's lists)."""
    return selection_key(select_on, evaluations["mean_time_s"][i], evaluations["reached"][i],
                         evaluations["mean_scenario_gap_pct"][i])


def hyperparameter_file(recorded: str) -> Path:
    """The RL-Zoo file a run's record names: a recipe's file name, or the path ``--hyperparams`` was given.

    That path is absolute, or relative to the directory the run started in, the project root as the
    documented commands run (``agents/rl/hyperparams/ablations/v6_lin_lr.yml``).
    """
    path = Path(recorded)
    candidates = [path] if path.is_absolute() else [Path.cwd() / path, ROOT / path, HYPERPARAMS_DIR / path]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"the run's hyperparameter file {recorded!r} is not at any of "
                            f"{', '.join(str(c) for c in candidates)}")


def from_scratch_metadata(run: Path, select_on: str = "reached_then_gap") -> dict[str, Any]:
    """The shipped model's ``metadata.json`` (as ``tcenv train`` writes it) of a ``scripts/from_scratch.py`` run.

    From the run's ``record.json`` and ``learning_curve.csv``. ``select_on`` (one of ``SHIPPED_SELECT_ON``):
    the criterion the installed evaluation is the best by. Refuses a run that is not SB3 PPO, or whose saved
    model (the best by the run's own ``--select-on``) is not the best by ``select_on`` too.
    """
    if select_on not in SHIPPED_SELECT_ON:
        raise ValueError(f"select_on = {select_on!r}: the shipped policy is chosen by {' or '.join(SHIPPED_SELECT_ON)}")
    import gymnasium as gym

    import tcenv  # noqa: F401  (registers the ids)

    record = json.loads((run / "record.json").read_text())
    if record.get("algo") != "sb3-ppo":
        raise ValueError(f"{run}: an {record.get('algo')!r} run; the shipped policy is SB3 PPO ('sb3-ppo')")
    with (run / "learning_curve.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    cfg = gym.make(record["env_id"], config=record.get("config_overrides") or {}).unwrapped.config
    oracle_mean_s = float(record["validation_oracle_mean_time_s"])
    mean_s = [float(r["validation_mean_time_s"]) for r in rows]
    evaluations = {"timesteps": [float(r["timesteps"]) for r in rows], "mean_time_s": mean_s,
                   "reached": [float(r["validation_reached"]) for r in rows],
                   "gap_mean_time_pct": [gap_of_mean_time_pct([m], [oracle_mean_s]) for m in mean_s],
                   "mean_scenario_gap_pct": [float(r["validation_mean_scenario_gap_pct"]) for r in rows]}
    best = min(range(len(rows)), key=lambda i: _key(select_on, evaluations, i))
    if evaluations["timesteps"][best] != float(record["best_timesteps"]):
        # only the run's own pick was saved
        raise ValueError(f"{run}: its saved model, the best by {record.get('selected_on')!r}, is at "
                         f"{record['best_timesteps']} timesteps; the best by {select_on!r} is at "
                         f"{evaluations['timesteps'][best]:.0f} (train with from_scratch.py --select-on {select_on})")
    with (run / "vecnormalize.pkl").open("rb") as fh:
        clip_obs = float(pickle.load(fh).clip_obs)
    # the sets the run chose on (0.30.0 on: its own and those of --also-validate, joined); earlier records: its own
    sets = record.get("validation_sets")
    size = (sum(int(v["scenarios"]) for v in sets) if sets
            else VALIDATION_SIZE if cfg.vehicles is None else FLEET_VALIDATION_SIZE)
    hp = load_hyperparams(hyperparameter_file(str(record["hyperparams"])), record["env_id"])
    return {
        "tcenv_version": __version__, "env_id": record["env_id"], "env_config": cfg.to_mapping(),
        "observation_size": len(config_observation_entries(cfg)),
        "training": "from scratch (no teacher, no demonstrations, no warm start): domain randomisation over "
                    "env_config's random_* ranges" + ("" if cfg.vehicles is None else
                                                      f" and the vehicles of the set {cfg.vehicles!r}"),
        "evaluation_suite": "validation",
        "timesteps": int(record["timesteps"]), "seed": int(record["seed"]), "n_envs": int(hp["n_envs"]),
        "hyperparameters": Path(str(record["hyperparams"])).name, "trained_by": "scripts/from_scratch.py",
        # the run's own libraries where its record has them (0.29.0 on): those it trained with, not the installer's
        "libraries": record.get("libraries") or library_versions(), "wall_time_s": float(record["total_wall_s"]),
        "learn_wall_time_s": float(record["train_wall_s"]), "clip_obs": clip_obs, "relative_gear": False,
        "selected_on": select_on, "best_eval_mean_time_s": mean_s[best],
        "best_eval_timesteps": evaluations["timesteps"][best], "evaluations": evaluations,
        "evaluation_set": {"name": "validation", "scenarios": size, "seed": int(record["validation_seed"]),
                           "size": size, "oracle_mean_time_s": oracle_mean_s,
                           **({} if cfg.vehicles is None else {"vehicles": cfg.vehicles,
                                                               "scenarios_per_vehicle": SCENARIOS_PER_VEHICLE}),
                           **({} if not sets or len(sets) == 1 else {"sets": sets})},
    }


def _clear_installed(dest: Path | None = None) -> None:
    """Remove an installed model's files of either kind, so that no earlier warm start is left beside a new model.

    ``dest``: the model's directory (default ``SHIPPED_V1``, read when called).
    """
    dest = SHIPPED_V1 if dest is None else dest
    for name in {*ARTIFACTS, *FROM_SCRATCH_ARTIFACTS, "comparison.json"}:
        (dest / name).unlink(missing_ok=True)


def _index(meta: dict[str, Any]) -> int:
    """The index of the installed evaluation in a metadata's ``evaluations``."""
    return meta["evaluations"]["timesteps"].index(meta["best_eval_timesteps"])


def install_from_scratch(runs: list[Path], select_on: str = "reached_then_gap",
                         dest: Path | None = None) -> tuple[Path, dict[str, Any]]:
    """Install the from-scratch run whose saved model is the best on validation by ``select_on`` in ``dest``.

    ``dest``: default ``SHIPPED_V1`` (read when called). Returns the run and its metadata.
    """
    dest = SHIPPED_V1 if dest is None else dest
    metas = {run: from_scratch_metadata(run, select_on) for run in runs}
    for run, m in metas.items():  # the general model is one of many vehicles, ppo-v1 one of one
        many = m["env_config"].get("vehicles") is not None
        if many != (dest == SHIPPED_GENERAL):
            raise ValueError(f"{run}: a run of {m['env_id']} ({'many vehicles' if many else 'one vehicle'}) cannot be "
                             f"installed in {dest.name} (--dest {'v1' if many else 'general'} is its place)")

    chosen_on = {run: [(v["label"], v["overrides"]) for v in m["evaluation_set"].get("sets", [])]
                 for run, m in metas.items()}
    if len({json.dumps(c) for c in chosen_on.values()}) > 1:  # a figure on other scenarios is no ranking
        raise ValueError("the runs chose on different validation sets: " + "; ".join(
            f"{run}: {[label for label, _ in c] or 'its own'}" for run, c in chosen_on.items()))

    def best(r: Path) -> tuple[float, float]:
        return _key(select_on, metas[r]["evaluations"], _index(metas[r]))

    # the one choice made between runs, on the validation set only, by the same criterion as within them
    run = min(runs, key=best)
    print(f"each run's best model on validation by {select_on}: " + ", ".join(
        f"{r} (seed {metas[r]['seed']}): reached {metas[r]['evaluations']['reached'][_index(metas[r])]:.0f}, "
        f"mean per-scenario gap {metas[r]['evaluations']['mean_scenario_gap_pct'][_index(metas[r])]:+.3f} %"
        for r in runs) + f"; installing {run}")
    meta = metas[run]
    dest.mkdir(parents=True, exist_ok=True)
    _clear_installed(dest)
    shutil.copy2(run / "best_model.zip", dest / "model.zip")
    shutil.copy2(run / "vecnormalize.pkl", dest / "vecnormalize.pkl")
    shutil.copy2(run / "learning_curve.csv", dest / "learning_curve.csv")
    (dest / "metadata.json").write_text(json.dumps(meta, indent=2))
    ev = meta["evaluations"]
    cfg = EnvConfig.from_mapping(meta["env_config"])
    # many vehicles: the oracle's mean on the validation set (a benchmark of the set runs one vehicle)
    lines = (reference_times("validation", cfg) if cfg.vehicles is None
             else {"oracle": meta["evaluation_set"]["oracle_mean_time_s"]})
    plot_learning_curve(np.array(ev["timesteps"]), np.array(ev["mean_time_s"]), lines,
                        dest / "learning_curve.png", f"PPO from scratch on {meta['env_id']}, validation set")
    return run, meta


def main() -> int:
    """Train (or take finished from-scratch runs), choose, install, compare and print; returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--ray", action="store_true", help="the seeds as Ray Tune trials on a local Ray instance")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "ppo_v1_shipped")
    ap.add_argument("--config", default=None, metavar="JSON",
                    help="env settings on top of ppo_v1.yml's, as in `tcenv train --config`")
    ap.add_argument("--eval-freq", type=int, default=65536,
                    help="timesteps between validation runs (default 65536: every other 32k-step rollout)")
    ap.add_argument("--from-scratch", type=Path, nargs="+", default=None, metavar="RUN",
                    help="install the best of these finished scripts/from_scratch.py runs instead of training "
                         "with the warm start")
    ap.add_argument("--select-on", choices=SHIPPED_SELECT_ON, default=SHIPPED_SELECT_ON[0],
                    help="with --from-scratch: the validation criterion, within each run and between the runs")
    ap.add_argument("--dest", choices=("v1", "general"), default="v1",
                    help="with --from-scratch: install as ppo-v1 (a v1 run) or as ppo-general (a run of many "
                         "vehicles)")
    args = ap.parse_args()
    dest = SHIPPED_GENERAL if args.dest == "general" else SHIPPED_V1
    if args.dest == "general" and args.from_scratch is None:
        ap.error("--dest general installs finished runs of many vehicles: give them with --from-scratch")
    if args.from_scratch is not None:
        if args.ray or args.config:
            ap.error("--from-scratch installs finished runs: --ray and --config are for training")
        run, meta = install_from_scratch(args.from_scratch, args.select_on, dest)
        seeds, start = [json.loads((r / "record.json").read_text())["seed"] for r in args.from_scratch], "from scratch"
    else:
        seeds, start = [int(s) for s in args.seeds.split(",")], "warm start"
        common = ["--eval-freq", str(args.eval_freq), "--no-progress",
                  *(["--config", args.config] if args.config else [])]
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
        run, meta = args.out / f"seed{best}", runs[best]
        print("validation mean per-scenario gap of each seed's best model: " + ", ".join(
            f"seed {s}: {min(runs[s]['evaluations']['mean_scenario_gap_pct']):+.3f} %" for s in seeds)
            + f"; installing seed {best}")
        SHIPPED_V1.mkdir(parents=True, exist_ok=True)
        _clear_installed()
        for name in ARTIFACTS:
            shutil.copy2(run / name, SHIPPED_V1 / name)
    comparison = {"start": start, "seeds": seeds, "chosen_seed": meta["seed"],
                  "run": str(run.resolve().relative_to(ROOT) if run.resolve().is_relative_to(ROOT) else run),
                  **compare(dest)}
    (dest / "comparison.json").write_text(json.dumps(comparison, indent=2))
    print(f"installed {run} in {dest}")
    print("| set | weights | gap of the mean time | mean per-scenario gap | failed |")
    print("|---|---|---|---|---|")
    for suite in ("validation", "default", "heldout"):
        for name, _, _ in reversed(WEIGHTS):
            if name in comparison[suite]:
                r = comparison[suite][name]
                print(f"| {suite} ({comparison[suite]['scenarios']}) | {name} | {r['gap_mean_time_pct']:+.3f} % | "
                      f"{r['mean_scenario_gap_pct']:+.3f} % | {r['failed']} |")
    for suite in ("default", "heldout"):
        tcenv_main(["bench", "--suite", suite, "--protections", "--policies", DEFAULT_POLICIES, "--out",
                    str(args.out / f"bench_{suite}"), "--no-progress"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
