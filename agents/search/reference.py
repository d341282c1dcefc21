"""The reference: per scenario, the fastest command sequence found, never slower than any registered policy.

A policy's run is a sequence of commands, one ``[gear, lock-up, throttle]`` per 0.1 s control period,
and the simulator is deterministic: replayed open-loop, the sequence gives the run's time to the bit
(``tcenv.sim.run.replay``). So the reference starts from the runs of every registered policy on the
scenario (the oracle, the learnt ones and the rule-based ones, under the same rules and numerics)
and keeps the fastest two distinct runs; each is then improved by a local search over the sequence
itself, and the faster result is the reference:

- every change of a command (an upshift, a lock-up engagement or release, a throttle step) moved
  earlier or later by 1 to ``max_shift`` periods;
- the lock-up clutch engaged, or released, from any of the last ``finish_periods`` periods before
  the target to the end (the finish-line engagement, whose engine inertia carries the vehicle over
  the line, that the oracle's schedules cannot express);
- a gear skipped (a change to gear g made straight to g + 1).

Each round evaluates every candidate of every scenario in one batched simulator run and keeps each
scenario's best if it is faster; a scenario whose round finds nothing faster is done. The result is
never slower than its seeds, so than every registered policy that could run (0 slack by construction;
a batch-dependent policy may act differently in another batch: PPO's inference may round differently,
the random policy draws from one generator for its batch; hence the benchmark's 0.01 % tolerance).
Results are cached like the oracle's (``$TCENV_CACHE_DIR/reference``), keyed by the preset, scenario,
rules, numerics, settings and every seed's fingerprint (a retrained model is a new key).
"""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from agents.base import Policy
from agents.registry import POLICIES, MissingExtraError, make_policy
from agents.search.oracle import cache_dir, cache_key, write_cache_file
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.scenario import Scenario
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.params import Protections
from tcenv.sim.run import accelerate, replay
from tcenv.sim.simulator import Readout, Simulator

#: the search's version, part of the cache key: bumped when the search or the simulator's numerics change
SEARCH_VERSION = "1"
CONTROL_PERIOD_S = 0.1
#: registered policies that are not seeds: the reference itself
NOT_SEEDS = frozenset({"reference"})


@dataclasses.dataclass
class ReferenceResult:
    """The reference's sequence for one scenario, as cached.

    Attributes:
        time_s: its time to the target speed (s), None where no seed reached it.
        commands: ``[gear, lock-up, throttle]`` per control period up to the target.
        seeds: each seed policy's time (s, None where not reached), by name.
        start: the seed whose search gave the result.
        rounds, evaluations: local-search rounds and simulated candidates.
    """

    time_s: float | None
    commands: list[list[float]]
    seeds: dict[str, float | None]
    start: str
    rounds: int
    evaluations: int


def seed_names() -> list[str]:
    """The registered policies whose runs seed the reference."""
    return [name for name in POLICIES if name not in NOT_SEEDS]


def _key_of(change: np.ndarray) -> bytes:
    return np.ascontiguousarray(change).tobytes()


def candidates(cmds: np.ndarray, end: int, max_shift: int = 3, finish_periods: int = 25) -> list[np.ndarray]:
    """The local search's neighbours of a command sequence (T, 3) whose run reached its target in period ``end``."""
    out: dict[bytes, np.ndarray] = {}
    t_len = cmds.shape[0]

    def add(c: np.ndarray) -> None:
        k = _key_of(c)
        if k not in out and not np.array_equal(c, cmds):
            out[k] = c

    for ch in range(3):
        col = cmds[:, ch]
        for j in np.nonzero(col[1:] != col[:-1])[0] + 1:
            for d in range(1, max_shift + 1):
                earlier = cmds.copy()
                earlier[max(j - d, 0):j, ch] = col[j]
                add(earlier)
                later = cmds.copy()
                later[j:min(j + d, t_len), ch] = col[j - 1]
                add(later)
            if ch == 0 and col[j] > col[j - 1] and col[j] < N_GEARS:  # a gear skipped
                skip = cmds.copy()
                other = np.nonzero(col[j:] != col[j])[0]
                skip[j:j + (int(other[0]) if other.size else t_len - j), 0] = col[j] + 1
                add(skip)
    for k in range(max(0, end - finish_periods), min(end + 1, t_len)):
        for lock in (1.0, 0.0):
            c = cmds.copy()
            c[k:, 1] = lock
            add(c)
    return list(out.values())


