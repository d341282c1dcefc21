"""The tractive features of v3's observation: what the vehicle itself says about its gears, now.

At the vehicle's speed ``v``, for its target gear ``g`` and the gears ``g + 1`` and ``g - 1``, each with the
converter working and with the lock-up engaged, the steady full-throttle acceleration
``a = (min(F(v), F_adhesion) - R(v)) / m_eq`` (m/s^2; paper Figures 7-9; ``tcenv.analysis.tractive``): the
wheel force ``F`` of that gear and mode, capped by the tyres' adhesion, less the road load ``R`` of the
episode's grade, soil and mass, over the equivalent mass with the rotating parts. Then the best of all
gears and modes at ``v`` (the tractive envelope) and the envelope's time to go from ``v`` to the target
(``tcenv.analysis.time_to_go``).

These are functions of the vehicle and its state, the quantities a shift schedule is drawn from, not any
policy's output: an upshift pays where the next gear's steady acceleration exceeds the current one's, the
lock-up where the locked one exceeds the converter's. A gear and mode with no force at ``v`` (a locked
gear below the engine's idle, any gear above the governor's high idle) counts with zero wheel force.

All SI: speeds m/s, forces N, accelerations m/s^2, times s.
"""

from __future__ import annotations

import sys

import numpy as np
from numba import njit

from tcenv.analysis.time_to_go import EnvelopeTimeToGo, lookup
from tcenv.analysis.tractive import TractiveCurve
from tcenv.physics import vehicle as veh
from tcenv.physics.driveline import Driveline
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim import compile_cache
from tcenv.sim import layout as L

TRACTIVE_CURVE_POINTS = 400  # grid points of each gear's tractive curve (TopSpeed's default resolution)
#: speed-grid points of the resampled wheel-force tables (0 to the fastest curve's top speed)
FORCE_GRID_POINTS = 1024
#: the features in order: (gear offset from the target gear, locked), then the envelope and its time to go
GEAR_MODES: tuple[tuple[int, bool], ...] = ((0, False), (0, True), (1, False), (1, True), (-1, False), (-1, True))
N_FEATURES = len(GEAR_MODES) + 2
_OFFSETS = tuple(o for o, _ in GEAR_MODES)  # for the compiled loop: homogeneous tuples are its constants
_MODES = tuple(int(locked) for _, locked in GEAR_MODES)


class TractiveFeatures:
    """The features of one driveline for many vehicles (``values``), with a time-to-go table per vehicle.

    ``curves``: ``tractive_curves(driveline, ...)`` (converter curves of gears 1-6, then locked ones), the
    wheel forces of which are resampled once on a common speed grid.
    """

    def __init__(self, driveline: Driveline, curves: list[TractiveCurve], n: int) -> None:
        b = driveline.body
        self.v_max = max(float(c.v[-1]) for c in curves)
        self.dv = self.v_max / (FORCE_GRID_POINTS - 1)
        grid = np.linspace(0.0, self.v_max, FORCE_GRID_POINTS)
        # forces[mode, gear - 1, j]: mode 0 converter, 1 locked; zero outside the curve's speed range
        self.forces = np.zeros((2, N_GEARS, FORCE_GRID_POINTS))
        self.added_mass = np.zeros((2, N_GEARS))  # m_eq - m (kg): the rotating parts, whatever the mass
        for c in curves:
            inside = (grid >= c.v[0]) & (grid <= c.v[-1])
            self.forces[int(c.locked), c.gear - 1] = np.where(inside, np.interp(grid, c.v, c.force), 0.0)
            self.added_mass[int(c.locked), c.gear - 1] = float(veh.equivalent_mass(
                0.0, b.wheel_radius, b.wheel_inertia, driveline.input_inertia, driveline.engine_node_inertia,
                driveline.gearbox.overall_ratio(c.gear), c.locked))
        self.time_to_go = EnvelopeTimeToGo(driveline, curves=curves)
        self.ttg_tables = np.zeros((n, self.time_to_go.points))
        self.constants = np.array([self.dv, b.gravity, b.air_density, b.drag_area])

    def reset_rows(self, X: np.ndarray, idx: np.ndarray) -> None:
        """Rebuild the time-to-go tables of vehicles ``idx`` from their conditions ``X[idx]`` (at their reset)."""
        x = X[idx]
        self.ttg_tables[idx] = self.time_to_go.tables(x[:, L.X_MASS], x[:, L.X_ALPHA], x[:, L.X_FROLL],
                                                      x[:, L.X_PHI], x[:, L.X_VTARGET])

    def values(self, S: np.ndarray, I: np.ndarray, X: np.ndarray, P: np.ndarray, start: int, stop: int
               ) -> np.ndarray:
        """``(stop - start, N_FEATURES)``: the six steady accelerations, the envelope's (m/s^2), its time to go (s)."""
        out = np.empty((stop - start, N_FEATURES))
        _accelerations(S, I, X, P, self.forces, self.added_mass, self.constants, start, stop, out)
        v = S[start:stop, L.S_WV] * P[L.P_R]
        out[:, -1] = lookup(self.ttg_tables[start:stop], v, X[start:stop, L.X_VTARGET])
        return out


@njit(cache=True, error_model="numpy")
def _force(forces, mode, gear, v, dv):
    """The wheel force (N) of ``gear`` (1-based) in ``mode`` at ``v``, linear between grid points; 0 beyond."""
    x = v / dv
    j = int(x)
    n = forces.shape[2]
    if j < 0 or j >= n - 1:
        return 0.0
    f = x - j
    return forces[mode, gear - 1, j] * (1.0 - f) + forces[mode, gear - 1, j + 1] * f


@njit(cache=True, error_model="numpy")
def _accelerations(S, I, X, P, forces, added_mass, constants, start, stop, out):
    dv, g, rho, cda = constants[0], constants[1], constants[2], constants[3]
    for k in range(start, stop):
        v = S[k, L.S_WV] * P[L.P_R]
        mass, alpha, f_roll, phi = X[k, L.X_MASS], X[k, L.X_ALPHA], X[k, L.X_FROLL], X[k, L.X_PHI]
        cap = veh.adhesion_limit(phi, mass, g, alpha)
        load = veh.road_load(v, f_roll, mass, g, alpha, rho, cda)
        gear = I[k, L.I_PENDING]
        for j in range(len(_OFFSETS)):
            gg = min(max(gear + _OFFSETS[j], 1), N_GEARS)
            mode = _MODES[j]
            out[k - start, j] = (min(_force(forces, mode, gg, v, dv), cap) - load) / (mass + added_mass[mode, gg - 1])
        best = -np.inf
        for mode in range(2):
            for gg in range(1, N_GEARS + 1):
                a = (min(_force(forces, mode, gg, v, dv), cap) - load) / (mass + added_mass[mode, gg - 1])
                best = max(best, a)
        out[k - start, len(_OFFSETS)] = best


compile_cache.guard("tractive_features", (_force, _accelerations), (sys.modules[__name__], L, veh))
