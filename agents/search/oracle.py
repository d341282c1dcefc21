"""The oracle: for each scenario, the best full-throttle schedule found by differential evolution.

The search space is the ``SchedulePolicy``: a lock-up speed for each gear (above the target: the
converter works in that gear), the five upshift speeds (as non-negative increments, so they never
decrease) and whether the lock-up clutch opens during shifts.
Each generation of scipy's ``differential_evolution`` (``vectorized=True``) is one batched
simulator run of the whole population. The initial population holds, besides a Latin hypercube,
the schedules of the other schedule-type policies on the scenario (their own speeds where they are
``SchedulePolicy`` objects, else read off their runs), evaluated again at the end, so the oracle is
never slower than they are; it is the limit every policy is measured against.

Results are cached per preset, scenario and search settings in ``$TCENV_CACHE_DIR`` (default
``~/.cache/tcenv``), as JSON.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import differential_evolution

from agents.base import Policy
from agents.baselines.paper import PaperPolicy
from agents.baselines.rpm_threshold import RpmThresholdPolicy
from agents.baselines.shift_map import ShiftMapPolicy
from agents.baselines.tractive_envelope import TractiveEnvelopePolicy
from agents.baselines.tractive_optimal import TractiveOptimalPolicy
from agents.schedule import SchedulePolicy
from agents.search.envelope_search import EnvelopeSearchPolicy
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.scenario import Scenario
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.params import Protections
from tcenv.sim.run import RunResult, accelerate
from tcenv.sim.simulator import Simulator
from tcenv.units import M_S_TO_KMH

N_PARAMS = 2 * N_GEARS  # a lock-up speed per gear, an increment per upshift, the release flag

#: the full-throttle schedules the oracle is seeded with (and so is never slower than): the rule-based
#: ones and the envelope search
SEED_POLICIES: tuple[Callable[[], Policy], ...] = (
    PaperPolicy, RpmThresholdPolicy, ShiftMapPolicy, TractiveOptimalPolicy, TractiveEnvelopePolicy,
    EnvelopeSearchPolicy,
)


#: the tcenv version whose simulator numerics and search produced the cached schedules: part of the cache
#: key. Bumped when either changes (not with every release: 0.5.0 to 0.7.0 changed neither, and read 0.4.0's
#: cache).
SEARCH_VERSION = "0.4.0"

#: scenarios whose searches run side by side in one batch (their populations together)
SEARCH_CHUNK = 16


def cache_dir() -> Path:
    """Directory of the oracle's JSON cache: ``$TCENV_CACHE_DIR``, default ``~/.cache/tcenv``."""
    return Path(os.environ.get("TCENV_CACHE_DIR", Path.home() / ".cache" / "tcenv"))


def cache_key(key: dict[str, Any]) -> str:
    """The file name (without ``.json``) of a cached result: the first 24 hex digits of the key's SHA-256."""
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:24]


def write_cache_file(path: Path, text: str) -> None:
    """Write one cache file atomically (a reader, or a second writer of the same result, never sees half)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def decode(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S, 12) search vectors -> lock-up speeds (S, 6), upshift speeds (S, 5), release flags (S,)."""
    x = np.atleast_2d(x)
    return x[:, 0:N_GEARS], np.cumsum(x[:, N_GEARS:2 * N_GEARS - 1], axis=1), x[:, 2 * N_GEARS - 1] > 0.5


def encode(lockup_kmh: Sequence[float], upshift_kmh: Sequence[float], release: bool, cap: float) -> np.ndarray:
    """Lock-up speeds (6,), upshift speeds (5,) (km/h, capped at ``cap``) and release flag -> a (12,) search vector."""
    ups = np.minimum(np.asarray(upshift_kmh, dtype=float), cap)
    inc = np.diff(np.concatenate([[0.0], ups]))
    lk = np.minimum(np.asarray(lockup_kmh, dtype=float), cap)
    return np.concatenate([lk, np.maximum(inc, 0.0), [1.0 if release else 0.0]])


