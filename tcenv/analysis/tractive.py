"""Tractive characteristics (paper Figures 7-9).

Tractive force and dynamic factor per gear with the converter working and locked, the highest
speed on a grade, and the shift speeds.

All SI: speeds in m/s, forces in N, slope angles in rad. The tractive (dynamic) factor, the
paper's "tractive coefficient", is ``D = (F_wheel - F_aero) / (m*g)``; the steady acceleration
is ``a = (F_wheel - R(v)) / m_eq`` with the road load ``R`` and the equivalent mass ``m_eq`` of
``physics.vehicle``.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from tcenv.analysis.matching import MatchingResult, match
from tcenv.physics import vehicle as veh
from tcenv.physics.converter import Converter
from tcenv.physics.driveline import Driveline
from tcenv.physics.gearbox import gear_output_torque
from tcenv.physics.jit import elementwise


@dataclasses.dataclass(frozen=True)
class TractiveCurve:
    """One gear in one mode. Arrays over the engine (locked) or turbine (converter) speed grid.

    Attributes: gear (1-based), locked, v (m/s), force (wheel tractive force, N, before the
    adhesion limit), engine_speed (rad/s), dynamic_factor, acceleration (m/s^2, on the grade and
    soil given to ``tractive_curves``, with the wheel force capped by the adhesion limit when an
    ``adhesion`` coefficient is given), power_in (engine power, W).
    """

    gear: int
    locked: bool
    v: np.ndarray
    force: np.ndarray
    engine_speed: np.ndarray
    dynamic_factor: np.ndarray
    acceleration: np.ndarray
    power_in: np.ndarray


def _road(driveline: Driveline, v: np.ndarray, alpha: float, f_roll: float) -> np.ndarray:
    b = driveline.body
    return elementwise(lambda x: veh.road_load(x, f_roll, b.mass, b.gravity, alpha, b.air_density, b.drag_area), v)


def _adhesion_cap(driveline: Driveline, alpha: float, adhesion: float | None, mass: float | None = None) -> float:
    """The largest wheel force the tyres transmit (N; inf without an adhesion coefficient)."""
    b = driveline.body
    m = b.mass if mass is None else mass
    return np.inf if adhesion is None else float(veh.adhesion_limit(adhesion, m, b.gravity, alpha))


def _finish(driveline: Driveline, gear: int, locked: bool, v: np.ndarray, force: np.ndarray, w_e: np.ndarray,
            p_in: np.ndarray, alpha: float, f_roll: float, adhesion: float | None) -> TractiveCurve:
    b = driveline.body
    aero = elementwise(lambda x: veh.aero_drag(b.air_density, b.drag_area, x), v)
    ratio = driveline.gearbox.overall_ratio(gear)
    m_eq = float(veh.equivalent_mass(b.mass, b.wheel_radius, b.wheel_inertia, driveline.input_inertia,
                                     driveline.engine_node_inertia, ratio, locked))
    dyn = (force - aero) / (b.mass * b.gravity)
    pull = np.minimum(force, _adhesion_cap(driveline, alpha, adhesion))
    acc = (pull - _road(driveline, v, alpha, f_roll)) / m_eq
    return TractiveCurve(gear, locked, v, force, w_e, dyn, acc, p_in)


def full_throttle_matching(driveline: Driveline, converter: Converter | None = None, n: int = 160) -> MatchingResult:
    """Matching points over turbine speeds from stall to the governor's high idle (gear-independent)."""
    conv = converter or driveline.converter
    wt = np.linspace(0.0, driveline.engine.omega_high_idle * 0.999, n)
    return match(driveline.engine, conv, wt)


def converter_curve(driveline: Driveline, gear: int, alpha: float = 0.0, f_roll: float = 0.0,
                    converter: Converter | None = None, n: int = 160,
                    matching: MatchingResult | None = None, *, adhesion: float | None = None) -> TractiveCurve:
    """Full-throttle curve of ``gear`` with the converter working.

    ``converter`` overrides the preset's; ``matching`` from ``full_throttle_matching`` saves solving
    the matching again for each gear.
    """
    m = matching if matching is not None else full_throttle_matching(driveline, converter, n)
    ratio = driveline.gearbox.overall_ratio(gear)
    eta = driveline.gearbox.overall_efficiency(gear)
    ok = np.isfinite(m.omega_p) & (m.m_t > 0)
    wt, m_t, w_p, p_in = m.omega_t[ok], m.m_t[ok], m.omega_p[ok], m.p_in[ok]
    r = driveline.body.wheel_radius
    v = wt * r / ratio
    force = elementwise(lambda m: gear_output_torque(m, 1.0, ratio, eta), m_t) / r  # drive: power flows out
    return _finish(driveline, gear, False, v, force, w_p, p_in, alpha, f_roll, adhesion)


