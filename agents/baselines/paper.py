"""The seed paper's shift sequence (its section 3, Figure 9).

Full throttle; 1st gear with the converter working until the lock-up speed, where the
full-throttle accelerations with the converter and locked cross (the steady-state
characteristics of the run's vehicle, grade and soil); then lock-up engaged and kept, and each
upshift when the engine reaches its nominal (rated) speed, 2300 rpm for the paper's engine.
"""

from __future__ import annotations

import numpy as np

from agents.base import Policy
from agents.conditions_cache import ConditionsCache
from tcenv.analysis.tractive import shift_speeds
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.simulator import Conditions, Readout, Simulator
from tcenv.units import RPM_TO_RAD_S


class PaperPolicy(Policy):
    """The paper's sequence. ``upshift_rpm`` defaults to the preset's rated engine speed."""

    name = "paper"
    batch_invariant = True  # each vehicle's commands come from its own scenario and readout

    def __init__(self, upshift_rpm: float | None = None) -> None:
        self.upshift_rpm = upshift_rpm
        self._lockup_v = np.zeros(0)
        self._upshift_w = 0.0
        self._lockup_speeds = ConditionsCache(self._lockup_speed)

    def reset(self, sim: Simulator) -> None:
        d = sim.driveline
        self._upshift_w = (self.upshift_rpm * RPM_TO_RAD_S) if self.upshift_rpm else d.engine.omega_rated
        self._lockup_v = np.array(self._lockup_speeds(sim))

    @staticmethod
    def _lockup_speed(sim: Simulator, c: Conditions) -> float:
        """1st-gear lock-up speed (m/s) where the characteristics cross, for the preset's own mass.

        The paper's sequence is one vehicle's; 0 where the locked gear always pulls harder.
        """
        v = shift_speeds(sim.driveline, c.slope_rad, c.rolling_coefficient).lockup_v
        return float(v) if v is not None else 0.0

    def act(self, readout: Readout) -> np.ndarray:
        n = readout.speed.size
        lock = (readout.speed >= self._lockup_v) | (readout.lockup_command == 1) | (readout.gear > 1)
        gear = readout.target_gear.astype(float).copy()
        # upshift once the lock-up clutch is fully engaged and the engine reaches its nominal speed
        engaged = readout.lockup_fraction >= 1.0
        up = lock & engaged & ~readout.shifting & (readout.engine_speed >= self._upshift_w) & (gear < N_GEARS)
        gear[up] += 1
        return np.column_stack([gear, lock.astype(float), np.ones(n)])