class ReferencePolicy(Policy):
    """Replays each scenario's reference sequence (see the module docstring).

    Args:
        seeds: names of registered policies to seed with (default: every registered one but ``NOT_SEEDS``).
        max_rounds: local-search rounds at most.
        max_shift, finish_periods: the neighbourhood (see ``candidates``).
        starts: the fastest distinct seed runs of each scenario searched from, each on its own.
        use_cache: read and write the JSON cache.
        progress: a line per round on stderr (default: when stderr is a terminal).
    """

    name = "reference"
    # each vehicle replays its own scenario's sequence, but the sequences come from batch-dependent seeds (PPO,
    # random): a distributed benchmark runs the suite in one task, as the local one does
    batch_invariant = False

    def __init__(self, seeds: Sequence[str] | None = None, max_rounds: int = 30, max_shift: int = 3,
                 finish_periods: int = 25, starts: int = 2, use_cache: bool = True,
                 progress: bool | None = None) -> None:
        self.seeds = list(seed_names() if seeds is None else seeds)
        unknown = [s for s in self.seeds if s not in POLICIES or s in NOT_SEEDS]
        if unknown:
            raise ValueError(f"seeds {unknown} are not allowed: allowed registered policies but {sorted(NOT_SEEDS)}")
        self.max_rounds = max_rounds
        self.max_shift = max_shift
        self.finish_periods = finish_periods
        self.starts = starts
        self.use_cache = use_cache
        self.progress = sys.stderr.isatty() if progress is None else progress
        self.results: list[ReferenceResult] = []
        self._commands = np.zeros((1, 0, 3))
        self._files: dict[str, str] = {}

    def settings(self) -> dict[str, Any]:
        return {"max_rounds": self.max_rounds, "max_shift": self.max_shift, "finish_periods": self.finish_periods,
                "starts": self.starts, "control_period_s": CONTROL_PERIOD_S}

    # --- as a policy ------------------------------------------------------------------------------

    def reset(self, sim: Simulator) -> None:
        self.results = self.solve_many(sim.config, list(sim.scenarios), sim.substep_s, sim.protections,
                                       sim.integrator)
        t_max = max(len(r.commands) for r in self.results)
        cmds = np.zeros((t_max, len(self.results), 3))
        for k, r in enumerate(self.results):
            c = np.asarray(r.commands, dtype=float).reshape(-1, 3)
            cmds[:len(c), k] = c
            cmds[len(c):, k] = c[-1]
        self._commands = cmds

    def act(self, readout: Readout) -> np.ndarray:
        period = np.rint(readout.time / CONTROL_PERIOD_S).astype(int)
        period = np.minimum(period, self._commands.shape[0] - 1)
        return self._commands[period, np.arange(readout.time.size)]

    def cache_files(self) -> dict[str, str]:
        """The reference's cache files of the last ``solve_many``, and those its seeds computed (the oracle's)."""
        return dict(self._files)

    # --- the search -------------------------------------------------------------------------------

    def _seed_policies(self, config: DrivelineConfig, protections: Protections) -> dict[str, Policy]:
        made = {}
        for name in self.seeds:
            try:
                pol = make_policy(name)
            except MissingExtraError:
                continue  # e.g. the learnt policies without the training extra: not seeds here
            if pol.incompatibility(config, protections) is None:
                made[name] = pol
        return made

    def _key(self, config: DrivelineConfig, scenario: Scenario, substep_s: float, protections: Protections,
             integrator: str, fingerprints: dict[str, str]) -> str:
        key = {"preset": config.to_mapping(), "scenario": scenario.to_mapping(), "substep_s": substep_s,
               "protections": protections, "integrator": integrator, "settings": self.settings(),
               "seeds": fingerprints, "version": SEARCH_VERSION}
        return cache_key(key)

    def solve_many(self, config: DrivelineConfig, scenarios: Sequence[Scenario], substep_s: float = 0.005,
                   protections: Protections = False, integrator: str = "fixed") -> list[ReferenceResult]:
        """The reference of every scenario (from the cache where there), the searches run side by side."""
        seeds = self._seed_policies(config, protections)
        fingerprints = {name: pol.fingerprint() for name, pol in seeds.items()}
        keys = [self._key(config, sc, substep_s, protections, integrator, fingerprints) for sc in scenarios]
        paths = [cache_dir() / "reference" / f"{key}.json" for key in keys]
        results: list[ReferenceResult | None] = [
            ReferenceResult(**json.loads(p.read_text())) if self.use_cache and p.is_file() else None for p in paths]
        todo = [i for i, r in enumerate(results) if r is None]
        seed_files: dict[str, str] = {}
        if todo:
            solved = self._search([scenarios[i] for i in todo], seeds, config, substep_s, protections, integrator)
            for pol in seeds.values():  # the oracle's, say: a distributed benchmark writes them where it gathers
                seed_files.update(pol.cache_files())
            for i, res in zip(todo, solved, strict=True):
                results[i] = res
        done = [r for r in results if r is not None]
        texts = [json.dumps(dataclasses.asdict(r)) for r in done]
        if self.use_cache:
            for i in todo:
                write_cache_file(paths[i], texts[i])
        self._files = {**seed_files, **{f"reference/{p.name}": text for p, text in zip(paths, texts, strict=True)}}
        return done

    def _search(self, scenarios: list[Scenario], seeds: dict[str, Policy], config: DrivelineConfig,
                substep_s: float, protections: Protections, integrator: str) -> list[ReferenceResult]:
        if not seeds:
            raise ValueError("the reference needs a seed policy that can drive this vehicle under these rules")
        n = len(scenarios)
        limits = np.array([sc.time_limit_s for sc in scenarios])
        seed_times: list[dict[str, float | None]] = [{} for _ in scenarios]
        runs: list[list[tuple[float, str, np.ndarray]]] = [[] for _ in scenarios]  # (time, seed, commands)
        # where no seed reaches the target: the run that got fastest, replayed as it is (not searched)
        fallback_speed = np.full(n, -np.inf)
        fallback_name = [""] * n
        fallback_cmds: list[np.ndarray] = [np.zeros((0, 3))] * n
        for name, pol in seeds.items():
            res = accelerate(pol, scenarios, preset=config, substep_s=substep_s, protections=protections,
                             integrator=integrator)
            for k in range(n):
                t = float(res.target_time[k])
                seed_times[k][name] = t if np.isfinite(t) else None
                cmds_k = res.commands[:max(int(res.end_index[k]), 1), k, :].copy()
                if np.isfinite(t):
                    runs[k].append((t, name, cmds_k))
                v_end = float(res.trace["speed"][res.end_index[k], k])
                if v_end > fallback_speed[k]:
                    fallback_speed[k], fallback_name[k], fallback_cmds[k] = v_end, name, cmds_k
        # search units: each scenario's fastest `starts` distinct seed runs, each searched on its own
        unit_k: list[int] = []
        unit_time: list[float] = []
        unit_name: list[str] = []
        unit_cmds: list[np.ndarray] = []
        for k in range(n):
            kept: list[np.ndarray] = []
            for t, name, cmds in sorted(runs[k], key=lambda r: r[0]):
                if len(kept) == self.starts:
                    break
                if any(c.shape == cmds.shape and np.array_equal(c, cmds) for c in kept):
                    continue
                kept.append(cmds)
                unit_k.append(k)
                unit_time.append(t)
                unit_name.append(name)
                unit_cmds.append(cmds)
        evaluations = [0] * n
        rounds = [0] * n
        active = list(range(len(unit_k)))
        sims: dict[int, Simulator] = {}
        for rnd in range(self.max_rounds):
            if not active:
                break
            batch_u, batch_c = [], []
            for u in active:
                # room after the target for moves that make the run slower than the best: padded with its last row
                base = np.vstack([unit_cmds[u], np.repeat(unit_cmds[u][-1:], 5, axis=0)])
                cands = candidates(base, len(unit_cmds[u]) - 1, self.max_shift, self.finish_periods)
                batch_u += [u] * len(cands)
                batch_c += cands
            if not batch_c:
                break
            m = len(batch_c)
            t_len = max(len(c) for c in batch_c)
            cmds = np.empty((t_len, m, 3))
            for j, c in enumerate(batch_c):
                cmds[:len(c), j] = c
                cmds[len(c):, j] = c[-1]
            if m not in sims:
                sims[m] = Simulator(config, n=m, substep_s=substep_s, protections=protections, integrator=integrator)
            us = np.array(batch_u)
            ks = np.array([unit_k[u] for u in batch_u])
            best_of = np.array([unit_time[u] for u in batch_u])
            # a candidate slower than its unit's best is of no use: its run stops just after that time
            times, _ = replay(sims[m], [scenarios[k] for k in ks], cmds, CONTROL_PERIOD_S,
                              np.minimum(limits[ks], best_of + CONTROL_PERIOD_S))
            still = []
            for u in active:
                idx = np.nonzero(us == u)[0]
                evaluations[unit_k[u]] += idx.size
                found = np.where(np.isfinite(times[idx]), times[idx], np.inf)
                j = int(np.argmin(found))
                if found[j] < unit_time[u] - 1e-9:
                    unit_time[u] = float(found[j])
                    unit_cmds[u] = batch_c[int(idx[j])][:int(np.ceil(unit_time[u] / CONTROL_PERIOD_S - 1e-9))]
                    still.append(u)
            for k in {unit_k[u] for u in active}:
                rounds[k] += 1
            if self.progress:
                print(f"reference: round {rnd + 1}, {m} candidates, {len(still)} of {len(unit_k)} searches improved",
                      file=sys.stderr)
            active = still
        best_time = np.full(n, np.inf)
        best_cmds, best_name = list(fallback_cmds), list(fallback_name)
        for u, k in enumerate(unit_k):
            if unit_time[u] < best_time[k]:
                best_time[k], best_cmds[k], best_name[k] = unit_time[u], unit_cmds[u], unit_name[u]
        return [ReferenceResult(float(best_time[k]) if np.isfinite(best_time[k]) else None,
                                best_cmds[k].tolist(), seed_times[k], best_name[k], rounds[k], evaluations[k])
                for k in range(n)]
