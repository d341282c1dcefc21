"""What a longer control period costs at best: the fastest runs found when each command is held for B periods.

v3 and later decide every 0.5 s (the command still goes to the simulator every 0.1 s). A policy of that
period can only change its command at a multiple of 0.5 s, so part of any gap to the oracle (whose
schedules act at 0.1 s) may be the period's, not the learner's. This script measures that part from above:
per scenario it takes the reference's command sequence (``agents.search.reference``: 0.1 s, the fastest
found), holds it in blocks of ``B`` periods (each block takes the command at its first or at its last
period, both tried), and improves the blocked sequence by the reference's own local search
(``candidates``: each change moved by 1-2 blocks, the lock-up closed or opened from one of the last blocks,
a gear skipped) until a round finds nothing faster. The result is a sequence a policy of period
``B * 0.1 s`` could drive, so its gap to the oracle bounds that period's floor from above. The oracle's
run is blocked and searched the same way, and the faster of the two kept: a reference that toggles gears
the protections refuse (as on vi-heavy's flat-0-10) reaches no target once blocked.

    python scripts/period_floor.py --suites default,heldout --blocks 5,2      # 0.5 s and 0.2 s
    python scripts/period_floor.py --preset fmtv --blocks 5
    python scripts/period_floor.py --vehicle-set haulers --suites hauler --blocks 5   # a set's members, each
    python scripts/period_floor.py --blocks 5 --engage-offsets   # ... and the lock-up engaged inside a block
    python scripts/period_floor.py --blocks 5 --engage-offsets --offsets-s 0.3   # ... at 0.3 s only

``--engage-offsets``: each block size's best sequence again with its lock-up engagements moved inside their
blocks (``EnvConfig.lockup_engage_offsets_s`` at every 0.1 s: an engagement at a block's start delayed by
1 to B-1 periods, or brought forward into the block before), each move kept where it is faster, until
none is; gears and throttle stay blocked (``--offsets-s``: only those offsets, in either direction). A
sequence a policy of that period with engage offsets could drive, so an upper bound of what the offsets leave.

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
from tcenv.analysis.vehicle_draw import vehicle_set_members
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.presets import load_preset
from tcenv.config.scenario import Scenario
from tcenv.config.suites import load_suite
from tcenv.config.vehicle_sets import load_vehicle_set
from tcenv.sim.run import accelerate, replay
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


def replay_each(sim: Simulator, scenario: Scenario, sequences: Sequence[np.ndarray]) -> np.ndarray:
    """Times (s; NaN where unreached) of per-period sequences ``(T_i, 3)``, each from the scenario's start."""
    times = []
    for i in range(0, len(sequences), BATCH):
        chunk = sequences[i:i + BATCH]
        cmds = np.empty((max(len(c) for c in chunk), BATCH, 3))
        for j in range(BATCH):
            c = chunk[min(j, len(chunk) - 1)]
            cmds[:len(c), j], cmds[len(c):, j] = c, c[-1]
        t, _ = replay(sim, [scenario] * BATCH, cmds, CONTROL_PERIOD_S)
        times.append(t[:len(chunk)])
    return np.concatenate(times)


def block_search(sim: Simulator, scenario: Scenario, starts: Sequence[np.ndarray], block: int,
                 max_rounds: int = 40) -> tuple[float, np.ndarray | None]:
    """The fastest time (s) found over blocked sequences from ``starts`` (inf where none reaches the target).

    And that sequence's per-block commands (None where none reaches it).
    """
    best_t, best = np.inf, None
    pool = list(starts)
    for _ in range(max_rounds):
        t = replay_each(sim, scenario, [expand(p, block) for p in pool])
        improved = bool(np.any(np.isfinite(t))) and float(np.nanmin(t)) < best_t - 1e-9
        if improved:
            j = int(np.nanargmin(t))
            best_t, best = float(t[j]), pool[j]
        if not improved or best is None:
            break
        end = int(np.ceil(best_t / (CONTROL_PERIOD_S * block)))
        pool = candidates(best, min(end, len(best) - 1), max_shift=2, finish_periods=6)
    return best_t, best


def fastest_blocked(sim: Simulator, scenario: Scenario, sequences: Sequence[np.ndarray],
                    block: int) -> tuple[float, np.ndarray | None]:
    """``block_search`` from each per-period sequence's blocked starts on its own; the fastest result.

    Each search on its own, so that the first sequence's result is always one of those compared (a second
    start can only make the floor faster), and a sequence that reaches no target once blocked hides nothing.
    """
    return min((block_search(sim, scenario, blocked_starts(c, block), block) for c in sequences),
               key=lambda found: found[0])


def engage_offset_search(sim: Simulator, scenario: Scenario, blocks: np.ndarray, block: int,
                         max_rounds: int = 3, delays: Sequence[int] | None = None) -> float:
    """The fastest time (s) of the blocked sequence ``blocks`` with its lock-up engagements moved inside blocks.

    An engagement at a block's start (the lock-up column going 0 -> 1) is delayed by 1 to ``block - 1``
    periods, or started that many periods into the block before; gears and throttle stay as they are.
    ``delays``: only these numbers of periods (default 1 to ``block - 1``).
    """
    best = expand(blocks, block)
    best_t = float(replay_each(sim, scenario, [best])[0])
    for _ in range(max_rounds):
        improved = False
        lockup = best[:, 1]
        edges = [k for k in range(block, len(best), block) if lockup[k] == 1 and lockup[k - 1] == 0]
        for k in edges:
            moved = []
            for d in (range(1, block) if delays is None else delays):
                later = best.copy()
                later[k:k + d, 1] = 0.0
                earlier = best.copy()
                earlier[k - block + d:k, 1] = 1.0
                moved += [later, earlier]
            t = replay_each(sim, scenario, moved)
            if np.any(np.isfinite(t)) and float(np.nanmin(t)) < best_t - 1e-9:
                j = int(np.nanargmin(t))
                best_t, best, improved = float(t[j]), moved[j], True
        if not improved:
            break
    return best_t


