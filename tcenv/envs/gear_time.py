"""The gear time, an opt-in observation entry: how long the target gear lasts at full throttle.

A policy that decides every 0.5 s upshifts once a gear has run out of speed. On a 10-20 t truck a gear lasts
several seconds, so waiting for the next decision costs little. On a 120 t hauler with a 20:1 final drive
(vi-heavy) each of the first gears lasts 0.4-0.6 s, and a policy that waits is a decision late in every gear
(docs/results.md, 0.30.0: the shipped general policy upshifts with the engine already 7-12 % over its
rated speed). The observation's speeds are each vehicle's own and its accelerations are in m/s^2, so the
time a gear has left is a quotient of entries that a network cannot form across vehicles. This entry
gives it directly.

The entry is the time until the vehicle reaches the target gear's speed at rated engine speed, locked
(``tcenv.envs.vehicle_context.rated_gear_speeds``, where that gear's speed range ends), at the target
gear's steady full-throttle acceleration at the current speed. That acceleration is the better of its
converter and locked modes (the tractive features, ``tcenv.envs.tractive_features``). The entry is
``(v_end - v) / a``: 0 where the vehicle is at or past ``v_end``, and ``GEAR_TIME_NEVER_S`` where ``a <= 0``
short of it (the gear cannot gain speed: it never runs out). It is an estimate. The steady acceleration at
the current speed is taken for the whole of what is left, and a shift's torque gap is left out.

All SI: speeds m/s, accelerations m/s^2, times s.
"""

from __future__ import annotations

import numpy as np

from tcenv.envs.vehicle_context import rated_gear_speeds
from tcenv.physics.driveline import Driveline
from tcenv.sim import layout as L

#: the gear time (s) of a target gear whose steady acceleration is not positive short of its end speed
GEAR_TIME_NEVER_S = 1e3


class GearTime:
    """The gear time of one driveline for the vehicles of a simulator (``values``)."""

    def __init__(self, driveline: Driveline) -> None:
        self.end_speeds = rated_gear_speeds(driveline)
        self.wheel_radius = float(driveline.body.wheel_radius)

    def values(self, S: np.ndarray, I: np.ndarray, accel_converter: np.ndarray, accel_locked: np.ndarray,
               start: int, stop: int) -> np.ndarray:
        """``(stop - start,)``: the target gear's time left (s, unclipped) of vehicles ``start:stop``.

        ``accel_converter``, ``accel_locked``: per row, the target gear's steady full-throttle acceleration
        (m/s^2) on the converter and locked at the current speed (the tractive features of those rows).
        """
        gear = I[start:stop, L.I_PENDING]
        v = S[start:stop, L.S_WV] * self.wheel_radius
        left = self.end_speeds[gear - 1] - v
        accel = np.maximum(np.asarray(accel_converter, dtype=float), np.asarray(accel_locked, dtype=float))
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(left <= 0.0, 0.0, np.where(accel > 0.0, left / accel, GEAR_TIME_NEVER_S))
        return np.minimum(t, GEAR_TIME_NEVER_S)
