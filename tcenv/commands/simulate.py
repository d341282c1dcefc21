"""``tcenv simulate``: one acceleration run with a shift schedule; trace plot and JSON."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from tcenv.config.scenario import Scenario


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``tcenv simulate`` to ``p``."""
    p.add_argument("--preset", default="paper-14t", help="preset name or TOML path (default: paper-14t)")
    p.add_argument("--schedule", default="paper", help="shift schedule / policy (default: paper)")
    p.add_argument("--grade", type=float, default=0.0, help="road grade in %% (default 0)")
    p.add_argument("--soil", default="road", help="soil of the preset (default road)")
    p.add_argument("--payload", type=float, default=0.0, help="payload in kg (default 0)")
    p.add_argument("--target-kmh", type=float, default=80.0, help="target speed in km/h (default 80)")
    p.add_argument("--substep-ms", type=float, default=5.0,
                   help="integration sub-step in ms (default 5; the adaptive integrator's first)")
    p.add_argument("--integrator", choices=("fixed", "adaptive"), default="fixed",
                   help="fixed sub-steps (default, v0's and v1's) or adaptive ones (v2's)")
    p.add_argument("--out", type=Path, default=Path("out/simulate"), help="output directory")


def run(args: argparse.Namespace) -> int:
    """Run ``tcenv simulate`` with the parsed ``args`` (see the module docstring); returns the exit status."""
    from agents.registry import make_policy
    from tcenv.plots.trace import plot_run
    from tcenv.sim.run import accelerate

    scenario = Scenario(name="cli", grade_pct=args.grade, soil=args.soil, payload_kg=args.payload,
                        target_speed_kmh=args.target_kmh)
    policy = make_policy(args.schedule)
    res = accelerate(policy, scenario, preset=args.preset, substep_s=args.substep_ms / 1e3, integrator=args.integrator)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    summary = {"preset": args.preset, "schedule": args.schedule, "substep_s": args.substep_ms / 1e3,
               "integrator": args.integrator, **res.summary(0)}
    (out / "run.json").write_text(json.dumps(summary, indent=2))
    png = plot_run(res, out / "trace.png", title=f"{args.preset}, {args.schedule} schedule")
    e = summary["energy_j"]
    print(f"# {args.preset}, schedule {args.schedule}: {res.end_reason[0]}")
    for key in ("time_0_20_kmh_s", "time_0_40_kmh_s", "time_0_60_kmh_s", "time_to_target_s"):
        v = summary[key]
        print(f"{key:18s} {'-' if v is None else f'{v:.2f} s'}")
    print(f"shifts {summary['shifts']}, fuel {summary['fuel_kg']:.3f} kg")
    print(f"energy audit: engine work {e['engine_work'] / 1e6:.3f} MJ, residual {e['residual']:.1f} J "
          f"({100 * e['residual_relative']:.2e} %)")
    print(f"wrote {png} and {out / 'run.json'}")
    return 0
