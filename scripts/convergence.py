"""Fixed-step error of the simulator against the scipy reference integrator, per sub-step size.

    python scripts/convergence.py [--target-kmh 60]

Runs the paper's shift sequence once at the default sub-step (5 ms) to get a command history, replays
exactly those commands open-loop with sub-steps of 10, 5, 2.5 and 1 ms, and integrates the same
commands with scipy's DOP853 (rtol 1e-9, exact stick/slip, breakaway and ramp events). Prints the time
to the target speed of each and its error against the reference, as a Markdown table.
"""

from __future__ import annotations

import argparse

import numpy as np

from agents.baselines.paper import PaperPolicy
from tcenv.config.scenario import Scenario
from tcenv.sim.reference import reference_run
from tcenv.sim.run import accelerate
from tcenv.sim.simulator import Readout

SUBSTEPS_S = (0.01, 0.005, 0.0025, 0.001)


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


def main() -> None:
    """Print the convergence table."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--target-kmh", type=float, default=60.0)
    args = ap.parse_args()
    scenario = Scenario(target_speed_kmh=args.target_kmh)
    commands = accelerate(PaperPolicy(), scenario).commands[:, 0, :]
    ref = reference_run("paper-14t", scenario, commands)
    print(f"Paper sequence, 0-{args.target_kmh:.0f} km/h on level road; reference (DOP853, rtol 1e-9): "
          f"{ref.target_time:.4f} s\n")
    print("| sub-step | time to target s | error vs reference |")
    print("|---|---|---|")
    for h in SUBSTEPS_S:
        t = float(accelerate(Replay(commands), scenario, substep_s=h).target_time[0])
        print(f"| {h * 1e3:g} ms | {t:.4f} | {100 * (t / ref.target_time - 1):+.4f} % |")


if __name__ == "__main__":
    main()
