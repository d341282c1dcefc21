"""``tcenv bench``: every policy on every scenario of a suite; leaderboard, results.json/.csv, plots."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from agents.cluster import DEFAULT_CHUNK  # a constant: the package imports no Ray

if TYPE_CHECKING:
    from agents.benchmark import Distributor
    from tcenv.sim.params import Protections

DEFAULT_POLICIES = (
    "paper,rpm-threshold,shift-map,tractive-optimal,tractive-envelope,envelope-search,oracle,ppo,ppo-v1,ppo-general,"
    "reference")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``tcenv bench`` to ``p``."""
    p.add_argument("--suite", default="default", help="suite name or TOML path (default: default)")
    p.add_argument("--policies", default=DEFAULT_POLICIES,
                   help="comma-separated policies: names, package.module:attr or shift-map .toml paths "
                        f"(default: {DEFAULT_POLICIES})")
    p.add_argument("--preset", default=None, help="override the suite's preset")
    p.add_argument("--protections", action="store_true",
                   help="run every policy under the TCU protections (the rules of tcenv/Acceleration-v1: no lock-up "
                        "and no upshift below clutches.min_engine_speed_rpm); default: v0's rules, none")
    p.add_argument("--upshift-at-governor", action="store_true",
                   help="with --protections: let an upshift through while the lock-up is open and the gearbox "
                        "input turns at or above the engine's rated speed (EnvConfig.upshift_at_governor; vehicles "
                        "whose ratio step exceeds rated over minimum speed)")
    p.add_argument("--integrator", choices=("fixed", "adaptive"), default="fixed",
                   help="the simulator's integrator: fixed 5 ms sub-steps (v0's and v1's, the default) or adaptive "
                        "ones (v2's: about five times faster, times within the integration error of the fixed ones)")
    p.add_argument("--trace-scenario", default=None, help="scenario for the trace plot (default: the suite's first)")
    p.add_argument("--out", type=Path, default=Path("out/bench"), help="output directory")
    p.add_argument("--resume", action="store_true",
                   help="reuse the records of policies that finished in an earlier run into --out (same tcenv "
                        "version, suite and its version, preset, rules, policy spec and model file); every "
                        "finished policy is written to OUT/records.jsonl as it finishes")
    p.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                   help="spread the policies and scenario chunks over a Ray cluster (ADDRESS from `ray start --head`, "
                        "or 'auto'); without ADDRESS a local Ray instance of this machine's cores. The same results as "
                        "the local run (needs the ray extra)")
    p.add_argument("--ray-chunk", type=int, default=DEFAULT_CHUNK, metavar="N",
                   help="scenarios per Ray task for policies whose results do not depend on their batch "
                        f"(default {DEFAULT_CHUNK})")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _distributor(args: argparse.Namespace) -> Distributor | None:
    """The Ray distributor of ``--ray`` (None without it)."""
    if args.ray is None:
        return None
    try:
        from agents.cluster.bench import RayDistributor
    except ImportError as exc:
        raise SystemExit(f"tcenv bench --ray needs the ray extra: pip install -e '.[ray]' ({exc})") from None
    return RayDistributor(address=args.ray or None, chunk_size=args.ray_chunk)


def run(args: argparse.Namespace) -> int:
    """Run ``tcenv bench`` with the parsed ``args`` (see the module docstring); returns the exit status."""
    from tqdm import tqdm

    from agents.benchmark import RecordStore, run_benchmark
    from tcenv.config.suites import load_suite
    from tcenv.plots.bench import plot_bracket, plot_gap, plot_traces

    if args.out.exists() and not args.out.is_dir():
        raise SystemExit(f"tcenv bench: --out {str(args.out)!r} is a file: allowed a directory (new or existing)")
    if args.upshift_at_governor and not args.protections:
        raise SystemExit("tcenv bench: --upshift-at-governor lifts one of the TCU protections: it needs --protections")
    rules: Protections = "governor" if args.upshift_at_governor else bool(args.protections)
    suite = load_suite(args.suite)
    policies = [p.strip() for p in args.policies.split(",") if p.strip()]
    if not policies:
        raise SystemExit("tcenv bench: --policies is empty")
    # checked before anything runs: a typo here must not cost a whole benchmark
    names = [s.name for s in suite.scenarios]
    sc = args.trace_scenario or names[0]
    if sc not in names:
        raise SystemExit(f"tcenv bench: --trace-scenario {sc!r} is not in suite {suite.name!r}: allowed {names}")
    with tqdm(total=len(policies), desc="bench", unit="policy", disable=args.no_progress, file=sys.stderr) as bar:

        def done(name: str) -> None:
            bar.set_postfix_str(name)
            bar.update(1)

        store = RecordStore(args.out / "records.jsonl", resume=args.resume)
        result = run_benchmark(suite, policies, preset=args.preset, progress=done, protections=rules,
                               store=store, distributor=_distributor(args), integrator=args.integrator)
    out: Path = args.out
    files = result.write(out)
    k = names.index(sc)
    if result.policies:
        files.append(plot_gap(result.summary(), out / "gap_to_oracle.png",
                              f"Suite {suite.name} v{suite.version}: gap to the oracle"))
        if "reference" in result.policies:
            times = {p: {r["scenario"]: r["time_s"] for r in result.records if r["policy"] == p}
                     for p in result.policies}
            files.append(plot_bracket(result.bracket(), times, out / "bracket.png",
                                      f"Suite {suite.name} v{suite.version}: the bracket per scenario"))
    # the fastest policy on the trace scenario, beside the paper's schedule
    reached = [p for p in result.policies if result.time(p, sc) is not None]
    best = min(reached, key=lambda p: result.time(p, sc) or 0.0) if reached else \
        (result.policies[0] if result.policies else None)
    if best is not None:
        show = [p for p in dict.fromkeys([best, "paper"]) if p in result.policies]
        if all(p in result.runs for p in show):
            files.append(plot_traces({p: result.runs[p] for p in show}, k, sc, out / f"traces_{sc}.png"))
        else:  # resumed or run on Ray: no traces here, so the trace scenario runs again, alone
            from agents.registry import make_policy
            from tcenv.sim.run import accelerate

            runs = {p: accelerate(make_policy(p), [suite.scenarios[k]], preset=result.preset,
                                  protections=rules, integrator=args.integrator) for p in show}
            files.append(plot_traces(runs, 0, sc, out / f"traces_{sc}.png"))
    print(result.leaderboard())
    print("wrote " + ", ".join(str(f) for f in files))
    return 0
