"""Shift and lock-up speeds from the upper envelope of all steady-state tractive curves.

For the scenario's vehicle mass, grade, soil and adhesion: at every speed the gear and mode (converter
working or locked) with the highest steady full-throttle acceleration, over all six gears in both
modes (``tcenv.analysis.tractive.envelope_schedule``). Where ``tractive-optimal`` compares adjacent
locked gears only (the paper's Figure 9), this lets the converter work again after an upshift until
the locked gear pulls harder.
"""

from __future__ import annotations

import numpy as np

from agents.schedule import SchedulePolicy
from tcenv.analysis.tractive import envelope_schedule
from tcenv.sim import layout as L
from tcenv.sim.simulator import Readout, Simulator


class TractiveEnvelopePolicy(SchedulePolicy):
    name = "tractive-envelope"

    def __init__(self) -> None:
        super().__init__(np.full(6, np.inf), np.full(5, np.inf), False, "tractive-envelope")
        self._cache: dict[tuple[float, float, float, float], tuple[np.ndarray, np.ndarray]] = {}

    def schedule(self, sim: Simulator) -> tuple[np.ndarray, np.ndarray]:
        """Lock-up speeds (N, 6) and upshift speeds (N, 5) in km/h of every vehicle of ``sim``."""
        lock, ups = [], []
        for k in range(sim.n):
            key = (float(sim.X[k, L.X_MASS]), float(sim.X[k, L.X_ALPHA]), float(sim.X[k, L.X_FROLL]),
                   float(sim.X[k, L.X_PHI]))
            if key not in self._cache:
                env = envelope_schedule(sim.driveline.with_mass(key[0]), key[1], key[2], key[3])
                self._cache[key] = (np.array(env.lockup_v) * 3.6, np.array(env.upshift_v) * 3.6)
            lk, up = self._cache[key]
            lock.append(lk)
            ups.append(up)
        return np.array(lock), np.array(ups)

    def reset(self, sim: Simulator) -> None:
        self.lockup_kmh, self.upshift_kmh = self.schedule(sim)
        self.release = np.zeros(sim.n, dtype=bool)

    def act(self, readout: Readout) -> np.ndarray:
        return super().act(readout)
