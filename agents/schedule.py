"""Full-throttle speed schedules: lock-up and every upshift at a vehicle speed.

The form the ``oracle`` searches and the form the ``tractive-optimal`` policy fills in. Every vehicle
of a batch may have its own schedule (arrays of shape (N,) and (N, 5)), so one batched simulator run
evaluates many candidate schedules.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from agents.base import Policy
from tcenv.sim.simulator import Readout


class SchedulePolicy(Policy):
    """Full throttle; lock-up from ``lockup_kmh`` on; upshift g -> g+1 at ``upshift_kmh[g-1]``.

    Arguments:
        lockup_kmh: (N,) or scalar, speed at which the lock-up clutch engages (kept afterwards).
        upshift_kmh: (N, 5) or (5,), upshift speeds for 1-2 .. 5-6 (inf: never).
        release_lockup_in_shift: (N,) or scalar bool, open the lock-up clutch while a shift is in
            progress (engine and turbine decouple during the inertia phase) and close it again after.
    """

    name = "schedule"

    def __init__(self, lockup_kmh: ArrayLike, upshift_kmh: ArrayLike, release_lockup_in_shift: ArrayLike = False,
                 name: str = "schedule") -> None:
        self.lockup_kmh = np.atleast_1d(np.asarray(lockup_kmh, dtype=float))
        self.upshift_kmh = np.atleast_2d(np.asarray(upshift_kmh, dtype=float))
        if self.upshift_kmh.shape[1] != 5:
            raise ValueError(f"upshift_kmh needs 5 speeds (1-2 .. 5-6) per vehicle, got shape {self.upshift_kmh.shape}")
        self.release = np.atleast_1d(np.asarray(release_lockup_in_shift, dtype=bool))
        self.name = name

    def act(self, readout: Readout) -> np.ndarray:
        n = readout.speed.size
        v = readout.speed_kmh
        gear = readout.target_gear.astype(int)
        ups = np.broadcast_to(self.upshift_kmh, (n, 5))
        thresholds = ups[np.arange(n), np.clip(gear - 1, 0, 4)]
        up = (gear < 6) & ~readout.shifting & (v >= thresholds)
        new_gear = gear + up
        lock = (v >= np.broadcast_to(self.lockup_kmh, (n,))) | (readout.lockup_command == 1) | (gear > 1)
        release = np.broadcast_to(self.release, (n,)) & (readout.shifting | up)
        return np.column_stack([new_gear.astype(float), (lock & ~release).astype(float), np.ones(n)])
