"""The seed paper's shift sequence (its section 3, Figure 9).

Full throttle; 1st gear with the converter working until the lock-up speed, where the
full-throttle accelerations with the converter and locked cross (the steady-state
characteristics of the run's vehicle, grade and soil); then lock-up engaged and kept, and each
upshift when the engine reaches its nominal (rated) speed, 2300 rpm for the paper's engine.
"""

from __future__ import annotations

import numpy as np

from agents.base import Policy
from tcenv.analysis.tractive import shift_speeds
from tcenv.sim import layout as L
from tcenv.sim.simulator import Readout, Simulator


class PaperPolicy(Policy):
    """The paper's sequence. ``upshift_rpm`` defaults to the preset's rated engine speed."""

    name = "paper"

    def __init__(self, upshift_rpm: float | None = None) -> None:
        self.upshift_rpm = upshift_rpm
        self._lockup_v = np.zeros(0)
        self._upshift_w = 0.0

    def reset(self, sim: Simulator) -> None:
        d = sim.driveline
        self._upshift_w = (self.upshift_rpm * np.pi / 30.0) if self.upshift_rpm else d.engine.omega_rated
        cache: dict[tuple[float, float], float] = {}
        lock = []
        for k in range(sim.n):
            key = (float(sim.X[k, L.X_ALPHA]), float(sim.X[k, L.X_FROLL]))
            if key not in cache:
                v = shift_speeds(d, key[0], key[1]).lockup_v
                cache[key] = float(v) if v is not None else 0.0
            lock.append(cache[key])
        self._lockup_v = np.array(lock)

    def act(self, readout: Readout) -> np.ndarray:
        n = readout.speed.size
        lock = (readout.speed >= self._lockup_v) | (readout.lockup_command == 1) | (readout.gear > 1)
        gear = readout.target_gear.astype(float).copy()
        # upshift once the lock-up clutch is fully engaged and the engine reaches its nominal speed
        engaged = readout.lockup_fraction >= 1.0
        up = lock & engaged & ~readout.shifting & (readout.engine_speed >= self._upshift_w) & (gear < 6)
        gear[up] += 1
        return np.column_stack([gear, lock.astype(float), np.ones(n)])
