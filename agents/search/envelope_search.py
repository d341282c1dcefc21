"""The tractive envelope's schedule, tuned per scenario by a small batched search in the simulator.

The steady-state envelope (``tractive-envelope``) ignores the transients that a whole run shows:
engaging the lock-up clutch hands the engine's kinetic energy to the vehicle (so locking below the
steady-state crossing pays, even in a gear where the converter is always the better steady mode),
and an upshift costs a torque interruption. This policy scales the envelope's speeds by four factors
and searches them per scenario in the simulator, one coordinate group at a time:

1. one factor on every gear's lock-up speed, jointly with a factor on the upshift speeds;
2. a factor on the 1st gear's lock-up speed alone;
3. the factor on the other gears' lock-up speeds, jointly with a cap on the lock-up speed just
   below the target speed, where the clutch's kick carries the vehicle over the target.

In a gear where the converter stays best until the upshift, the lock-up speed to scale is the
upshift speed. Each group keeps the fastest candidate (the envelope itself is the first), and all
candidates of all scenarios are one batched simulator run per group: ~50 runs a scenario against the
``oracle``'s ~4000, cheap enough to label hundreds of training scenarios for the PPO warm start.
Like the oracle it knows the scenario and simulates it; it is not a rule-based policy.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agents.baselines.tractive_envelope import TractiveEnvelopePolicy
from agents.schedule import SchedulePolicy
from tcenv.config.scenario import Scenario
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.run import accelerate
from tcenv.sim.simulator import Simulator


class EnvelopeSearchPolicy(SchedulePolicy):
    """The tractive envelope's schedule, tuned per scenario by a batched search (see the module docstring).

    Args:
        lockup_factors: factors on the envelope's lock-up speeds (groups 1 and 3).
        upshift_factors: factors on the envelope's upshift speeds (group 1).
        first_gear_factors: factors on the 1st gear's lock-up speed (group 2).
        final_lockup_fractions: caps on every lock-up speed, as fractions of the target speed (group 3).
    """

    name = "envelope-search"

    def __init__(self, lockup_factors: Sequence[float] = (0.8, 0.85, 0.9, 0.95, 1.0),
                 upshift_factors: Sequence[float] = (0.9, 0.95, 1.0, 1.05),
                 first_gear_factors: Sequence[float] = (0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95),
                 final_lockup_fractions: Sequence[float] = (0.96, 0.97, 0.98, 0.99)) -> None:
        super().__init__(np.full(N_GEARS, np.inf), np.full(N_GEARS - 1, np.inf), False, "envelope-search")
        self.lockup_factors = tuple(float(f) for f in lockup_factors)
        self.upshift_factors = tuple(float(f) for f in upshift_factors)
        self.first_gear_factors = tuple(float(f) for f in first_gear_factors)
        self.final_fractions = tuple(float(f) for f in final_lockup_fractions)
        self._envelope = TractiveEnvelopePolicy()
        self.times_s = np.zeros(0)
        #: per scenario: [1st-gear lock-up factor, other lock-up factor, upshift factor, cap fraction]
        self.factors = np.zeros((0, 4))

    @staticmethod
    def _schedules(lk0: np.ndarray, up0: np.ndarray, v_target: np.ndarray, f: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Lock-up (M, 6) and upshift (M, 5) speeds of candidate factors ``f`` (M, 4) on envelopes (M, ...)."""
        scale = np.column_stack([f[:, 0], np.repeat(f[:, 1:2], N_GEARS - 1, axis=1)])
        lk = np.minimum(lk0 * scale, (f[:, 3] * v_target)[:, None])
        return lk, up0 * f[:, 2:3]

    def _run(self, sim: Simulator, scenarios: list[Scenario], lk: np.ndarray, up: np.ndarray) -> np.ndarray:
        n = len(scenarios)
        search = Simulator(sim.config, n=n, substep_s=sim.substep_s, protections=sim.protections,
                           integrator=sim.integrator)
        res = accelerate(SchedulePolicy(lk, up, False), scenarios, sim=search)
        return np.where(res.reached, res.target_time, np.inf)

    def reset(self, sim: Simulator) -> None:
        n = sim.n
        scen = list(sim.scenarios)
        v_target = np.array([s.target_speed_kmh for s in scen])
        lk_env, up0 = self._envelope.schedule(sim)
        # a gear whose converter stays best until its upshift gets that upshift speed to scale
        lk0 = np.minimum(lk_env, np.column_stack([up0, np.full(n, np.inf)]))
        best_f = np.tile([1.0, 1.0, 1.0, np.inf], (n, 1))
        best_t = self._run(sim, scen, lk_env, up0)
        # candidates that cannot beat the plain envelope by then stop early (a stall ends a run anyway)
        short = [s.replace(time_limit_s=float(min(s.time_limit_s, 1.2 * t + 2.0))) if np.isfinite(t) else s
                 for s, t in zip(scen, best_t, strict=True)]

        def group(columns: Sequence[Sequence[int]], grids: Sequence[Sequence[float]]) -> None:
            """Search the factor columns (each entry: columns that share one value) over their grids."""
            mesh = [g.ravel() for g in np.meshgrid(*grids, indexing="ij")]
            m = mesh[0].size
            f = np.repeat(best_f, m, axis=0)
            for cols, values in zip(columns, mesh, strict=True):
                for c in cols:
                    f[:, c] = np.tile(values, n)
            lk, up = self._schedules(np.repeat(lk0, m, axis=0), np.repeat(up0, m, axis=0),
                                     np.repeat(v_target, m), f)
            t = self._run(sim, [s for s in short for _ in range(m)], lk, up).reshape(n, m)
            j = np.argmin(t, axis=1)
            better = t[np.arange(n), j] < best_t
            best_t[better] = t[better, j[better]]
            best_f[better] = f[np.arange(n)[better] * m + j[better]]

        group([(0, 1), (2,)], [self.lockup_factors, self.upshift_factors])
        group([(0,)], [self.first_gear_factors])
        group([(1,), (3,)], [self.lockup_factors, (np.inf, *self.final_fractions)])
        lk, up = self._schedules(lk0, up0, v_target, best_f)
        # where the plain envelope won, keep its exact speeds (its converter-only gears never lock)
        plain = np.all(best_f == [1.0, 1.0, 1.0, np.inf], axis=1)
        lk[plain] = lk_env[plain]
        self.lockup_kmh, self.upshift_kmh = lk, up
        self.release = np.zeros(n, dtype=bool)
        self.times_s, self.factors = best_t, best_f
