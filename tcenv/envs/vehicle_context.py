"""The vehicle context of v4's observation: a few descriptors of the vehicle being driven.

A general shift policy drives vehicles of other masses, engines, converters and ratios; these tell it
which one (CARL's visible context). Per vehicle: the rated power per unit of the episode's mass, the
converter's full-throttle stall speed relative to the engine's rated speed and its stall torque ratio
``Kh(0)``, the gearbox's ratio spread (1st / 6th); per step: the speed at which the engine turns at its
rated speed in the target gear and in the gear above, locked (where each gear's speed range ends).

All SI: power W, mass kg, speeds m/s and rad/s.
"""

from __future__ import annotations

import numpy as np

from tcenv.analysis.matching import stall_speed
from tcenv.physics.driveline import Driveline
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim import layout as L

N_CONTEXT = 6  # the entries in order: power per mass, stall speed, stall torque ratio, spread, two gear speeds


def rated_gear_speeds(driveline: Driveline) -> np.ndarray:
    """The vehicle speed (m/s) at the engine's rated speed in each gear, locked (index ``gear - 1``).

    ``omega_rated * r / i_g``, ``i_g`` the gear's overall ratio (gearbox and final drive): where each gear's
    speed range ends.
    """
    ratios = np.asarray(driveline.gearbox.overall_ratios, dtype=float)
    return float(driveline.engine.omega_rated) * driveline.body.wheel_radius / ratios


class VehicleContext:
    """The context entries of one driveline (unnormalised, in SI) for the vehicles of a simulator."""

    def __init__(self, driveline: Driveline) -> None:
        e, c, gb = driveline.engine, driveline.converter, driveline.gearbox
        self.power_w = float(e.p_max)
        self.stall_speed_ratio = float(stall_speed(e, c, 1.0)) / float(e.omega_rated)
        self.stall_torque_ratio = float(c.stall_torque_ratio)
        ratios = np.asarray(gb.overall_ratios, dtype=float)
        self.spread = float(ratios[0] / ratios[-1])
        self.rated_speeds = rated_gear_speeds(driveline)

    def values(self, I: np.ndarray, X: np.ndarray, start: int, stop: int) -> np.ndarray:
        """``(stop - start, N_CONTEXT)`` for vehicles ``start:stop`` (``I`` and ``X``: the simulator's arrays)."""
        gear = I[start:stop, L.I_PENDING]
        out = np.empty((stop - start, N_CONTEXT))
        out[:, 0] = self.power_w / X[start:stop, L.X_MASS]
        out[:, 1] = self.stall_speed_ratio
        out[:, 2] = self.stall_torque_ratio
        out[:, 3] = self.spread
        out[:, 4] = self.rated_speeds[gear - 1]
        out[:, 5] = self.rated_speeds[np.minimum(gear, N_GEARS - 1)]
        return out
