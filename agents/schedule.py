"""Full-throttle speed schedules: lock-up and every upshift at a vehicle speed.

The form the ``oracle`` searches and the form the ``tractive-optimal`` policy fills in. Every vehicle
of a batch may have its own schedule (arrays of shape (N, 6) and (N, 5)), so one batched simulator
run evaluates many candidate schedules.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from agents.base import Policy
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.simulator import Readout


class SchedulePolicy(Policy):
    """Full throttle; lock-up by speed per gear; upshift g -> g+1 at ``upshift_kmh[g-1]``.

    Args:
        lockup_kmh: per gear, (N, 6) or (6,): in gear g the lock-up clutch is engaged at and above
            ``lockup_kmh[g-1]`` (inf: the converter works in that gear). A scalar or (N,) gives the
            paper's form: lock-up from that speed in 1st gear and in every higher gear.
        upshift_kmh: (N, 5) or (5,), upshift speeds for 1-2 .. 5-6 (inf: never).
        release_lockup_in_shift: (N,) or scalar bool, open the lock-up clutch while a shift is in
            progress (engine and turbine decouple during the inertia phase) and close it again after.
    """

    name = "schedule"
    batch_invariant = True  # each vehicle's commands come from its own scenario and readout

    def __init__(self, lockup_kmh: ArrayLike, upshift_kmh: ArrayLike, release_lockup_in_shift: ArrayLike = False,
                 name: str = "schedule") -> None:
        lk = np.asarray(lockup_kmh, dtype=float)
        if lk.ndim <= 1 and lk.size != N_GEARS:
            lk = np.atleast_1d(lk)  # paper form: the 1st-gear speed, locked in every higher gear
            lk = np.column_stack([lk, np.zeros((lk.size, N_GEARS - 1))])
        self.lockup_kmh = np.atleast_2d(lk)
        if self.lockup_kmh.shape[1] != N_GEARS:
            raise ValueError(f"lockup_kmh needs {N_GEARS} speeds (one per gear), got shape {self.lockup_kmh.shape}")
        self.upshift_kmh = np.atleast_2d(np.asarray(upshift_kmh, dtype=float))
        if self.upshift_kmh.shape[1] != N_GEARS - 1:
            raise ValueError(f"upshift_kmh needs {N_GEARS - 1} speeds (1-2, 2-3, ...) per vehicle, "
                             f"got shape {self.upshift_kmh.shape}")
        self.release = np.atleast_1d(np.asarray(release_lockup_in_shift, dtype=bool))
        self.name = name

    def act(self, readout: Readout) -> np.ndarray:
        n = readout.speed.size
        v = readout.speed_kmh
        gear = readout.target_gear.astype(int)
        ups = np.broadcast_to(self.upshift_kmh, (n, N_GEARS - 1))
        thresholds = ups[np.arange(n), np.clip(gear - 1, 0, N_GEARS - 2)]
        up = (gear < N_GEARS) & ~readout.shifting & (v >= thresholds)
        new_gear = gear + up
        lock_at = np.broadcast_to(self.lockup_kmh, (n, N_GEARS))[np.arange(n), np.clip(new_gear - 1, 0, N_GEARS - 1)]
        lock = v >= lock_at
        release = np.broadcast_to(self.release, (n,)) & (readout.shifting | up)
        return np.column_stack([new_gear.astype(float), (lock & ~release).astype(float), np.ones(n)])
