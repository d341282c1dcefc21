"""Shift and lock-up speeds from the steady-state tractive characteristics of each scenario.

For the scenario's vehicle mass, grade and soil: lock up in 1st gear where the locked acceleration
first exceeds the converter's, and shift g -> g+1 where the accelerations of adjacent locked gears
cross (the paper's Figure 9 method with the best crossing instead of the nominal engine speed).
"""

from __future__ import annotations

import numpy as np

from agents.conditions_cache import ConditionsCache
from agents.schedule import SchedulePolicy
from tcenv.analysis.tractive import shift_speeds
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.simulator import Conditions, Simulator
from tcenv.units import M_S_TO_KMH


class TractiveOptimalPolicy(SchedulePolicy):
    """Full throttle; 1st-gear lock-up and upshifts where the steady accelerations cross (see the module docstring)."""

    name = "tractive-optimal"

    def __init__(self) -> None:
        super().__init__(0.0, np.full(N_GEARS - 1, np.inf), False, "tractive-optimal")
        self._speeds = ConditionsCache(self._speeds_kmh)

    @staticmethod
    def _speeds_kmh(sim: Simulator, c: Conditions) -> tuple[float, list[float]]:
        """1st-gear lock-up speed and the upshift speeds (km/h) where the steady accelerations cross."""
        s = shift_speeds(sim.driveline.with_mass(c.mass_kg), c.slope_rad, c.rolling_coefficient)
        return (s.lockup_v or 0.0) * M_S_TO_KMH, [v * M_S_TO_KMH for v in s.upshift_v]

    def reset(self, sim: Simulator) -> None:
        speeds = self._speeds(sim)
        lock = np.array([lk for lk, _ in speeds])
        self.lockup_kmh = np.column_stack([lock, np.zeros((sim.n, N_GEARS - 1))])
        self.upshift_kmh = np.array([up for _, up in speeds])
        self.release = np.zeros(sim.n, dtype=bool)