def locked_curve(driveline: Driveline, gear: int, alpha: float = 0.0, f_roll: float = 0.0,
                 n: int = 160, *, adhesion: float | None = None) -> TractiveCurve:
    """Full-throttle curve of ``gear`` with the lock-up clutch engaged (engine speed from idle to high idle)."""
    eng = driveline.engine
    ratio = driveline.gearbox.overall_ratio(gear)
    eta = driveline.gearbox.overall_efficiency(gear)
    w = np.linspace(eng.omega_idle, eng.omega_high_idle, n)
    m_e = eng.full_load_torque(w)
    r = driveline.body.wheel_radius
    v = w * r / ratio
    force = elementwise(lambda m: gear_output_torque(m, 1.0, ratio, eta), m_e) / r
    return _finish(driveline, gear, True, v, force, w, m_e * w, alpha, f_roll, adhesion)


def tractive_curves(driveline: Driveline, alpha: float = 0.0, f_roll: float = 0.0,
                    converter: Converter | None = None, n: int = 160, *,
                    adhesion: float | None = None) -> list[TractiveCurve]:
    """Converter and locked curves for every gear (converter curves first, gear 1 first)."""
    gears = range(1, driveline.gearbox.n_gears + 1)
    m = full_throttle_matching(driveline, converter, n)
    return [converter_curve(driveline, g, alpha, f_roll, converter, n, m, adhesion=adhesion) for g in gears] + [
        locked_curve(driveline, g, alpha, f_roll, n, adhesion=adhesion) for g in gears
    ]


@dataclasses.dataclass(frozen=True)
class SlopeSpeed:
    """Highest steady speed on a grade: ``v`` (m/s; 0 if the vehicle cannot climb), gear, mode."""

    v: float
    gear: int
    locked: bool
    adhesion_limited: bool


def _highest_crossing(v: np.ndarray, surplus: np.ndarray) -> float | None:
    """Highest speed where ``surplus`` goes from >= 0 to < 0 (linear between grid points).

    The curve end if it stays >= 0 there; None if it is never >= 0.
    """
    pos = surplus >= 0.0
    if not np.any(pos):
        return None
    k = int(np.nonzero(pos)[0][-1])
    if k == v.size - 1:
        return float(v[-1])
    s0, s1 = surplus[k], surplus[k + 1]
    return float(v[k] + (v[k + 1] - v[k]) * s0 / (s0 - s1))


def _best_slope_speed(driveline: Driveline, curves: list[TractiveCurve], mass: float, alpha: float, f_roll: float,
                      adhesion: float | None) -> SlopeSpeed:
    """Highest crossing of the (adhesion-capped) wheel force with the road load of a vehicle of ``mass``."""
    b = driveline.body
    cap = _adhesion_cap(driveline, alpha, adhesion, mass)
    best = SlopeSpeed(0.0, 0, False, False)
    for c in curves:
        load = veh.road_load(c.v, f_roll, mass, b.gravity, alpha, b.air_density, b.drag_area)
        v = _highest_crossing(c.v, np.minimum(c.force, cap) - load)
        if v is not None and v > best.v:
            best = SlopeSpeed(v, c.gear, c.locked, bool(np.any(c.force > cap)))
    return best


def slope_speed(driveline: Driveline, alpha: float, f_roll: float, adhesion: float | None = None,
                converter: Converter | None = None, curves: list[TractiveCurve] | None = None,
                n: int = 400) -> SlopeSpeed:
    """Highest steady full-throttle speed on slope ``alpha`` (rad) with rolling coefficient ``f_roll``.

    Over all gears and both modes (or the given ``curves``, e.g. from ``tractive_curves``, which
    saves recomputing them for many grades); the wheel force is capped by the adhesion limit
    when ``adhesion`` is given.
    """
    if curves is None:
        curves = tractive_curves(driveline, converter=converter, n=n)
    return _best_slope_speed(driveline, curves, driveline.body.mass, alpha, f_roll, adhesion)


class TopSpeed:
    """The highest steady full-throttle speed (m/s) for any vehicle mass, grade, soil and adhesion.

    One driveline, cheaply: the wheel-force curves depend on the driveline only and are computed once,
    so a call is a few array operations (the environment draws reachable random targets with it).
    Equal to ``slope_speed(driveline.with_mass(mass), alpha, f_roll, adhesion).v``.
    """

    def __init__(self, driveline: Driveline, converter: Converter | None = None, n: int = 400,
                 curves: list[TractiveCurve] | None = None) -> None:
        self.driveline = driveline
        # ``curves``: ``tractive_curves(driveline, converter=converter, n=n)`` computed already
        self.curves = curves if curves is not None else tractive_curves(driveline, converter=converter, n=n)

    def __call__(self, mass: float, alpha: float, f_roll: float, adhesion: float | None = None) -> float:
        return _best_slope_speed(self.driveline, self.curves, mass, alpha, f_roll, adhesion).v


