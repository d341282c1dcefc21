"""Engine-speed thresholds with hysteresis and a lock-up speed ratio (the form of Chrono's automatic)."""

from __future__ import annotations

import numpy as np

from agents.base import Policy
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.simulator import Readout, Simulator
from tcenv.units import RPM_TO_RAD_S


class RpmThresholdPolicy(Policy):
    """Full throttle with engine-speed shift thresholds and a speed-ratio lock-up.

    Upshift when the engine reaches ``upshift_rpm``, downshift below ``downshift_rpm``;
    the lock-up clutch engages at a converter speed ratio of ``lockup_ratio`` and opens when the
    engine falls below ``unlock_rpm``. ``hold_s`` after each shift no other shift starts (hysteresis
    in time, against hunting).
    """

    name = "rpm-threshold"
    batch_invariant = True  # each vehicle's commands come from its own scenario and readout

    def __init__(self, upshift_rpm: float = 2250.0, downshift_rpm: float = 1300.0, lockup_ratio: float = 0.85,
                 unlock_rpm: float = 1100.0, hold_s: float = 1.0) -> None:
        if not downshift_rpm < upshift_rpm:
            raise ValueError(f"downshift_rpm = {downshift_rpm} is out of range: allowed < upshift_rpm = {upshift_rpm}")
        if not 0.0 < lockup_ratio < 1.0:
            raise ValueError(f"lockup_ratio = {lockup_ratio} is out of range: allowed 0 < lockup_ratio < 1")
        self.up_w = upshift_rpm * RPM_TO_RAD_S
        self.down_w = downshift_rpm * RPM_TO_RAD_S
        self.unlock_w = unlock_rpm * RPM_TO_RAD_S
        self.lockup_ratio = lockup_ratio
        self.hold_s = hold_s
        self._last_shift = np.zeros(0)
        self._lock = np.zeros(0, dtype=bool)

    def reset(self, sim: Simulator) -> None:
        self._last_shift = np.full(sim.n, -np.inf)
        self._lock = np.zeros(sim.n, dtype=bool)

    def act(self, readout: Readout) -> np.ndarray:
        n = readout.speed.size
        if self._last_shift.size != n:
            self._last_shift = np.full(n, -np.inf)
            self._lock = np.zeros(n, dtype=bool)
        gear = readout.target_gear.astype(int)
        free = ~readout.shifting & (readout.time - self._last_shift >= self.hold_s)
        w = readout.engine_speed
        # in 1st gear with the converter working the engine runs near its stall speed: shift on the locked speed
        locked_w = np.where(self._lock, w, readout.turbine_speed)
        up = free & (gear < N_GEARS) & (locked_w >= self.up_w)
        down = free & (gear > 1) & (w <= self.down_w) & ~up
        new = gear + up - down
        self._last_shift = np.where(up | down, readout.time, self._last_shift)
        self._lock = np.where(readout.speed_ratio >= self.lockup_ratio, True, self._lock)
        self._lock = np.where(w < self.unlock_w, False, self._lock)
        return np.column_stack([new.astype(float), self._lock.astype(float), np.ones(n)])
