"""The bracket on scenario sets: does any registered policy beat the reference, and how wide is the bracket?

Every registered policy, the reference included, runs on each set through the benchmark, under
v0's rules and v1's (``--rules``). A set is a suite name, ``validation`` (the 128 scenarios of model
selection) or ``random:N:SEED`` (N fresh scenarios of v1's training distribution drawn from SEED). Per
set and rules it prints the number of scenarios on which some policy is faster than the reference (by
more than 0.01 %), the mean bracket width ``(T_ref - T_LB) / T_LB`` and where the reference and the lower
bound stand, and writes everything to ``--out`` as JSON.

    python scripts/bracket.py --sets default,heldout,hills,laden,soft-soil --rules v0,v1 --out out/bracket.json
    python scripts/bracket.py --sets validation,random:200:8128 --rules v1 --out out/bracket_random.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.benchmark import BEATS_REFERENCE_SLACK, BenchmarkResult, run_benchmark
from agents.registry import POLICIES
from agents.rl.validation import validation_scenarios
from tcenv.config.suites import Suite, load_suite
from tcenv.envs.config import V1_DEFAULTS, env_config


def scenario_set(spec: str) -> Suite:
    """A suite by name, ``validation`` or ``random:N:SEED`` (as a Suite for the benchmark)."""
    if spec == "validation" or spec.startswith("random:"):
        cfg = env_config(V1_DEFAULTS, version=1)
        if spec == "validation":
            scenarios = validation_scenarios(cfg)
        else:
            _, n, seed = spec.split(":")
            scenarios = [sc.replace(name=f"random-{i:03d}")
                         for i, sc in enumerate(validation_scenarios(cfg, seed=int(seed), size=int(n)))]
        return Suite(spec, "1", f"{spec} scenarios of v1's training distribution", cfg.preset, tuple(scenarios))
    return load_suite(spec)


def check(suite: Suite, protections: bool, chunk: int) -> dict[str, Any]:
    """Every registered policy and the reference on ``suite`` under one rule set: who beats it, the bracket.

    The suite runs in chunks of ``chunk`` scenarios, each a benchmark of its own (every policy and the
    reference's seeds run on the same chunk), merged into one result.
    """
    policies = list(POLICIES)
    t0 = time.perf_counter()
    parts = []
    for at in range(0, len(suite.scenarios), chunk):
        part = dataclasses.replace(suite, scenarios=suite.scenarios[at:at + chunk])
        parts.append(run_benchmark(part, policies, protections=protections))
        print(f"  {suite.name}: {at + len(part.scenarios)} of {len(suite.scenarios)} scenarios", flush=True)
    ran = [p for p in policies if all(p in r.policies for r in parts)]
    if "reference" not in ran:
        raise SystemExit(f"{suite.name}: the reference did not run: {[s for r in parts for s in r.skipped]}")
    records = [r for part in parts for r in part.records if r["policy"] in ran]
    res = BenchmarkResult(suite, parts[0].preset, ran, records, {}, protections,
                          [s for part in parts for s in part.skipped], parts[0].integrator,
                          {k: v for part in parts for k, v in part.lower_bounds.items()})
    wall = time.perf_counter() - t0
    ref = {r["scenario"]: r["time_s"] for r in res.records if r["policy"] == "reference"}
    beaten = []
    for r in res.records:
        t_ref = ref[r["scenario"]]
        if r["policy"] != "reference" and r["reached"] and (t_ref is None or
                                                            r["time_s"] < t_ref * (1.0 - BEATS_REFERENCE_SLACK)):
            beaten.append({"policy": r["policy"], "scenario": r["scenario"], "time_s": r["time_s"],
                           "reference_s": t_ref})
    widths = [(b["reference_s"] - b["lower_bound_s"]) / b["lower_bound_s"] for b in res.bracket()
              if b["reference_s"] is not None and b["lower_bound_s"]]
    return {"set": suite.name, "rules": "v1" if protections else "v0", "scenarios": len(suite.scenarios),
            "policies": res.policies, "skipped": res.skipped, "beaten": beaten,
            "scenarios_beaten": len({b["scenario"] for b in beaten}),
            "mean_bracket_width_pct": 100.0 * float(np.mean(widths)) if widths else None,
            "summary": res.summary(), "bracket": res.bracket(), "records": res.records, "wall_s": wall}


def main() -> None:
    """Check every set under every rule set; print a line each and write the JSON."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sets", default="default,heldout", help="comma-separated: suite names, validation, random:N:SEED")
    ap.add_argument("--rules", default="v0,v1", help="comma-separated: v0 (no protections), v1 (TCU protections)")
    ap.add_argument("--chunk", type=int, default=50, help="scenarios per benchmark run (memory; default 50)")
    ap.add_argument("--out", type=Path, default=Path("out/bracket.json"))
    args = ap.parse_args()
    rows = []
    for spec in args.sets.split(","):
        suite = scenario_set(spec.strip())
        for rules in args.rules.split(","):
            row = check(suite, protections=rules.strip() == "v1", chunk=args.chunk)
            rows.append(row)
            by = {r["policy"]: r for r in row["summary"]}
            oracle = by.get("oracle", {})
            print(f"{row['set']:>16} {row['rules']}: {row['scenarios']} scenarios, "
                  f"beaten on {row['scenarios_beaten']}, "
                  f"bracket width {row['mean_bracket_width_pct']:.1f} % (mean), reference "
                  f"{by['reference']['mean_time_s']:.3f} s mean, the oracle's gap to it "
                  f"{oracle.get('gap_to_reference_pct', float('nan')):+.2f} % / "
                  f"{oracle.get('mean_scenario_gap_to_reference_pct', float('nan')):+.2f} %, {row['wall_s']:.0f} s",
                  flush=True)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
