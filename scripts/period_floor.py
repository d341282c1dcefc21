"""What a longer control period costs at best: the fastest runs found when each command is held for B periods.

v3 and later decide every 0.5 s (the command still goes to the simulator every 0.1 s). A policy of that
period can only change its command at a multiple of 0.5 s, so part of any gap to the oracle (whose
schedules act at 0.1 s) may be the period's, not the learner's. This script measures that part from above:
per scenario it takes the reference's command sequence (``agents.search.reference``: 0.1 s, the fastest
found), holds it in blocks of ``B`` periods (each block takes the command at its first or at its last
period, both tried), and improves the blocked sequence by the reference's own local search
(``candidates``: each change moved by 1-2 blocks, the lock-up closed or opened from one of the last blocks,
a gear skipped) until a round finds nothing faster. The result is a sequence a policy of period
``B * 0.1 s`` could drive, so its gap to the oracle bounds that period's floor from above.

    python scripts/period_floor.py --suites default,heldout --blocks 5,2      # 0.5 s and 0.2 s
    python scripts/period_floor.py --preset fmtv --blocks 5

Under the benchmark's rules with ``--protections`` (v1's), the fixed 5 ms integration; gaps to the oracle
both ways (the gap of the mean time, the mean per-scenario gap).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

from agents.gaps import gap_of_mean_time_pct, mean_scenario_gap_pct
from agents.search.oracle import OraclePolicy
from agents.search.reference import CONTROL_PERIOD_S, ReferencePolicy, candidates
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.presets import load_preset
from tcenv.config.scenario import Scenario
from tcenv.config.suites import load_suite
from tcenv.sim.run import replay
from tcenv.sim.simulator import Simulator

BATCH = 64  # candidates replayed per simulator call
SUBSTEP_S = 0.005  # the benchmark's fixed integration step (s)


def blocked_starts(commands: np.ndarray, block: int) -> list[np.ndarray]:
    """The sequence ``(T, 3)`` held in blocks of ``block`` periods: each block's first command, and each block's last.

    Returned per block (``(ceil(T / block) + 2, 3)``: two blocks of the last command added for room).
    """
    n = -(-len(commands) // block) + 2
    padded = np.vstack([commands, np.repeat(commands[-1:], n * block - len(commands), axis=0)])
    return [padded[::block][:n], padded[block - 1::block][:n]]


def expand(blocks: np.ndarray, block: int) -> np.ndarray:
    """Per-block commands ``(n, 3)`` as per-period ones ``(n * block, 3)``: what a policy of that period commands."""
    return np.repeat(blocks, block, axis=0)


def block_search(sim: Simulator, scenario: Scenario, starts: Sequence[np.ndarray], block: int,
                 max_rounds: int = 40) -> float:
    """The fastest time (s) found over blocked sequences from ``starts`` (inf where none reaches the target)."""
    best_t, best = np.inf, None
    pool = list(starts)
    for _ in range(max_rounds):
        improved = False
        for i in range(0, len(pool), BATCH):
            chunk = pool[i:i + BATCH]
            length = max(len(c) for c in chunk) * block
            cmds = np.empty((length, BATCH, 3))
            for j in range(BATCH):
                e = expand(chunk[min(j, len(chunk) - 1)], block)
                cmds[:len(e), j], cmds[len(e):, j] = e, e[-1]
            t, _ = replay(sim, [scenario] * BATCH, cmds, CONTROL_PERIOD_S)
            t = t[:len(chunk)]
            if np.any(np.isfinite(t)) and np.nanmin(t) < best_t - 1e-9:
                j = int(np.nanargmin(t))
                best_t, best, improved = float(t[j]), chunk[j], True
        if not improved or best is None:
            break
        end = int(np.ceil(best_t / (CONTROL_PERIOD_S * block)))
        pool = candidates(best, min(end, len(best) - 1), max_shift=2, finish_periods=6)
    return best_t


def floor_rows(config: DrivelineConfig, scenarios: list[Scenario], blocks: Sequence[int]) -> dict[str, np.ndarray]:
    """Per scenario the oracle's, the reference's and each block size's best time (s)."""
    ref = ReferencePolicy().solve_many(config, scenarios, SUBSTEP_S, True, "fixed")
    orc = OraclePolicy().solve_many(config, scenarios, SUBSTEP_S, True, "fixed")
    out = {"oracle": np.array([np.nan if o.time_s is None else o.time_s for o in orc], dtype=float),
           "reference": np.array([np.nan if r.time_s is None else r.time_s for r in ref], dtype=float)}
    sim = Simulator(config, n=BATCH, substep_s=SUBSTEP_S, protections=True, integrator="fixed")
    for b in blocks:
        out[f"block {b}"] = np.array([
            block_search(sim, sc, blocked_starts(np.asarray(r.commands, dtype=float).reshape(-1, 3), b), b)
            for sc, r in zip(scenarios, ref, strict=True)])
    return out


def main() -> None:  # noqa: D103
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", default="paper-14t")
    ap.add_argument("--suites", default="default,heldout")
    ap.add_argument("--blocks", default="5,2", help="block sizes in 0.1 s periods (5: v3's 0.5 s)")
    args = ap.parse_args()
    blocks = [int(b) for b in args.blocks.split(",")]
    config = load_preset(args.preset)
    for suite in args.suites.split(","):
        scenarios = list(load_suite(suite).scenarios)
        rows = floor_rows(config, scenarios, blocks)
        oracle = rows["oracle"]
        print(f"\n{suite} on {args.preset}, v1's rules: gap to the oracle (gap of the mean time / mean per-scenario "
              "gap)\n\n| sequence | gap to oracle |\n|---|---|")
        for name, t in rows.items():
            if name != "oracle":
                print(f"| {name} ({CONTROL_PERIOD_S * int(name.split()[1]):.1f} s) " if name.startswith("block")
                      else f"| {name} (0.1 s) ", end="")
                print(f"| {gap_of_mean_time_pct(t, oracle):+.2f} % / {mean_scenario_gap_pct(t, oracle):+.2f} % |")
        names = [n for n in rows if n != "oracle"]
        print("\n| scenario | oracle s | " + " | ".join(f"{n} s" for n in names) + " |\n|---|---|"
              + "---|" * len(names))
        for k, sc in enumerate(scenarios):
            print(f"| {sc.name} | {oracle[k]:.2f} | " + " | ".join(f"{rows[n][k]:.2f}" for n in names) + " |")


if __name__ == "__main__":
    main()