def floor_rows(config: DrivelineConfig, scenarios: list[Scenario], blocks: Sequence[int],
               engage_offsets: bool = False, delays: Sequence[int] | None = None) -> dict[str, np.ndarray]:
    """Per scenario the oracle's, the reference's and each block size's best time (s).

    ``engage_offsets``: also each block size's with the lock-up engaged inside blocks (``engage_offset_search``,
    with its ``delays``).
    """
    ref = ReferencePolicy().solve_many(config, scenarios, SUBSTEP_S, True, "fixed")
    orc = OraclePolicy().solve_many(config, scenarios, SUBSTEP_S, True, "fixed")
    out = {"oracle": np.array([np.nan if o.time_s is None else o.time_s for o in orc], dtype=float),
           "reference": np.array([np.nan if r.time_s is None else r.time_s for r in ref], dtype=float)}
    run = accelerate(OraclePolicy(), scenarios, config, substep_s=SUBSTEP_S, protections=True)
    oracle_commands = [run.commands[:max(int(run.end_index[k]), 1), k] for k in range(len(scenarios))]
    sim = Simulator(config, n=BATCH, substep_s=SUBSTEP_S, protections=True, integrator="fixed")
    for b in blocks:
        found = [fastest_blocked(sim, sc, [np.asarray(r.commands, dtype=float).reshape(-1, 3), oc], b)
                 for sc, r, oc in zip(scenarios, ref, oracle_commands, strict=True)]
        out[f"block {b}"] = np.array([t for t, _ in found])
        if engage_offsets:
            out[f"block {b} offsets"] = np.array([
                t if seq is None else min(t, engage_offset_search(sim, sc, seq, b, delays=delays))
                for sc, (t, seq) in zip(scenarios, found, strict=True)])
    return out


def vehicles_of(preset: str, vehicle_set: str | None) -> list[tuple[str, DrivelineConfig]]:
    """``[(label, vehicle)]``: the preset, or the members of ``vehicle_set`` drawn around it (their names)."""
    centre = load_preset(preset)
    if vehicle_set is None:
        return [(preset, centre)]
    return [(d.config.name, d.config) for d in vehicle_set_members(load_vehicle_set(vehicle_set), centre)]


def main() -> None:  # noqa: D103
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", default="paper-14t")
    ap.add_argument("--vehicle-set", default=None,
                    help="the members of this vehicle set around --preset, each on the suites, in place of the preset")
    ap.add_argument("--suites", default="default,heldout")
    ap.add_argument("--blocks", default="5,2", help="block sizes in 0.1 s periods (5: v3's 0.5 s)")
    ap.add_argument("--engage-offsets", action="store_true",
                    help="also each block size with the lock-up engaged inside its blocks (0.1 s offsets)")
    ap.add_argument("--offsets-s", default=None, metavar="S1,S2",
                    help="with --engage-offsets: only these offsets (s, multiples of 0.1; default: all in a block)")
    args = ap.parse_args()
    delays = None if args.offsets_s is None else [round(float(t) / CONTROL_PERIOD_S)
                                                  for t in args.offsets_s.split(",")]
    blocks = [int(b) for b in args.blocks.split(",")]
    vehicles = vehicles_of(args.preset, args.vehicle_set)
    where = args.preset if args.vehicle_set is None else f"{args.vehicle_set} ({len(vehicles)} around {args.preset})"
    for suite in args.suites.split(","):
        scenarios = list(load_suite(suite).scenarios)
        per_vehicle = [floor_rows(config, scenarios, blocks, args.engage_offsets, delays) for _, config in vehicles]
        rows = {name: np.concatenate([r[name] for r in per_vehicle]) for name in per_vehicle[0]}
        labels = [sc.name if len(vehicles) == 1 else f"{label}/{sc.name}" for label, _ in vehicles for sc in scenarios]
        # a scenario the oracle does not reach has no gap to it: left out of both figures, and counted
        reached = np.isfinite(rows["oracle"])
        oracle = rows["oracle"][reached]
        left_out = f"; {int(np.sum(~reached))} the oracle does not reach left out" if not reached.all() else ""
        print(f"\n{suite} on {where}, v1's rules: gap to the oracle (gap of the mean time / mean per-scenario "
              f"gap{left_out})\n\n| sequence | gap to oracle |\n|---|---|")
        for name, t in rows.items():
            if name != "oracle":
                if name.startswith("block"):
                    offsets = ", lock-up engaged at 0.1 s" if name.endswith("offsets") else ""
                    print(f"| {name} ({CONTROL_PERIOD_S * int(name.split()[1]):.1f} s{offsets}) ", end="")
                else:
                    print(f"| {name} (0.1 s) ", end="")
                print(f"| {gap_of_mean_time_pct(t[reached], oracle):+.2f} % / "
                      f"{mean_scenario_gap_pct(t[reached], oracle):+.2f} % |")
        names = [n for n in rows if n != "oracle"]
        print("\n| scenario | oracle s | " + " | ".join(f"{n} s" for n in names) + " |\n|---|---|"
              + "---|" * len(names))
        for k, label in enumerate(labels):
            print(f"| {label} | {rows['oracle'][k]:.2f} | " + " | ".join(f"{rows[n][k]:.2f}" for n in names) + " |")


if __name__ == "__main__":
    main()