def schedule_from_run(res: RunResult, k: int = 0) -> tuple[list[float], list[float], bool]:
    """The speeds at which a run engaged the lock-up in each gear and commanded each upshift.

    Speeds in km/h, inf where never; also whether the lock-up clutch was opened during a shift. Only
    vehicle ``k``'s own run counts (up to its ``end_index``), not what it did while others ran on.
    """
    end = int(res.end_index[k])
    v = res.trace["speed"][:end, k] * M_S_TO_KMH
    cmd = res.commands[:end, k, :]
    lockups = []
    for g in range(1, N_GEARS + 1):
        hit = np.nonzero((cmd[:, 0] == g) & (cmd[:, 1] > 0.5))[0]
        lockups.append(float(v[hit[0]]) if hit.size else float("inf"))
    ups = []
    for g in range(1, N_GEARS):
        hit = np.nonzero(cmd[:, 0] > g)[0]
        ups.append(float(v[hit[0]]) if hit.size else float("inf"))
    shifting = res.trace["shifting"][:end, k]
    locked_once = np.nonzero(cmd[:, 1] > 0.5)[0]
    released = bool(locked_once.size and np.any((cmd[locked_once[0]:, 1] < 0.5) & shifting[locked_once[0]:]))
    return lockups, list(np.maximum.accumulate(ups)), released


@dataclasses.dataclass
class OracleResult:
    """The oracle's schedule for one scenario, as cached.

    Attributes:
        time_s: its time to the target speed (s), None where not reached.
        lockup_kmh, upshift_kmh: lock-up speed per gear and upshift speeds (km/h).
        release_lockup_in_shift: whether the lock-up clutch opens during shifts.
        evaluations: simulated candidates of the search.
        seeds: time (s, None where not reached) of each seeding policy, by name.
    """

    time_s: float | None
    lockup_kmh: list[float]
    upshift_kmh: list[float]
    release_lockup_in_shift: bool
    evaluations: int
    seeds: dict[str, float | None]


