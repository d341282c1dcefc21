"""The simulator's integration error against the scipy reference integrator, for both integrators.

    python scripts/convergence.py [--target-kmh 60] [--broad N] [--seed 11]

Part 1 (the paper sequence, 0 to ``--target-kmh`` on level road): the paper schedule is run once at the
default sub-step to get a command history; exactly those commands are replayed open-loop by the fixed
integrator with sub-steps of 10, 5, 2.5 and 1 ms, by the adaptive one at several tolerances, and by
scipy's DOP853 (rtol 1e-9) with exact stick/slip, breakaway, ramp and protection events. Prints each one's
time to the target, its error against the reference, sub-steps per control period and the energy audit's
residual.

Part 2 (``--broad N``): the same comparison for the fixed (5 ms) and the adaptive integrator (its default
tolerance) on every scenario of the five suites under the paper schedule (v0's rules) and the tractive
envelope policy (v1's protections), and on ``N`` random v1 scenarios (seed ``--seed``) under four
rule-based policies with the protections: the mean, 95th percentile and largest error, and the largest
energy residual. A run the reference does not finish (a stall in the reference, say) is counted apart.
"""

from __future__ import annotations

import argparse

import numpy as np

from agents.baselines.paper import PaperPolicy
from agents.baselines.rpm_threshold import RpmThresholdPolicy
from agents.baselines.tractive_envelope import TractiveEnvelopePolicy
from agents.baselines.tractive_optimal import TractiveOptimalPolicy
from tcenv.config.scenario import Scenario
from tcenv.config.suites import load_suite
from tcenv.sim import layout as L
from tcenv.sim.reference import reference_run
from tcenv.sim.run import accelerate
from tcenv.sim.simulator import Readout, Simulator

SUBSTEPS_S = (0.01, 0.005, 0.0025, 0.001)
TOLERANCES = (1e-3, 3e-4, 1e-4, 1e-5)
SUITES = ("default", "heldout", "hills", "soft-soil", "laden")
PAD_PERIODS = 20  # control periods the last command is held after a run's end (2 s)


class Replay:
    """Plays a recorded command history back, one row per control period."""

    def __init__(self, commands: np.ndarray) -> None:
        self.commands = commands
        self.k = 0

    def reset(self, sim: object) -> None:
        self.k = 0

    def act(self, readout: Readout) -> np.ndarray:
        row = self.commands[min(self.k, len(self.commands) - 1)]
        self.k += 1
        return row[None, :].copy()


def replay(commands: np.ndarray, scenario: Scenario, protections: bool, **sim_kw: object) -> tuple[float, float,
                                                                                                     float]:
    """(time to target s, sub-steps per control period, energy residual) of ``commands`` replayed."""
    sim = Simulator("paper-14t", n=1, protections=protections, **sim_kw)  # type: ignore[arg-type]
    res = accelerate(Replay(commands), scenario, sim=sim)
    periods = int(res.end_index[0])
    return (float(res.target_time[0]), int(sim.I[0, L.I_SUBSTEPS]) / max(periods, 1),
            float(res.energy["residual_relative"][0]))


def paper_table(target_kmh: float) -> None:
    """Part 1 of the module docstring."""
    scenario = Scenario(target_speed_kmh=target_kmh)
    run = accelerate(PaperPolicy(), scenario)
    commands = np.vstack([run.commands[:, 0, :], np.repeat(run.commands[-1:, 0, :], PAD_PERIODS, axis=0)])
    ref = reference_run("paper-14t", scenario, commands)
    print(f"Paper sequence, 0-{target_kmh:.0f} km/h on level road; reference (DOP853, rtol 1e-9): "
          f"{ref.target_time:.4f} s\n")
    print("| integrator | time to target s | error vs reference | sub-steps per period | energy residual |")
    print("|---|---|---|---|---|")
    rows = [(f"fixed {h * 1e3:g} ms", {"substep_s": h}) for h in SUBSTEPS_S]
    rows += [(f"adaptive, tolerance {tol:g}", {"integrator": "adaptive", "tolerance": tol}) for tol in TOLERANCES]
    for label, kw in rows:
        t, per, resid = replay(commands, scenario, False, **kw)
        print(f"| {label} | {t:.4f} | {100 * (t / ref.target_time - 1):+.4f} % | {per:.1f} | {resid:.1e} |")


def broad_table(n_random: int, seed: int) -> None:
    """Part 2 of the module docstring."""
    import gymnasium as gym

    import tcenv  # noqa: F401  (registers the ids)

    cases: list[tuple[str, Scenario, object, bool]] = []
    for name in SUITES:
        for sc in load_suite(name).scenarios:
            cases.append((f"{name}/{sc.name}", sc, PaperPolicy(), False))
            cases.append((f"{name}/{sc.name} (envelope, protections)", sc, TractiveEnvelopePolicy(), True))
    core = gym.make("tcenv/Acceleration-v1").unwrapped.core
    rng = np.random.default_rng(seed)
    policies = (PaperPolicy, RpmThresholdPolicy, TractiveEnvelopePolicy, TractiveOptimalPolicy)
    for i in range(n_random):
        cases.append((f"random {i}", core.pick_scenario(rng, None), policies[i % len(policies)](), True))
    settings = {"fixed 5 ms": {}, "adaptive": {"integrator": "adaptive"}}
    errors: dict[str, list[tuple[float, str]]] = {k: [] for k in settings}
    residuals: dict[str, list[float]] = {k: [] for k in settings}
    steps: dict[str, list[float]] = {k: [] for k in settings}
    unfinished = 0
    for name, sc, policy, protections in cases:
        run = accelerate(policy, sc, protections=protections)  # type: ignore[arg-type]
        if not run.reached[0]:
            continue
        # the last command held a while longer: a reference a little slower than the run must not run out of them
        commands = np.vstack([run.commands[:, 0, :], np.repeat(run.commands[-1:, 0, :], PAD_PERIODS, axis=0)])
        ref = reference_run("paper-14t", sc, commands, protections=protections)
        if not np.isfinite(ref.target_time):
            unfinished += 1
            continue
        for label, kw in settings.items():
            t, per, resid = replay(commands, sc, protections, **kw)
            errors[label].append((100 * (t / ref.target_time - 1), name))
            residuals[label].append(abs(resid))
            steps[label].append(per)
    n = len(errors["fixed 5 ms"])
    print(f"\n{n} runs (suites x 2 policies, {n_random} random v1 scenarios; {unfinished} more the reference "
          "did not finish)\n")
    print("| integrator | mean abs error | 95th percentile | largest error (run) | largest residual | "
          "sub-steps per period |")
    print("|---|---|---|---|---|---|")
    for label in settings:
        e = np.array([x for x, _ in errors[label]])
        worst = max(errors[label], key=lambda x: abs(x[0]))
        print(f"| {label} | {np.mean(np.abs(e)):.3f} % | {np.percentile(np.abs(e), 95):.3f} % | "
              f"{worst[0]:+.3f} % ({worst[1]}) | {max(residuals[label]):.1e} | {np.mean(steps[label]):.1f} |")


def main() -> None:
    """Print the convergence tables."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--target-kmh", type=float, default=60.0)
    ap.add_argument("--broad", type=int, default=0, metavar="N", help="part 2 with N random scenarios (0: no part 2)")
    ap.add_argument("--seed", type=int, default=11, help="seed of part 2's random scenarios")
    args = ap.parse_args()
    paper_table(args.target_kmh)
    if args.broad:
        broad_table(args.broad, args.seed)


if __name__ == "__main__":
    main()
