"""The lock-up reach of v5's observation: how much of the speed gap to the target closing the lock-up would cover.

On a short climb the fastest runs close the lock-up just before the finish line: the clutch pulls the
engine down to the turbine's speed and the engine's inertia carries the vehicle over the target speed,
faster than the converter would (docs/results.md 0.9.0 and 0.17.0). Whether that pays now is a
function of the state: the speed the engine's momentum would add, ``dv``
(``tcenv.physics.vehicle.lockup_speed_gain``, with the engaged gear and the episode's mass), against
the gap to the target. The entry is the share of the gap that would be left,
``(v_target - v - dv) / (v_target - v)``: 1 with the clutch closed (no slip left to give), 0 where
the engine's momentum alone would just reach the target, negative where it would carry past it. The
oracle's last lock-up on the suites' short climbs closes where it is 0.0-0.3 (paper-14t, 0.17.0).

The engine keeps driving while the clutch engages (``lockup_engage_s``, 0.3 s on paper-14t), which ``dv``
leaves out. With ``EnvConfig.lockup_reach_engagement`` the share also counts the speed gained meanwhile,
``a_locked * t_engage`` (over the rest of the capacity ramp where it has begun): the target gear's steady
full-throttle acceleration with the lock-up closed (a tractive feature; negative where the locked gear
cannot hold the grade) over the engagement time, the angular momentum balance of the engagement with the
engine's torque and the road load. The converter's stator reaction, which adds wheel torque while the
clutch still slips, is left out. On the suites' short climbs the oracle's last lock-up closes where this
share is -0.13 to +0.01, against 0.0-0.3 from the momentum alone (paper-14t; docs/results.md 0.20.0).

All SI: speeds m/s and rad/s, inertias kg*m^2, mass kg.
"""

from __future__ import annotations

import sys

import numpy as np
from numba import njit

from tcenv.physics import vehicle as veh
from tcenv.physics.driveline import Driveline
from tcenv.sim import compile_cache
from tcenv.sim import layout as L

#: a speed gap below this (m/s) is taken against it: the episode ends at the target, the share stays finite
MIN_GAP_M_S = 0.01
#: no locked accelerations: what the momentum-only reach passes (the kernel reads none with no engagement time)
_NO_ACCEL = np.zeros(0)


@njit(cache=True, error_model="numpy")
def _reach(S, I, X, ratios, j_engine, j_input, j_wheels, wheel_radius, start, stop, accel, engage_s, out):
    for k in range(start, stop):
        ratio = ratios[I[k, L.I_GA] - 1]
        m_eq = veh.equivalent_mass(X[k, L.X_MASS], wheel_radius, j_wheels, j_input, j_engine, ratio, True)
        dv = veh.lockup_speed_gain(j_engine, S[k, L.S_WE], S[k, L.S_WT], ratio, wheel_radius, m_eq)
        if engage_s > 0.0:
            # the gain over the rest of the clutch's capacity ramp: all of it with the clutch open, none once closed
            dv += accel[k - start] * engage_s * (1.0 - S[k, L.S_LUF])
        gap = X[k, L.X_VTARGET] - S[k, L.S_WV] * wheel_radius
        gap = gap if gap > MIN_GAP_M_S else MIN_GAP_M_S
        out[k - start] = (gap - dv) / gap


class LockupReach:
    """The lock-up reach of one driveline for the vehicles of a simulator (``values``)."""

    def __init__(self, driveline: Driveline) -> None:
        self.ratios = np.ascontiguousarray(driveline.gearbox.overall_ratios, dtype=float)
        self.j_engine = float(driveline.engine_node_inertia)
        self.j_input = float(driveline.input_inertia)
        self.j_wheels = float(driveline.body.wheel_inertia)
        self.wheel_radius = float(driveline.body.wheel_radius)

    def values(self, S: np.ndarray, I: np.ndarray, X: np.ndarray, start: int, stop: int,
               accel_locked: np.ndarray | None = None, engagement_s: float = 0.0) -> np.ndarray:
        """``(stop - start,)``: the share of the speed gap left after a lock-up (dimensionless, unclipped).

        ``accel_locked``: per row, the engaged gear's steady locked acceleration (m/s^2), counted over the
        clutch's ``engagement_s`` (s) where that is above 0; the momentum's gain alone without them.
        """
        out = np.empty(stop - start)
        accel = _NO_ACCEL
        if engagement_s > 0.0:
            if accel_locked is None:
                raise ValueError("the lock-up reach over an engagement time needs accel_locked")
            accel = np.ascontiguousarray(accel_locked, dtype=float)
        _reach(S, I, X, self.ratios, self.j_engine, self.j_input, self.j_wheels, self.wheel_radius, start, stop,
               accel, float(engagement_s), out)
        return out


# numba caches _reach keyed on this file alone; the layout's indices and the formulas are compiled into it
compile_cache.guard("lockup_reach", (_reach,), (sys.modules[__name__], L, veh))