class SteepestGrade:
    """The steepest slope (rad) on which full throttle holds a given speed, for any mass, soil and adhesion.

    The inverse of ``TopSpeed`` at one speed: the largest ``alpha`` with ``F(v) >= R(v, alpha)``, where
    ``F(v)`` is the best wheel force of all gears and modes at ``v`` (capped by the adhesion limit
    ``phi*m*g*cos(alpha)``) and ``R`` the road load of ``physics.vehicle``. Rolling and grade resistance,
    ``m*g*(f*cos(alpha) + sin(alpha)) = m*g*sqrt(1 + f^2)*sin(alpha + atan(f))``, give ``alpha`` in
    closed form; so does the adhesion cap, ``(phi - f)*cos(alpha) - sin(alpha) >= F_aero/(m*g)``. The
    environment draws a random episode's grade below it for a drawn target (``random_target_first_probability``).
    """

    def __init__(self, driveline: Driveline, converter: Converter | None = None, n: int = 400,
                 curves: list[TractiveCurve] | None = None) -> None:
        self.driveline = driveline
        curves = curves if curves is not None else tractive_curves(driveline, converter=converter, n=n)
        self._curves = [(c.v, c.force) for c in curves]

    def force(self, v: float) -> float:
        """The best full-throttle wheel force at speed ``v`` (m/s) over every gear and mode (N; 0 beyond them)."""
        inside = [float(np.interp(v, cv, cf)) for cv, cf in self._curves if cv[0] <= v <= cv[-1]]
        return max(inside, default=0.0)

    def __call__(self, mass: float, v: float, f_roll: float, adhesion: float | None = None) -> float:
        """The steepest slope (rad) that holds ``v`` (m/s): negative where only a downhill does, -inf where none."""
        b = self.driveline.body
        aero = veh.aero_drag(b.air_density, b.drag_area, v) / (mass * b.gravity)
        s = (self.force(v) / (mass * b.gravity) - aero) / math.hypot(1.0, f_roll)
        if s < -1.0:
            return -math.inf
        alpha = math.asin(min(s, 1.0)) - math.atan(f_roll)
        if adhesion is not None:
            # (phi - f)*cos(alpha) - sin(alpha) = R*cos(alpha + delta), R = hypot(1, phi - f), delta = atan2(1, phi - f)
            k = adhesion - f_roll
            r = math.hypot(1.0, k)
            if aero > r:
                return -math.inf
            alpha = min(alpha, math.acos(aero / r) - math.atan2(1.0, k))
        return alpha


def _first_crossing(v: np.ndarray, a: np.ndarray, v2: np.ndarray, a2: np.ndarray) -> float | None:
    """Lowest speed in the common range where curve 2 starts to exceed curve 1."""
    lo, hi = max(v[0], v2[0]), min(v[-1], v2[-1])
    if hi <= lo:
        return None
    grid = np.linspace(lo, hi, 2000)
    diff = np.interp(grid, v2, a2) - np.interp(grid, v, a)
    up = np.nonzero((diff[:-1] < 0.0) & (diff[1:] >= 0.0))[0]
    if diff[0] >= 0.0:
        return float(grid[0])
    if up.size == 0:
        return None
    k = int(up[0])
    return float(grid[k] + (grid[k + 1] - grid[k]) * (-diff[k]) / (diff[k + 1] - diff[k]))


@dataclasses.dataclass(frozen=True)
class ShiftSpeeds:
    """Shift points from the characteristics (m/s).

    ``lockup_v``: in gear 1, where the locked acceleration first exceeds the converter's;
    ``upshift_v[g-1]``: from gear g to g+1 (locked), where the accelerations cross, or the end of
    gear g's speed range if gear g stays better to its end (``upshift_at_range_end``).
    """

    lockup_v: float | None
    upshift_v: tuple[float, ...]
    upshift_at_range_end: tuple[bool, ...]


