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
from tcenv import __version__
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.scenario import Scenario
from tcenv.physics.gearbox import N_GEARS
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


def cache_dir() -> Path:
    """Directory of the oracle's JSON cache: ``$TCENV_CACHE_DIR``, default ``~/.cache/tcenv``."""
    return Path(os.environ.get("TCENV_CACHE_DIR", Path.home() / ".cache" / "tcenv"))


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

    Speeds in km/h, inf where never; also whether the lock-up clutch was opened during a shift.
    """
    v = res.trace["speed"][:-1, k] * M_S_TO_KMH
    cmd = res.commands[:, k, :]
    lockups = []
    for g in range(1, N_GEARS + 1):
        hit = np.nonzero((cmd[:, 0] == g) & (cmd[:, 1] > 0.5))[0]
        lockups.append(float(v[hit[0]]) if hit.size else float("inf"))
    ups = []
    for g in range(1, N_GEARS):
        hit = np.nonzero(cmd[:, 0] > g)[0]
        ups.append(float(v[hit[0]]) if hit.size else float("inf"))
    shifting = res.trace["shifting"][:-1, k]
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

    def settings(self) -> dict[str, Any]:
        return {"space": "per-gear lock-up", "popsize": self.popsize, "maxiter": self.maxiter, "seed": self.seed,
                "seeds": sorted(getattr(p, "name", getattr(p, "__name__", "?")) for p in self.seed_policies)}

    def reset(self, sim: Simulator) -> None:
        from tqdm import tqdm

        self.results = [self.solve(sim.config, sc, sim.substep_s, sim.protections)
                        for sc in tqdm(sim.scenarios, desc="oracle", unit="scenario", leave=False,
                                       disable=not self.progress)]
        self.lockup_kmh = np.array([r.lockup_kmh for r in self.results])
        self.upshift_kmh = np.array([r.upshift_kmh for r in self.results])
        self.release = np.array([r.release_lockup_in_shift for r in self.results])

    def _key(self, config: DrivelineConfig, scenario: Scenario, substep_s: float, protections: bool = False) -> str:
        blob = json.dumps({"preset": config.to_mapping(), "scenario": scenario.to_mapping(), "substep_s": substep_s,
                           "protections": protections, "settings": self.settings(), "version": __version__},
                          sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:24]

    def solve(self, config: DrivelineConfig, scenario: Scenario, substep_s: float = 0.005,
              protections: bool = False) -> OracleResult:
        """The best schedule for one scenario (from the cache when there), under the given TCU rules."""
        path = cache_dir() / "oracle" / f"{self._key(config, scenario, substep_s, protections)}.json"
        if self.use_cache and path.is_file():
            return OracleResult(**json.loads(path.read_text()))
        cap = scenario.target_speed_kmh + 1.0
        seeds: dict[str, float | None] = {}
        seed_rows = []
        for make in self.seed_policies:
            pol = make()
            res = accelerate(pol, scenario, preset=config, substep_s=substep_s, protections=protections)
            seeds[pol.name] = float(res.target_time[0]) if res.reached[0] else None
            if isinstance(pol, SchedulePolicy) and pol.lockup_kmh.shape[0] == 1:
                # a schedule policy's own speeds: exact, where a run's would be rounded to control periods
                seed_rows.append(encode(pol.lockup_kmh[0], pol.upshift_kmh[0], bool(pol.release[0]), cap))
            else:
                lk, ups, rel = schedule_from_run(res)
                seed_rows.append(encode(lk, ups, rel, cap))
        finite = [t for t in seeds.values() if t is not None]
        limit = min(scenario.time_limit_s, 1.5 * max(finite) + 5.0) if finite else scenario.time_limit_s
        trial = scenario.replace(time_limit_s=limit)
        evaluations = 0
        sims: dict[int, Simulator] = {}

        def objective(x: np.ndarray) -> np.ndarray:
            nonlocal evaluations
            pop = np.asarray(x).T  # scipy hands (N, S)
            n = pop.shape[0]
            evaluations += n
            lk, ups, rel = decode(pop)
            if n not in sims:
                sims[n] = Simulator(config, n=n, substep_s=substep_s, protections=protections)
            res = accelerate(SchedulePolicy(lk, ups, rel), [trial] * n, sim=sims[n])
            v_end = res.trace["speed"][-1] * M_S_TO_KMH
            # not reached: the limit plus the speed still missing, so that the search sees the way
            gap = np.maximum(scenario.target_speed_kmh - v_end, 0.0) / M_S_TO_KMH
            return np.where(res.reached, res.target_time, limit + gap)

        bounds = [(0.0, cap)] * N_GEARS + [(1.0, cap)] + [(0.0, cap)] * (N_GEARS - 2) + [(0.0, 1.0)]
        rng = np.random.default_rng(self.seed)
        size = self.popsize * N_PARAMS
        lo = np.array([b[0] for b in bounds])
        hi = np.array([b[1] for b in bounds])
        init = lo + rng.random((size, N_PARAMS)) * (hi - lo)
        seeds_arr = np.clip(np.array(seed_rows), lo, hi) if seed_rows else np.zeros((0, N_PARAMS))
        init[: len(seeds_arr)] = seeds_arr
        de = differential_evolution(objective, bounds, init=init, maxiter=self.maxiter, seed=self.seed, polish=False,
                                    vectorized=True, updating="deferred", tol=0.0, atol=0.0)
        # the seeds themselves, evaluated on the same footing
        candidates = np.vstack([de.x[None, :], seeds_arr]) if len(seeds_arr) else de.x[None, :]
        scores = objective(candidates.T)
        best = int(np.argmin(scores))
        best_lk, best_ups, best_rel = decode(candidates[best])
        ok = scores[best] < limit
        result = OracleResult(float(scores[best]) if ok else None, [float(x) for x in best_lk[0]],
                              [float(u) for u in best_ups[0]], bool(best_rel[0]), evaluations, seeds)
        if self.use_cache:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(dataclasses.asdict(result), indent=2))
        return result
