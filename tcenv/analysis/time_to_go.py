"""The tractive envelope's time to go: the least steady-state time from a speed to a target speed.

At full throttle, in the best gear and mode at every speed, a vehicle accelerates at most at the upper
envelope ``a_env(v)`` of the steady accelerations of ``tractive_curves`` (paper Figures 7-8: every gear,
converter working and locked, the wheel force capped by the tyres' adhesion). The time from ``v`` to
``v_target`` along it is ``T(v) = integral from v to v_target of dv / a_env``. It ignores the shifts'
torque interruptions and the engine's inertia, so it is close to an estimate from below of the time a
run still needs: from rest the oracle takes 1.5-14 % longer on the default and held-out suites, from
their two rolling starts -0.7 % and +0.2 %. The envs shape their reward with ``Phi = -T(v)`` when
``shaping_potential = "envelope"``.

All SI: speeds in m/s, times in s, slope angles in rad.
"""

from __future__ import annotations

import math

import numpy as np

from tcenv.analysis.tractive import TractiveCurve, tractive_curves
from tcenv.physics import vehicle as veh
from tcenv.physics.driveline import Driveline

#: speed-grid points per table, from rest to the target (the table's resolution: v_target / 63)
TIME_TO_GO_POINTS = 64
#: the envelope acceleration is taken as at least this (m/s^2), so that a target at or above the steady top
#: speed has a finite time to go (random targets stay below 95 % of it; a suite's target may not)
MIN_ENVELOPE_ACCEL_M_S2 = 0.05


class EnvelopeTimeToGo:
    """Tables of ``T(v)`` (s) on ``v = u * v_target``, ``u = 0 .. 1`` in ``TIME_TO_GO_POINTS`` steps.

    One driveline: its wheel-force curves depend on the driveline only and are computed once; a call
    builds the tables of many vehicles (mass, grade, soil, target) with a few array operations.
    """

    def __init__(self, driveline: Driveline, n: int = 400, points: int = TIME_TO_GO_POINTS,
                 curves: list[TractiveCurve] | None = None) -> None:
        self.driveline = driveline
        self.points = points
        self.u = np.linspace(0.0, 1.0, points)
        b = driveline.body
        # ``curves``: ``tractive_curves(driveline, n=n)`` computed already (the wheel forces only are used)
        self.curves = curves if curves is not None else tractive_curves(driveline, n=n)
        # each curve's rotating inertia as a mass, m_eq - m (kg): independent of the vehicle's mass
        self.added_mass = np.array([
            float(veh.equivalent_mass(0.0, b.wheel_radius, b.wheel_inertia, driveline.input_inertia,
                                      driveline.engine_node_inertia, driveline.gearbox.overall_ratio(c.gear),
                                      c.locked)) for c in self.curves])

    def envelope_acceleration(self, v: np.ndarray, mass_kg: float, slope_rad: float, f_roll: float,
                              adhesion: float) -> np.ndarray:
        """``a_env(v)`` (m/s^2) of one vehicle at speeds ``v`` (m/s), at least ``MIN_ENVELOPE_ACCEL_M_S2``."""
        b = self.driveline.body
        cap = float(veh.adhesion_limit(adhesion, mass_kg, b.gravity, slope_rad))
        # the road load of veh.road_load, split so that its speed-independent part is computed once
        static = float(veh.rolling_resistance(f_roll, mass_kg, b.gravity, slope_rad)
                       + veh.grade_force(mass_kg, b.gravity, slope_rad))
        load = static + veh.aero_drag(b.air_density, b.drag_area, v)
        best = np.full(v.shape, -np.inf)
        for c, added in zip(self.curves, self.added_mass, strict=True):
            inside = (v >= c.v[0]) & (v <= c.v[-1])
            force = np.minimum(np.interp(v, c.v, c.force), cap)
            best = np.where(inside, np.maximum(best, (force - load) / (mass_kg + added)), best)
        return np.maximum(best, MIN_ENVELOPE_ACCEL_M_S2)

    def tables(self, mass_kg: np.ndarray, slope_rad: np.ndarray, f_roll: np.ndarray, adhesion: np.ndarray,
               v_target_m_s: np.ndarray) -> np.ndarray:
        """``T`` (s) per vehicle and grid point, shape ``(len(mass_kg), points)``; ``T = 0`` at the target."""
        out = np.zeros((len(mass_kg), self.points))
        for k in range(len(mass_kg)):
            v = self.u * float(v_target_m_s[k])
            inv = 1.0 / self.envelope_acceleration(v, float(mass_kg[k]), float(slope_rad[k]), float(f_roll[k]),
                                                   float(adhesion[k]))
            seg = 0.5 * (inv[1:] + inv[:-1]) * np.diff(v)  # trapezoids of dv / a_env
            out[k, :-1] = np.cumsum(seg[::-1])[::-1]
        return out


def lookup(tables: np.ndarray, v_m_s: np.ndarray, v_target_m_s: np.ndarray) -> np.ndarray:
    """``T(v)`` (s) of each vehicle from its table row, linear between grid points; ``v`` clipped to [0, v_target]."""
    points = tables.shape[1]
    x = np.clip(v_m_s / v_target_m_s, 0.0, 1.0) * (points - 1)
    i = np.minimum(x.astype(np.int64), points - 2)
    f = x - i
    rows = np.arange(tables.shape[0])
    return tables[rows, i] * (1.0 - f) + tables[rows, i + 1] * f


def lookup_one(table: np.ndarray, v_m_s: float, v_target_m_s: float) -> float:
    """``lookup`` for one vehicle in Python floats (cheaper than array calls at N = 1)."""
    points = table.shape[0]
    x = min(max(v_m_s / v_target_m_s, 0.0), 1.0) * (points - 1)
    i = min(math.floor(x), points - 2)
    f = x - i
    return float(table[i]) * (1.0 - f) + float(table[i + 1]) * f
