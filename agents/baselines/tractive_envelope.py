"""Shift and lock-up speeds from the upper envelope of all steady-state tractive curves.

For the scenario's vehicle mass, grade, soil and adhesion: at every speed the gear and mode (converter
working or locked) with the highest steady full-throttle acceleration, over all six gears in both
modes (``tcenv.analysis.tractive.envelope_schedule``). Where ``tractive-optimal`` compares adjacent
locked gears only (the paper's Figure 9), this lets the converter work again after an upshift until
the locked gear pulls harder.
"""

from __future__ import annotations

import numpy as np

from agents.conditions_cache import ConditionsCache
from agents.schedule import SchedulePolicy
from tcenv.analysis.tractive import envelope_schedule
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.simulator import Conditions, Simulator
from tcenv.units import M_S_TO_KMH


class TractiveEnvelopePolicy(SchedulePolicy):
    """Full throttle with the tractive envelope's lock-up and upshift speeds per scenario (see the module docstring)."""

    name = "tractive-envelope"

    def __init__(self) -> None:
        super().__init__(np.full(N_GEARS, np.inf), np.full(N_GEARS - 1, np.inf), False, "tractive-envelope")
        self._speeds = ConditionsCache(self._speeds_kmh)

    @staticmethod
    def _speeds_kmh(sim: Simulator, c: Conditions) -> tuple[np.ndarray, np.ndarray]:
        """Lock-up speeds per gear and upshift speeds (km/h) of the envelope for these conditions."""
        env = envelope_schedule(sim.driveline.with_mass(c.mass_kg), c.slope_rad, c.rolling_coefficient, c.adhesion)
        return np.array(env.lockup_v) * M_S_TO_KMH, np.array(env.upshift_v) * M_S_TO_KMH

    def schedule(self, sim: Simulator) -> tuple[np.ndarray, np.ndarray]:
        """Lock-up speeds (N, N_GEARS) and upshift speeds (N, N_GEARS - 1) in km/h of every vehicle of ``sim``."""
        speeds = self._speeds(sim)
        return np.array([lk for lk, _ in speeds]), np.array([up for _, up in speeds])

    def reset(self, sim: Simulator) -> None:
        self.lockup_kmh, self.upshift_kmh = self.schedule(sim)
        self.release = np.zeros(sim.n, dtype=bool)
