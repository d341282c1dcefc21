"""Shift and lock-up speeds from the steady-state tractive characteristics of each scenario.

For the scenario's vehicle mass, grade and soil: lock up in 1st gear where the locked acceleration
first exceeds the converter's, and shift g -> g+1 where the accelerations of adjacent locked gears
cross (the paper's Figure 9 method with the best crossing instead of the nominal engine speed).
"""

from __future__ import annotations

import numpy as np

from agents.schedule import SchedulePolicy
from tcenv.analysis.tractive import shift_speeds
from tcenv.sim import layout as L
from tcenv.sim.simulator import Readout, Simulator


class TractiveOptimalPolicy(SchedulePolicy):
    name = "tractive-optimal"

    def __init__(self) -> None:
        super().__init__(0.0, np.full(5, np.inf), False, "tractive-optimal")
        self._cache: dict[tuple[float, float, float], tuple[float, list[float]]] = {}

    def reset(self, sim: Simulator) -> None:
        lock, ups = [], []
        for k in range(sim.n):
            key = (float(sim.X[k, L.X_MASS]), float(sim.X[k, L.X_ALPHA]), float(sim.X[k, L.X_FROLL]))
            if key not in self._cache:
                d = sim.driveline.with_mass(key[0])
                s = shift_speeds(d, key[1], key[2])
                self._cache[key] = ((s.lockup_v or 0.0) * 3.6, [v * 3.6 for v in s.upshift_v])
            lk, up = self._cache[key]
            lock.append(lk)
            ups.append(up)
        self.lockup_kmh = np.column_stack([np.array(lock), np.zeros((sim.n, 5))])
        self.upshift_kmh = np.array(ups)
        self.release = np.zeros(sim.n, dtype=bool)

    def act(self, readout: Readout) -> np.ndarray:
        return super().act(readout)
