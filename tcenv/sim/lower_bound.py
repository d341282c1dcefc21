"""A certified lower bound on a scenario's time to the target speed: no command sequence is faster.

The simulator's driveline is relaxed to a vehicle whose every loss is dropped but one that cannot be
(``docs/design.md``, section "The bracket"):

- the engine delivers at most ``P_max``, the largest full-load power of its curve (any throttle, any
  speed: the fuelled torque is ``throttle * full fuel``, the friction only subtracts);
- the converter, the clutches and the tyre only dissipate (each passes on at most the power it takes
  in), and the gear mesh passes on at most ``eta_max`` of it, the best overall efficiency of the
  gears (``tcenv.physics.gearbox``: ``1/eta`` when power flows back); so the ratio between engine
  and wheels is free and lossless but for ``eta_max``;
- the rotating masses (engine + impeller, turbine, wheels) are a reservoir of energy
  ``R = eta_max (KE_e + KE_t) + KE_w >= 0`` which the relaxed vehicle may fill and spend at any
  rate, starting from its kinetic energy at the start; their inertia is not carried with the vehicle;
- the tractive force is capped by the tyre's adhesion ``phi m g cos(alpha)`` (the capacity of the
  simulator's tyre coupling);
- the road loads are bounded from below on each speed interval.

The relaxed problem is solved on a speed grid ``v_0 < ... < v_n = v_target`` by a linear program over
the time ``t_i`` spent between the last passages of ``v_i`` and ``v_(i+1)`` and the reservoir's
cumulative draw ``s_i`` (``scipy.optimize.linprog``, HiGHS). After the last passage of ``v_i`` the
vehicle stays above ``v_i``, so on interval ``i``:

- force: ``m (v_(i+1) - v_i) <= (F_cap - F_rg - D(v_i)) t_i``;
- energy: ``m/2 (v_(i+1)^2 - v_i^2) + W_i t_i <= eta_max P_max t_i + (s_i - s_(i-1))``, with ``W_i``
  the least resistive power above ``v_i`` (``F_rg`` rolling + grade force, ``D`` aero drag);
- reservoir: ``s_i <= R_0 + c_0 t_rest``, where ``t_rest`` is the time before the last passage of the
  start speed, in which the reservoir can be filled at most at ``c_0``.

Every constraint is one that each simulated run satisfies, so the LP's optimum is below every run's
time; the grid only loosens it, and the result is rounded down by a margin that covers the solver's
tolerance.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import csr_matrix

from tcenv.config.driveline import DrivelineConfig
from tcenv.config.scenario import Scenario
from tcenv.physics.driveline import kinetic_energy
from tcenv.physics.vehicle import adhesion_limit, aero_drag, grade_force, rolling_resistance
from tcenv.sim.simulator import Simulator

#: speed intervals of the LP's grid (its optimum converges to the relaxed problem's from below)
GRID_INTERVALS = 400
#: engine-speed samples for the largest full-load power, over [0, POWER_SPAN x rated speed]
POWER_SAMPLES = 20_001
POWER_SPAN = 3.0
#: relative and absolute (s) margins by which the LP's optimum is rounded down (HiGHS's tolerances are 1e-7)
ROUND_DOWN_REL = 1e-5
ROUND_DOWN_ABS_S = 1e-4


@dataclasses.dataclass(frozen=True)
class Relaxation:
    """The numbers of the relaxed vehicle of one scenario (SI)."""

    mass_kg: float
    p_max_w: float  # the engine's largest full-load power
    eta_max: float  # best overall mesh efficiency
    f_cap_n: float  # adhesion limit of the tractive force
    f_rg_n: float  # rolling + grade force while moving (negative downhill)
    rho_cda: float  # air density x drag area, kg/m
    reservoir0_j: float  # the rotating masses' energy at the start, weighted as in the reservoir
    v_start_m_s: float
    v_target_m_s: float


def max_full_load_power(config: DrivelineConfig) -> float:
    """An upper bound (W) on the engine's full-load power at any speed.

    A fine grid's maximum plus the most the curve can rise between two samples (twice its steepest
    sampled slope times the spacing).
    """
    key = json.dumps(config.to_mapping(), sort_keys=True)  # the config holds lists: not hashable itself
    if key not in _MAX_POWER_W:
        engine = config.build().engine
        w = np.linspace(0.0, POWER_SPAN * engine.omega_rated, POWER_SAMPLES)
        p = engine.full_load_power(w)
        if p[-1] > 0.0:
            raise ValueError(f"the engine still delivers power at {POWER_SPAN} x its rated speed: no power bound")
        step = w[1] - w[0]
        slope = float(np.max(np.abs(np.diff(p)))) / step
        _MAX_POWER_W[key] = float(np.max(p)) + 2.0 * slope * step
    return _MAX_POWER_W[key]


#: ``max_full_load_power`` per preset (by its mapping): the grid is the bound's dearest part
_MAX_POWER_W: dict[str, float] = {}


def relaxation(config: DrivelineConfig, scenario: Scenario) -> Relaxation:
    """The relaxed vehicle of ``scenario`` (its start state read off the simulator's own reset)."""
    sim = Simulator(config, n=1)
    sim.reset([scenario])
    d, ro, cond = sim.driveline, sim.readout(), sim.conditions(0)
    gb, body = d.gearbox, d.body
    eta_max = max(gb.overall_efficiency(g) for g in range(1, gb.n_gears + 1))
    mass, alpha, g = cond.mass_kg, cond.slope_rad, body.gravity
    w_e, w_t, w_w = float(ro.engine_speed[0]), float(ro.turbine_speed[0]), float(ro.wheel_speed[0])
    # the reservoir eta_max (KE_e + KE_t) + KE_w, the kinetic energies by the simulator's own formula
    ke_et = kinetic_energy(d.engine_node_inertia, d.input_inertia, 0.0, body.wheel_radius, 0.0, w_e, w_t, 0.0, 0.0)
    ke_w = kinetic_energy(0.0, 0.0, body.wheel_inertia, body.wheel_radius, 0.0, 0.0, 0.0, w_w, 0.0)
    return Relaxation(
        mass_kg=mass, p_max_w=max_full_load_power(config), eta_max=float(eta_max),
        f_cap_n=float(adhesion_limit(cond.adhesion, mass, g, alpha)),
        f_rg_n=float(rolling_resistance(cond.rolling_coefficient, mass, g, alpha) + grade_force(mass, g, alpha)),
        rho_cda=body.air_density * body.drag_area, reservoir0_j=float(eta_max * ke_et + ke_w),
        v_start_m_s=float(ro.speed[0]), v_target_m_s=float(ro.target_speed[0]))


def lower_bound_s(config: DrivelineConfig, scenario: Scenario, intervals: int = GRID_INTERVALS) -> float:
    """A time (s) below that of every command sequence to ``scenario``'s target speed (inf: unreachable).

    See the module docstring for the relaxation and the linear program.
    """
    rx = relaxation(config, scenario)
    return bound_of_relaxation(rx, intervals)


def bound_of_relaxation(rx: Relaxation, intervals: int = GRID_INTERVALS) -> float:
    """The LP's optimum for a relaxed vehicle, rounded down (s); inf where the target is unreachable."""
    if rx.v_target_m_s <= rx.v_start_m_s:
        return 0.0
    n = int(intervals)
    v = np.linspace(rx.v_start_m_s, rx.v_target_m_s, n + 1)
    lo, dv = v[:-1], np.diff(v)
    m = rx.mass_kg
    drag = np.array([aero_drag(1.0, rx.rho_cda, x) for x in lo])  # aero_drag(rho, CdA, v) with rho*CdA folded
    net_force = rx.f_cap_n - rx.f_rg_n - drag
    if np.any(net_force <= 0.0):
        return math.inf  # the adhesion limit does not beat the road loads: no run accelerates through
    a_min = m * dv / net_force  # force-limited time of each interval
    # least resistive power above v_i (below the target): grade and rolling, and aero at v_i
    w_res = rx.f_rg_n * (lo if rx.f_rg_n >= 0.0 else np.full(n, rx.v_target_m_s)) + drag * lo
    c = rx.eta_max * rx.p_max_w - w_res
    dk = 0.5 * m * (v[1:] ** 2 - lo**2)
    c_rest = rx.eta_max * rx.p_max_w + max(0.0, -rx.f_rg_n) * rx.v_target_m_s
    # variables: t_rest, t_0..t_(n-1), s_0..s_(n-1); minimise the total time
    nv = 1 + 2 * n
    cost = np.concatenate([[1.0], np.ones(n), np.zeros(n)])
    rows, cols, vals = [], [], []
    b_ub = []
    for i in range(n):  # energy: -(c_i t_i + s_i - s_(i-1)) <= -dK_i
        rows += [i, i]
        cols += [1 + i, 1 + n + i]
        vals += [-c[i], -1.0]
        if i > 0:
            rows.append(i)
            cols.append(1 + n + i - 1)
            vals.append(1.0)
        b_ub.append(-dk[i])
    for i in range(n):  # reservoir: s_i - c_rest t_rest <= R_0
        rows += [n + i, n + i]
        cols += [1 + n + i, 0]
        vals += [1.0, -c_rest]
        b_ub.append(rx.reservoir0_j)
    a_ub = csr_matrix((vals, (rows, cols)), shape=(2 * n, nv))
    bounds = [(0.0, None)] + [(float(a), None) for a in a_min] + [(None, None)] * n
    res = linprog(cost, A_ub=a_ub, b_ub=np.array(b_ub), bounds=bounds, method="highs")
    if res.status != 0:
        raise RuntimeError(f"the lower bound's linear program failed: {res.message}")
    return max(0.0, float(res.fun) * (1.0 - ROUND_DOWN_REL) - ROUND_DOWN_ABS_S)