def shift_speeds(driveline: Driveline, alpha: float = 0.0, f_roll: float = 0.015,
                 converter: Converter | None = None, n: int = 400) -> ShiftSpeeds:
    """Lock-up speed and upshift speeds where adjacent accelerations cross (paper Figure 9)."""
    c1 = converter_curve(driveline, 1, alpha, f_roll, converter, n)
    l1 = locked_curve(driveline, 1, alpha, f_roll, n)
    lock_v = _first_crossing(c1.v, c1.acceleration, l1.v, l1.acceleration)
    ups: list[float] = []
    ends: list[bool] = []
    locked = [locked_curve(driveline, g, alpha, f_roll, n) for g in range(1, driveline.gearbox.n_gears + 1)]
    for lo_c, hi_c in itertools.pairwise(locked):
        v = _first_crossing(lo_c.v, lo_c.acceleration, hi_c.v, hi_c.acceleration)
        # a crossing at the very start of the overlap means the higher gear was better as soon as
        # it can run (it starts at idle speed); that is a real crossing of the curves too
        if v is None:
            ups.append(float(lo_c.v[-1]))
            ends.append(True)
        else:
            ups.append(v)
            ends.append(False)
    return ShiftSpeeds(lock_v, tuple(ups), tuple(ends))


@dataclasses.dataclass(frozen=True)
class EnvelopeSchedule:
    """The steady-state best gear and mode at every speed, as a full-throttle schedule (m/s).

    ``segments``: (from speed, gear, locked) where the best of all twelve curves changes, lowest first;
    ``lockup_v[g-1]``: the lowest speed where gear g with the lock-up engaged is best (inf: the converter
    works in gear g until the next upshift); ``upshift_v[g-1]``: where the best gear first rises above g
    (inf: never below the highest speed of the curves).
    """

    segments: tuple[tuple[float, int, bool], ...]
    lockup_v: tuple[float, ...]
    upshift_v: tuple[float, ...]


def envelope_schedule(driveline: Driveline, alpha: float = 0.0, f_roll: float = 0.015, adhesion: float | None = None,
                      converter: Converter | None = None, n: int = 400, n_grid: int = 1500) -> EnvelopeSchedule:
    """The upper envelope of the steady full-throttle accelerations of every gear in both modes.

    Unlike ``shift_speeds`` (adjacent locked gears, the paper's Figure 9), the converter mode competes
    in every gear: after an upshift the converter may out-pull the locked gear until the engine speed
    recovers. The wheel force is capped by the adhesion limit when ``adhesion`` is given. The best gear
    is made non-decreasing with speed (a schedule only upshifts).
    """
    curves = tractive_curves(driveline, alpha, f_roll, converter, n, adhesion=adhesion)
    v_hi = max(float(c.v[-1]) for c in curves)
    grid = np.linspace(0.0, v_hi, n_grid)
    acc = np.full((len(curves), grid.size), -np.inf)
    for i, c in enumerate(curves):
        inside = (grid >= c.v[0]) & (grid <= c.v[-1])
        acc[i, inside] = np.interp(grid[inside], c.v, c.acceleration)
    best = np.argmax(acc, axis=0)
    gear = np.maximum.accumulate(np.array([curves[k].gear for k in best]))
    # where the running gear was forced up, take that gear's better mode
    locked = np.array([bool(acc[gear[j] - 1 + driveline.gearbox.n_gears, j] >= acc[gear[j] - 1, j])
                       for j in range(grid.size)])
    segments: list[tuple[float, int, bool]] = []
    for j in range(grid.size):
        if not segments or (segments[-1][1], segments[-1][2]) != (int(gear[j]), bool(locked[j])):
            segments.append((float(grid[j]), int(gear[j]), bool(locked[j])))
    n_g = driveline.gearbox.n_gears
    lock_v = []
    for g in range(1, n_g + 1):
        hit = np.nonzero((gear == g) & locked)[0]
        lock_v.append(float(grid[hit[0]]) if hit.size else float("inf"))
    ups = []
    for g in range(1, n_g):
        hit = np.nonzero(gear > g)[0]
        ups.append(float(grid[hit[0]]) if hit.size else float("inf"))
    return EnvelopeSchedule(tuple(segments), tuple(lock_v), tuple(ups))


def holds_on_grade(driveline: Driveline, mass_kg: float, slope_rad: float, adhesion: float | None = None) -> bool:
    """Whether full throttle in 1st gear, converter working, holds the vehicle at rest on its slope.

    The wheel force at turbine stall (the converter curve at v = 0, capped by the tyres' adhesion when
    given) against the grade force ``m*g*sin(alpha)``. On such a scenario the TCU protections leave no
    command sequence that stalls the engine (``tests/sim/test_protections.py``).
    """
    curve = converter_curve(driveline, 1)
    force = min(float(curve.force[0]), _adhesion_cap(driveline, slope_rad, adhesion, mass_kg))
    return force >= float(veh.grade_force(mass_kg, driveline.body.gravity, slope_rad))
