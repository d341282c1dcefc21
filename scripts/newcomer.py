"""A newcomer's PPO: Stable-Baselines3 PPO with its default hyperparameters on ``make_vec_env`` of an env id.

Training uses nothing of the project but the registered id: ``make_vec_env(env_id, n_envs)`` with the id's
defaults and ``PPO("MlpPolicy", env, seed=seed)``; no YAML, no observation normalisation, no project helper.
Issue 27 also allows the few settings a newcomer changes first, ``n_steps``, ``batch_size`` and ``gamma``
(``--ppo '{"n_steps": 256}'``; ``NEWCOMER_KNOBS``, any other key is refused); the record names them.
A checkpoint is saved every ``--checkpoint-every`` steps (SB3's ``CheckpointCallback``, which changes no
training step) with its wall time, and evaluated afterwards, so that evaluation costs the run no time:

    python scripts/newcomer.py --seed 0 --out out/newcomer          # the newest id; --env-id for another
    python scripts/newcomer.py --seed 0 --ppo '{"n_steps": 256}'    # with a newcomer's first change
    python scripts/newcomer.py --evaluate out/newcomer/tcenv-Acceleration-v3-seed0   # curve + final figures
    python scripts/newcomer.py --table out/newcomer                                  # the runs' table

The evaluation drives the simulator with each checkpoint's deterministic policy (``PPOPolicy.from_model``)
under the id's rules: every checkpoint on the validation set (128 scenarios of the id's training
distribution; 64 on their vehicles where the id drives many), the last one also on the default and held-out
suites (on the id's preset) and the test set (200 scenarios; 96 on their vehicles). The gap
to the oracle is given both ways; a failure counts as the scenario's time limit.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.gaps import SCENARIO_GOAL_PCT, WITHIN_PCT, first_within, gaps, scenario_gaps_pct, scenarios_over_pct
from agents.rl.validation import EvaluationSet, evaluation_set, fresh_test_set
from tcenv.config.presets import load_preset
from tcenv.config.suites import load_suite
from tcenv.envs.config import EnvConfig, env_config
from tcenv.envs.registration import NEWEST_ENV_ID, env_version

#: the PPO settings a newcomer changes first (issue 27); every other one stays SB3's default
NEWCOMER_KNOBS = ("n_steps", "batch_size", "gamma")


def _knobs(ppo: dict[str, Any] | None) -> dict[str, Any]:
    """``ppo`` checked against ``NEWCOMER_KNOBS`` (a clear error names any other key)."""
    ppo = dict(ppo or {})
    unknown = sorted(set(ppo) - set(NEWCOMER_KNOBS))
    if unknown:
        raise ValueError(f"a newcomer's run changes only {', '.join(NEWCOMER_KNOBS)} of SB3's PPO defaults; "
                         f"got {', '.join(unknown)}")
    return ppo


def train(env_id: str, seed: int, n_envs: int, timesteps: int, every: int, out: Path,
          config: dict[str, Any] | None = None, name: str | None = None,
          ppo: dict[str, Any] | None = None) -> Path:
    """Train one seed with SB3's defaults; returns the run's folder (``record.json``, ``checkpoints/``).

    ``config``: overrides of the id's defaults, for ablations (a newcomer's row has none). ``ppo``: a
    newcomer's first changes of SB3's PPO defaults (``NEWCOMER_KNOBS`` only).
    """
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    import tcenv  # noqa: F401  (registers the ids)
    from agents.rl.training import library_versions

    ppo = _knobs(ppo)
    run = out / (name or f"{env_id.replace('/', '-')}-seed{seed}")
    (run / "checkpoints").mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    walls: list[dict[str, float]] = []

    class Checkpoints(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps // every > len(walls):
                walls.append({"timesteps": self.num_timesteps, "wall_s": time.perf_counter() - t0})
                self.model.save(run / "checkpoints" / f"model_{self.num_timesteps}")
            return True

    env = make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs={"config": config} if config else None)
    model = PPO("MlpPolicy", env, seed=seed, verbose=0, **ppo)
    model.learn(timesteps, callback=Checkpoints())
    if not walls or walls[-1]["timesteps"] != model.num_timesteps:
        model.save(run / "checkpoints" / f"model_{model.num_timesteps}")
        walls.append({"timesteps": model.num_timesteps, "wall_s": time.perf_counter() - t0})
    record = {"env_id": env_id, "config_overrides": config or {}, "seed": seed, "n_envs": n_envs,
              "timesteps": int(model.num_timesteps),
              "wall_s": walls[-1]["wall_s"], "checkpoints": walls,
              "hyperparameters": "stable-baselines3 PPO defaults", "ppo_changes": ppo,
              "steps_per_s": model.num_timesteps / walls[-1]["wall_s"], "libraries": library_versions()}
    (run / "record.json").write_text(json.dumps(record, indent=1))
    return run


def _figures(model: Any, eval_set: EvaluationSet, cfg: EnvConfig) -> dict[str, Any]:
    """Both gap figures, the failures, the scenarios over the goal and the worst gap of ``model`` on ``eval_set``.

    Each scenario on its own vehicle; ``over_goal`` counts those more than ``SCENARIO_GOAL_PCT`` slow.
    """
    from agents.rl.evaluation import policy_times, set_oracle_times
    from agents.rl.ppo import PPOPolicy

    times = policy_times(PPOPolicy.from_model(model, None, cfg), eval_set, cfg)
    oracle = set_oracle_times(eval_set, cfg)
    g = gaps(times, oracle)
    per = scenario_gaps_pct(times, oracle)
    return {"gap_of_mean_pct": g["gap_mean_time_pct"], "mean_scenario_gap_pct": g["mean_scenario_gap_pct"],
            "failed": int(np.sum(times >= eval_set.limits)), "over_goal": scenarios_over_pct(times, oracle),
            "worst_scenario_gap_pct": float(np.max(per))}


def evaluate(run: Path) -> dict[str, Any]:
    """The validation curve of a run's checkpoints and its last model's figures; written to its record."""
    from stable_baselines3 import PPO

    record = json.loads((run / "record.json").read_text())
    env_id, overrides = record["env_id"], record.get("config_overrides") or None
    cfg = env_config(overrides, env_version(env_id))
    validation = evaluation_set(cfg)  # with its vehicles where the id drives many
    curve = []
    for point in record["checkpoints"]:
        model = PPO.load(run / "checkpoints" / f"model_{point['timesteps']}", device="cpu")
        curve.append({**point, **_figures(model, validation, cfg)})
        print(f"{point['timesteps']:>9} {point['wall_s']:7.0f} s  validation {curve[-1]['gap_of_mean_pct']:+.2f} % / "
              f"{curve[-1]['mean_scenario_gap_pct']:+.2f} %  failed {curve[-1]['failed']}", flush=True)
    # the suites on the id's preset (the centre of its vehicles where it drives many); the test set of its own
    preset = load_preset(cfg.preset)
    final = {name: EvaluationSet.on_vehicle(name, preset, load_suite(name).scenarios)
             for name in ("default", "heldout")}
    final["test"] = fresh_test_set(cfg)
    figures = {name: _figures(model, es, cfg) for name, es in final.items()}
    for name, f in figures.items():
        print(f"final {name}: {f['gap_of_mean_pct']:+.2f} % / {f['mean_scenario_gap_pct']:+.2f} %, failed "
              f"{f['failed']}, over {SCENARIO_GOAL_PCT:g} % {f['over_goal']} of {len(final[name])}, "
              f"worst scenario {f['worst_scenario_gap_pct']:+.2f} %")
    record.update({"curve": curve, "final": figures})
    (run / "record.json").write_text(json.dumps(record, indent=1))
    return record


def table(root: Path) -> str:
    """A Markdown row per env id of the evaluated runs under ``root``: medians over their seeds.

    Beside the medians, each seed's last validation figure (the mean per-scenario gap), its failures and its
    scenarios over the goal, in seed order.
    """
    rows = []
    records = [json.loads(p.read_text()) for p in sorted(root.glob("*/record.json"))]
    by_id: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        if "final" in r:  # evaluated; an ablation's rows are its id with its overrides
            changes = {**(r.get("config_overrides") or {}), **(r.get("ppo_changes") or {})}
            overrides = " ".join(f"{k}={v}" for k, v in changes.items())
            by_id.setdefault(f"{r['env_id']} {overrides}".strip(), []).append(r)
    rows.append("| env id | seeds | steps/s | steps, minutes to within 5 / 2 / 1 % (validation, median) | "
                "validation per scenario, last model (per seed) | default | held-out | test | "
                "failed (default, held-out, test) | "
                f"over {SCENARIO_GOAL_PCT:g} % (default, held-out, test) |")
    rows.append("|---|---|---|---|---|---|---|---|---|---|")
    for env_id, rs in by_id.items():
        rs = sorted(rs, key=lambda r: r["seed"])  # the per-seed cells in seed order
        def med(key: str, name: str, rs: list[dict[str, Any]] = rs) -> float:
            return statistics.median(r["final"][name][key] for r in rs)

        within = []
        for pct in WITHIN_PCT:
            # the mean per-scenario gap with failures at the time limit, as every gap here
            hits = [first_within([(p["timesteps"], p["wall_s"], p["mean_scenario_gap_pct"]) for p in r["curve"]], pct)
                    for r in rs]
            ok = [h for h in hits if h is not None]
            # the median over the seeds, where every seed got there; else how many did
            within.append(f"{statistics.median(h[0] for h in ok) / 1e6:.2f} M, "
                          f"{statistics.median(h[1] for h in ok) / 60:.0f} min" if len(ok) == len(hits) else
                          f"{len(ok)}/{len(hits)} seeds")
        cells = [f"{med('gap_of_mean_pct', n):+.2f} % / {med('mean_scenario_gap_pct', n):+.2f} %"
                 for n in ("default", "heldout", "test")]

        def per_seed(key: str, rs: list[dict[str, Any]] = rs) -> str:
            # "?" for a run evaluated before the figure was recorded
            return ", ".join("/".join(str(r["final"][n].get(key, "?")) for r in rs)
                             for n in ("default", "heldout", "test"))
        # the spread of the seeds: a newcomer's median of 3 hides a slow seed (docs/results.md, 0.28.0)
        last = " / ".join(f"{r['curve'][-1]['mean_scenario_gap_pct']:+.2f}" for r in rs) + " %"
        rows.append(f"| {env_id} | {len(rs)} | {statistics.median(r['steps_per_s'] for r in rs):.0f} | "
                    f"{' / '.join(within)} | {last} | {' | '.join(cells)} | {per_seed('failed')} | "
                    f"{per_seed('over_goal')} |")
    return "\n".join(rows)


def main() -> None:  # noqa: D103
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env-id", default=NEWEST_ENV_ID, help=f"the id (default the newest, {NEWEST_ENV_ID})")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n-envs", type=int, default=8)
    ap.add_argument("--timesteps", type=float, default=1e6)
    ap.add_argument("--checkpoint-every", type=int, default=100_000)
    ap.add_argument("--out", type=Path, default=Path("out/newcomer"))
    ap.add_argument("--evaluate", type=Path, nargs="*", help="evaluate these runs (no training)")
    ap.add_argument("--config", type=json.loads, default=None, help="overrides of the id's defaults (ablations)")
    ap.add_argument("--ppo", type=json.loads, default=None,
                    help=f"a newcomer's first changes of SB3's PPO defaults: {', '.join(NEWCOMER_KNOBS)} (JSON)")
    ap.add_argument("--name", default=None, help="the run's folder name (default: <id>-seed<seed>)")
    ap.add_argument("--train-only", action="store_true", help="train, evaluate later with --evaluate")
    ap.add_argument("--table", type=Path, help="print the table of the evaluated runs under this folder")
    args = ap.parse_args()
    if args.table:
        print(table(args.table))
        return
    if args.evaluate:
        for run in args.evaluate:
            evaluate(run)
        return
    run = train(args.env_id, args.seed, args.n_envs, int(args.timesteps), args.checkpoint_every, args.out,
                args.config, args.name, args.ppo)
    print(f"trained: {run}", file=sys.stderr)
    if not args.train_only:
        evaluate(run)


if __name__ == "__main__":
    main()
