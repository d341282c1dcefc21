"""Zero-shot: policies on vehicles they were not trained on, beside each vehicle's oracle.

Each vehicle group is a preset (a real held-out vehicle) or a vehicle set (``tcenv/vehicle_sets``:
``interpolation`` inside the training ranges, ``extrapolation`` outside them, ``haulers`` of 70-126 t
inside ``train-wide``'s, all drawn around ``--centre``). Every vehicle runs the default and the held-out
suite (``vi-heavy`` and ``haulers``, slower than their targets: ``hauler``)
under v4's rules (the TCU protections, the adaptive integrator; ``--rules`` overrides them, such as
``'{"upshift_at_governor": true}'``); the oracle searches each vehicle's
scenarios (cached on disk). Both gap figures per group and suite: the gap of the mean time and the mean of
the per-scenario gaps (a failure counts as the time limit, for the oracle too); a scenario the oracle does
not reach either is counted in ``unreachable``.

    python scripts/zero_shot.py --policies ppo-general ppo-v1 envelope-search --out out/zero_shot
    python scripts/zero_shot.py --runs out/v4/visible-seed0 out/v4/hidden-seed0 --groups interpolation

``--runs``: from-scratch run directories (``scripts/from_scratch.py``: their best model) or saved model
directories (``metadata.json`` beside ``model.zip``, such as ``agents/rl/models/ppo_general_v6`` or an earlier
release's copy of it), each by its folder name. ``zero_shot.json`` also holds every scenario's time beside the
oracle's (``per_scenario``), for comparing two models scenario by scenario.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from agents.gaps import gaps
from agents.registry import make_policy
from agents.rl.evaluation import policy_times, set_oracle_times
from agents.rl.validation import EvaluationSet
from tcenv.analysis.vehicle_draw import vehicle_set_members
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.presets import load_preset
from tcenv.config.suites import load_suite
from tcenv.config.vehicle_sets import available_vehicle_sets, load_vehicle_set
from tcenv.envs.config import env_config

SUITES = ("default", "heldout")
#: vehicles too slow for the shipped suites' targets run a suite of their own
SUITES_BY_GROUP = {"vi-heavy": ("hauler",), "haulers": ("hauler",)}
DEFAULT_GROUPS = ("paper-14t", "fmtv", "vi-heavy", "interpolation", "extrapolation", "haulers")
RULES_VERSION = 4  # the env version whose rules (protections, integrator) the runs follow


def group_vehicles(name: str, centre: str) -> list[DrivelineConfig]:
    """The vehicles of a group: a shipped vehicle set's members around ``centre``, or a preset's (name or file)."""
    if name in available_vehicle_sets():
        return [d.config for d in vehicle_set_members(load_vehicle_set(name), load_preset(centre))]
    return [load_preset(name)]


def run_policy(run: Path) -> Any:
    """The best model of a from-scratch run directory, or a saved model directory, as a policy (its own env config)."""
    import pickle

    import gymnasium as gym
    from stable_baselines3 import PPO

    import tcenv  # noqa: F401  (registers the ids)
    from agents.rl.ppo import PPOPolicy

    if (run / "metadata.json").is_file():  # the shipped format (train_ppo.py's install)
        return PPOPolicy(run)
    record = json.loads((run / "record.json").read_text())
    made = gym.make(record["env_id"], config=record.get("config_overrides") or {}).unwrapped
    norm = run / "vecnormalize.pkl"
    obs_rms = None
    if norm.is_file():  # the saved VecNormalize without its envs: its statistics are what the policy needs
        with norm.open("rb") as fh:
            obs_rms = pickle.load(fh).obs_rms
    model = PPO.load(run / "best_model.zip", device="cpu")
    return PPOPolicy.from_model(model, obs_rms, made.config, {"clip_obs": 10.0, "continuous": False})


def evaluate(policies: dict[str, Any], groups: list[str], centre: str,
             rules: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """One row per policy, group and suite: both gap figures, failures, the oracle's unreachable scenarios.

    ``rules``: overrides of v4's rules for every run, the oracle's included (``{"upshift_at_governor": true}``).
    """
    cfg = env_config({"preset": centre, **(rules or {})}, RULES_VERSION)
    rows = []
    for group in groups:
        vehicles = group_vehicles(group, centre)
        for suite in SUITES_BY_GROUP.get(group, SUITES):
            scenarios = load_suite(suite).scenarios
            es = EvaluationSet(f"{group}/{suite}", tuple(v for v in vehicles for _ in scenarios),
                               tuple(sc.replace(name=f"{v.name}/{sc.name}") for v in vehicles for sc in scenarios))
            oracle = set_oracle_times(es, cfg)
            unreachable = oracle >= es.limits
            for name, policy in policies.items():
                t = policy_times(policy, es, cfg)
                row = {"policy": name, "group": group, "suite": suite, "vehicles": len(vehicles),
                       "scenarios": len(es), **gaps(t, oracle),
                       "failed": int(np.sum((t >= es.limits) & ~unreachable)),
                       "unreachable": int(np.sum(unreachable)),
                       "oracle_mean_time_s": float(np.mean(oracle))}
                print(json.dumps(row), flush=True)
                # a failure's time is the scenario's limit, as in the gaps
                rows.append({**row, "per_scenario": [
                    {"scenario": sc.name, "time_s": float(ti), "oracle_time_s": float(oi), "limit_s": float(li)}
                    for sc, ti, oi, li in zip(es.scenarios, t, oracle, es.limits, strict=True)]})
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    """Markdown: one row per policy, vehicle group and suite, both gap figures and the failures."""
    lines = ["| policy | vehicles | suite | gap of the mean time | mean per-scenario gap | failed | "
             "oracle unreachable |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['policy']} | {r['group']} ({r['vehicles']}) | {r['suite']} | "
                     f"{r['gap_mean_time_pct']:+.2f} % | {r['mean_scenario_gap_pct']:+.2f} % | {r['failed']} | "
                     f"{r['unreachable']} of {r['scenarios']} |")
    return "\n".join(lines)


def main() -> None:  # noqa: D103
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policies", nargs="*", default=[], help="registered policy names or specs")
    ap.add_argument("--runs", nargs="*", type=Path, default=[], help="from-scratch run directories")
    ap.add_argument("--groups", nargs="+", default=list(DEFAULT_GROUPS),
                    help=f"presets or vehicle sets (default: {' '.join(DEFAULT_GROUPS)})")
    ap.add_argument("--centre", default="paper-14t", help="the preset the vehicle sets are drawn around")
    ap.add_argument("--rules", type=json.loads, default=None,
                    help='overrides of the env config\'s rules, for every policy and the oracle (JSON, such as '
                         '\'{"upshift_at_governor": true}\')')
    ap.add_argument("--out", type=Path, default=Path("out/zero_shot"))
    args = ap.parse_args()
    policies: dict[str, Any] = {name: make_policy(name) for name in args.policies}
    policies.update({run.name: run_policy(run) for run in args.runs})
    if not policies:
        ap.error("name at least one policy (--policies) or run (--runs)")
    rows = evaluate(policies, args.groups, args.centre, args.rules)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "zero_shot.json").write_text(json.dumps(rows, indent=2))
    text = table(rows)
    (args.out / "zero_shot.md").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