class OraclePolicy(SchedulePolicy):
    """Per-scenario optimised schedules (see the module docstring).

    Args:
        popsize, maxiter, seed: differential-evolution settings (population = popsize x 12).
        seed_policies: factories of the schedule-type policies whose runs seed the population.
        use_cache: read and write the JSON cache.
        progress: a progress bar over the scenarios (default: when stderr is a terminal).
    """

    name = "oracle"

    def __init__(self, popsize: int = 8, maxiter: int = 40, seed: int = 0,
                 seed_policies: Sequence[Callable[[], Policy]] | None = None, use_cache: bool = True,
                 progress: bool | None = None) -> None:
        super().__init__(0.0, np.full(N_GEARS - 1, np.inf), False, "oracle")
        self.popsize = popsize
        self.maxiter = maxiter
        self.seed = seed
        self.use_cache = use_cache
        # a progress bar per scenario when someone watches (a terminal), none in logs and CI
        self.progress = sys.stderr.isatty() if progress is None else progress
        self.seed_policies = list(SEED_POLICIES if seed_policies is None else seed_policies)
        self.results: list[OracleResult] = []
        self._files: dict[str, str] = {}

    def settings(self) -> dict[str, Any]:
        return {"space": "per-gear lock-up", "popsize": self.popsize, "maxiter": self.maxiter, "seed": self.seed,
                "seeds": sorted(getattr(p, "name", getattr(p, "__name__", "?")) for p in self.seed_policies)}

    def reset(self, sim: Simulator) -> None:
        self.results = self.solve_many(sim.config, list(sim.scenarios), sim.substep_s, sim.protections,
                                       sim.integrator)
        self.lockup_kmh = np.array([r.lockup_kmh for r in self.results])
        self.upshift_kmh = np.array([r.upshift_kmh for r in self.results])
        self.release = np.array([r.release_lockup_in_shift for r in self.results])

    def _key(self, config: DrivelineConfig, scenario: Scenario, substep_s: float, protections: Protections = False,
             integrator: str = "fixed") -> str:
        key = {"preset": config.to_mapping(), "scenario": scenario.to_mapping(), "substep_s": substep_s,
               "protections": protections, "settings": self.settings(), "version": SEARCH_VERSION}
        if integrator != "fixed":  # the fixed integrator's keys are those of 0.12.0 and earlier (bit-equal numerics)
            key["integrator"] = integrator
        return cache_key(key)

    def solve(self, config: DrivelineConfig, scenario: Scenario, substep_s: float = 0.005,
              protections: Protections = False, integrator: str = "fixed") -> OracleResult:
        """The best schedule for one scenario (from the cache when there), under the given TCU rules."""
        return self.solve_many(config, [scenario], substep_s, protections, integrator)[0]

    def solve_many(self, config: DrivelineConfig, scenarios: Sequence[Scenario], substep_s: float = 0.005,
                   protections: Protections = False, integrator: str = "fixed") -> list[OracleResult]:
        """``solve`` for every scenario, the searches of those not cached run side by side.

        Every scenario's search is its own differential evolution, as if run alone; the seed policies run
        once on all scenarios, and each generation of every search is one batched simulator run of all
        the populations together (vehicles are independent, so the results are those of separate runs).
        """
        paths = [cache_dir() / "oracle" / f"{self._key(config, sc, substep_s, protections, integrator)}.json"
                 for sc in scenarios]
        results: list[OracleResult | None] = [
            OracleResult(**json.loads(p.read_text())) if self.use_cache and p.is_file() else None for p in paths]
        todo = [i for i, r in enumerate(results) if r is None]
        # a chunk of searches at a time: a batch holds every population of its chunk with a full trace, and
        # 200 scenarios at once took more than 22 GB (each search's result is the same either way)
        for at in range(0, len(todo), SEARCH_CHUNK):
            chunk = todo[at:at + SEARCH_CHUNK]
            solved = self._search([scenarios[i] for i in chunk], config, substep_s, protections, integrator)
            for i, res in zip(chunk, solved, strict=True):
                results[i] = res
        done = [r for r in results if r is not None]
        texts = [json.dumps(dataclasses.asdict(r), indent=2) for r in done]
        if self.use_cache:
            for i in todo:
                write_cache_file(paths[i], texts[i])
        self._files = {f"oracle/{p.name}": text for p, text in zip(paths, texts, strict=True)}
        return done

    def cache_files(self) -> dict[str, str]:
        """The cache files of the scenarios of the last ``solve_many`` (or ``reset``), searched or read."""
        return dict(self._files)

    def _seed_rows(self, scenarios: list[Scenario], config: DrivelineConfig, substep_s: float, protections: Protections,
                   integrator: str) -> tuple[list[dict[str, float | None]], list[np.ndarray]]:
        """Per scenario: each seed policy's time (s, None where not reached) and its schedule as search vectors."""
        seeds: list[dict[str, float | None]] = [{} for _ in scenarios]
        rows: list[list[np.ndarray]] = [[] for _ in scenarios]
        for make in self.seed_policies:
            pol = make()
            res = accelerate(pol, scenarios, preset=config, substep_s=substep_s, protections=protections,
                             integrator=integrator)
            for k, sc in enumerate(scenarios):
                cap = sc.target_speed_kmh + 1.0
                seeds[k][pol.name] = float(res.target_time[k]) if res.reached[k] else None
                if isinstance(pol, SchedulePolicy) and pol.lockup_kmh.shape[0] == len(scenarios):
                    # a schedule policy's own speeds: exact, where a run's would be rounded to control periods
                    rows[k].append(encode(pol.lockup_kmh[k], pol.upshift_kmh[k], bool(pol.release[k]), cap))
                else:
                    lk, ups, rel = schedule_from_run(res, k)
                    rows[k].append(encode(lk, ups, rel, cap))
        return seeds, [np.array(r) if r else np.zeros((0, N_PARAMS)) for r in rows]

    def _search(self, scenarios: list[Scenario], config: DrivelineConfig, substep_s: float, protections: Protections,
                integrator: str) -> list[OracleResult]:
        from tqdm import tqdm

        seeds, seed_rows = self._seed_rows(scenarios, config, substep_s, protections, integrator)
        trials, limits = [], []
        for sc, sd in zip(scenarios, seeds, strict=True):
            finite = [t for t in sd.values() if t is not None]
            limit = min(sc.time_limit_s, 1.5 * max(finite) + 5.0) if finite else sc.time_limit_s
            limits.append(limit)
            trials.append(sc.replace(time_limit_s=limit))
        sims: dict[int, Simulator] = {}
        # a generation of every search is started: 1 (initial population) + maxiter, + 1 (final candidates)
        bar = tqdm(total=self.maxiter + 2, desc="oracle", unit="generation", leave=False, disable=not self.progress)

        def run_batch(requests: dict[int, np.ndarray]) -> dict[int, np.ndarray]:
            """Scores of every search's population (requests: search index -> (S, 12) vectors), in one run."""
            order = sorted(requests)
            pops = [requests[i] for i in order]
            n = sum(len(p) for p in pops)
            if n not in sims:
                sims[n] = Simulator(config, n=n, substep_s=substep_s, protections=protections, integrator=integrator)
            lk, ups, rel = decode(np.vstack(pops))
            batch = [trials[i] for i in order for _ in range(len(requests[i]))]
            res = accelerate(SchedulePolicy(lk, ups, rel), batch, sim=sims[n])
            # each vehicle's speed when its own run ended (not when the batch did)
            v_end = res.trace["speed"][res.end_index, np.arange(n)] * M_S_TO_KMH
            out, at = {}, 0
            for i, p in zip(order, pops, strict=True):
                sl = slice(at, at + len(p))
                # not reached: the limit plus the speed still missing, so that the search sees the way
                gap = np.maximum(scenarios[i].target_speed_kmh - v_end[sl], 0.0) / M_S_TO_KMH
                out[i] = np.where(res.reached[sl], res.target_time[sl], limits[i] + gap)
                at += len(p)
            if 0 in requests:
                bar.update(1)
            return out

        lockstep = _Lockstep(len(scenarios), run_batch)
        evaluations = [0] * len(scenarios)
        results: list[OracleResult | None] = [None] * len(scenarios)

        def search(i: int) -> None:
            def objective(x: np.ndarray) -> np.ndarray:
                pop = np.asarray(x).T  # scipy hands (N, S)
                evaluations[i] += pop.shape[0]
                return lockstep.evaluate(i, pop)

            try:
                results[i] = self._one_search(i, scenarios[i], seeds[i], seed_rows[i], limits[i], objective,
                                              evaluations)
            finally:
                lockstep.leave(i)

        threads = [threading.Thread(target=search, args=(i,), name=f"oracle-{i}") for i in range(len(scenarios))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        bar.close()
        lockstep.raise_error()
        return [r for r in results if r is not None]

    def _one_search(self, i: int, scenario: Scenario, seeds: dict[str, float | None], seeds_arr: np.ndarray,
                    limit: float, objective: Callable[[np.ndarray], np.ndarray], evaluations: list[int]
                    ) -> OracleResult:
        """One scenario's differential evolution, seeded with the seed policies' schedules."""
        cap = scenario.target_speed_kmh + 1.0
        bounds = [(0.0, cap)] * N_GEARS + [(1.0, cap)] + [(0.0, cap)] * (N_GEARS - 2) + [(0.0, 1.0)]
        rng = np.random.default_rng(self.seed)
        size = self.popsize * N_PARAMS
        lo = np.array([b[0] for b in bounds])
        hi = np.array([b[1] for b in bounds])
        init = lo + rng.random((size, N_PARAMS)) * (hi - lo)
        seeds_arr = np.clip(seeds_arr, lo, hi)
        init[: len(seeds_arr)] = seeds_arr
        de = differential_evolution(objective, bounds, init=init, maxiter=self.maxiter, seed=self.seed, polish=False,
                                    vectorized=True, updating="deferred", tol=0.0, atol=0.0)
        # the seeds themselves, evaluated on the same footing
        candidates = np.vstack([de.x[None, :], seeds_arr]) if len(seeds_arr) else de.x[None, :]
        scores = objective(candidates.T)
        best = int(np.argmin(scores))
        best_lk, best_ups, best_rel = decode(candidates[best])
        ok = scores[best] < limit
        return OracleResult(float(scores[best]) if ok else None, [float(x) for x in best_lk[0]],
                            [float(u) for u in best_ups[0]], bool(best_rel[0]), evaluations[i], seeds)


class _Lockstep:
    """Gathers one population from every running search, scores them all in one batched run, hands back each.

    The searches run in threads only to be written as ordinary scipy calls; one thread at a time simulates
    (the last to submit), the others wait. A search that ends leaves, so the rest are not kept waiting.
    """

    def __init__(self, n: int, run_batch: Callable[[dict[int, np.ndarray]], dict[int, np.ndarray]]) -> None:
        self._cond = threading.Condition()
        self._active = set(range(n))
        self._pending: dict[int, np.ndarray] = {}
        self._done: dict[int, np.ndarray] = {}
        self._run = run_batch
        self._error: BaseException | None = None

    def _run_if_complete(self) -> None:
        if self._pending and set(self._pending) >= self._active:
            batch, self._pending = self._pending, {}
            try:
                self._done.update(self._run(batch))
            except BaseException as exc:  # handed to every waiting search, and re-raised by the caller
                self._error = exc
            self._cond.notify_all()

    def evaluate(self, i: int, pop: np.ndarray) -> np.ndarray:
        with self._cond:
            self._pending[i] = pop
            self._run_if_complete()
            while i not in self._done and self._error is None:
                self._cond.wait()
            if self._error is not None:
                raise RuntimeError("the oracle's batched run failed") from self._error
            return self._done.pop(i)

    def leave(self, i: int) -> None:
        with self._cond:
            self._active.discard(i)
            self._run_if_complete()

    def raise_error(self) -> None:
        if self._error is not None:
            raise self._error
