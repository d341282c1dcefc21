"""Pack a driveline (physics objects) and its clutch settings into the kernel's flat arrays."""

from __future__ import annotations

from typing import Literal, TypeAlias

import numpy as np

from tcenv.config.driveline import ClutchConfig
from tcenv.physics.driveline import Driveline
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim import layout as L
from tcenv.units import RPM_TO_RAD_S

#: the TCU's rules (``Simulator(protections=...)``): none (False, v0's), the lock-up release and the upshift
#: refusal below the minimum engine speed (True, v1's), or those with the refusal lifted while the lock-up is
#: open and the gearbox input turns at or above the engine's rated speed ("governor"): the current gear is at
#: its top there, the engine on its governor line, and the open converter keeps the engine off the lug after
#: the upshift (a vehicle whose ratio step exceeds rated over minimum speed is otherwise held in the gear)
Protections: TypeAlias = bool | Literal["governor"]
PROTECTION_LEVELS: dict[Protections, float] = {False: L.PROTECT_OFF, True: L.PROTECT_ON,
                                                "governor": L.PROTECT_GOVERNOR}


def protection_rules(protections: object) -> Protections:
    """``protections`` as one of ``PROTECTION_LEVELS``' keys (a numpy bool as a bool); else a ValueError."""
    if isinstance(protections, (bool, np.bool_)):
        return bool(protections)
    if protections == "governor":
        return "governor"
    raise ValueError(f"protections = {protections!r} is unknown: allowed False, True or 'governor'")


#: the integrators: 0.12.0's fixed sub-step, or Heun's method with the step held to an error tolerance
INTEGRATORS = {"fixed": 0, "adaptive": 1}
MAX_SUBSTEP_RANGE_S = (0.001, 0.1)  # the adaptive integrator's largest sub-step, allowed range (s)
TOLERANCE_RANGE = (1e-8, 1e-2)  # its relative error tolerance per sub-step, allowed range
# the adaptive integrator's defaults: chosen on scripts/convergence.py's runs against the exact reference
# (docs/results.md, 0.13.0): at 3e-4 its errors are no larger than the fixed 5 ms step's (mean 0.016 %,
# largest 0.22 %), at 1e-3 the largest grew to 1.0 %; one sub-step may span the whole control period
ADAPTIVE_MAX_SUBSTEP_S = 0.1
ADAPTIVE_TOLERANCE = 3e-4


def pack(driveline: Driveline, clutches: ClutchConfig, substep_s: float, protections: Protections = False,
         integrator: str = "fixed", max_substep_s: float = ADAPTIVE_MAX_SUBSTEP_S,
         tolerance: float = ADAPTIVE_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(P, T)``: float parameters and concatenated tables (see ``tcenv.sim.layout``).

    ``protections``: the TCU's lock-up release and upshift refusal below ``clutches.min_engine_speed_rpm``
    (``Protections``).
    ``integrator``: ``"fixed"`` (sub-steps of ``substep_s``) or ``"adaptive"`` (the first sub-step
    ``substep_s``, then as long as ``tolerance`` allows, up to ``max_substep_s``; see ``tcenv.sim.kernel``).
    """
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator = {integrator!r} is unknown: allowed one of {sorted(INTEGRATORS)}")
    lo, hi = MAX_SUBSTEP_RANGE_S
    if not (lo <= max_substep_s <= hi and max_substep_s >= substep_s):
        raise ValueError(f"max_substep_s = {max_substep_s!r} is out of range: allowed {lo} <= max_substep_s <= {hi} s "
                         f"and >= substep_s = {substep_s}")
    lo, hi = TOLERANCE_RANGE
    if not (lo <= tolerance <= hi):
        raise ValueError(f"tolerance = {tolerance!r} is out of range: allowed {lo} <= tolerance <= {hi}")
    # above ~10 ms the explicit sub-step no longer resolves the lock-up/turbine dynamics
    # (20 ms misses the reference acceleration time by 15 %, 10 ms by 0.1 %)
    if not (1e-4 <= substep_s <= 0.01):
        raise ValueError(f"substep_s = {substep_s!r} is out of range: allowed 0.0001 <= substep_s <= 0.01 s")
    e = driveline.engine.params
    c = driveline.converter.params
    gb = driveline.gearbox
    body = driveline.body
    if gb.n_gears != N_GEARS:
        raise ValueError(f"the simulator needs a {N_GEARS}-speed gearbox, got {gb.n_gears} gears")
    P = np.zeros(L.NP)
    tables: list[np.ndarray] = []
    offset = 0

    def table(slot: int, arr: np.ndarray) -> None:
        nonlocal offset
        a = np.ascontiguousarray(arr, dtype=float)
        P[slot] = offset
        P[slot + 1] = a.size
        tables.append(a)
        offset += a.size

    P[L.P_E_KIND], P[L.P_E_PMAX], P[L.P_E_WR] = e.kind, e.p_max, e.omega_rated
    P[L.P_E_A], P[L.P_E_B], P[L.P_E_C], P[L.P_E_WCUT] = e.a, e.b, e.c, e.omega_cutoff
    P[L.P_E_TABMODE], P[L.P_E_WIDLE], P[L.P_E_IDLEBAND] = e.tab_mode, e.omega_idle, e.idle_band
    P[L.P_E_WSTALL] = driveline.engine.omega_stall
    P[L.P_E_ETAIND], P[L.P_E_LHV] = driveline.engine.eta_indicated, driveline.engine.lhv
    table(L.P_T_EW, e.tab_w)
    table(L.P_T_EM, e.tab_m)
    table(L.P_T_ED, e.tab_d)
    table(L.P_T_FW, e.fr_w)
    table(L.P_T_FM, e.fr_m)

    P[L.P_C_KIND], P[L.P_C_ETA1], P[L.P_C_I1], P[L.P_C_KH0] = c.kind, c.eta1, c.i1, c.kh0
    P[L.P_C_CCPL], P[L.P_C_ABS], P[L.P_C_K0] = c.c_cpl, c.absorption, c.k0
    P[L.P_C_KHMODE], P[L.P_C_KMODE] = c.kh_mode, c.k_mode
    table(L.P_T_CKHI, c.tab_kh_i)
    table(L.P_T_CKH, c.tab_kh)
    table(L.P_T_CKHD, c.tab_kh_d)
    table(L.P_T_CKI, c.tab_k_i)
    table(L.P_T_CINV, c.tab_invk)
    table(L.P_T_CINVD, c.tab_invk_d)

    P[L.P_J_E] = driveline.engine_node_inertia
    P[L.P_J_T] = driveline.input_inertia
    P[L.P_J_W] = body.wheel_inertia
    P[L.P_R], P[L.P_CDA], P[L.P_RHO], P[L.P_G] = body.wheel_radius, body.drag_area, body.air_density, body.gravity
    P[L.P_I0], P[L.P_ETA0] = gb.final_drive, gb.final_drive_efficiency
    P[L.P_RATIO:L.P_RATIO + N_GEARS] = gb.ratios
    P[L.P_ETA:L.P_ETA + N_GEARS] = gb.efficiencies
    P[L.P_LU_CAP] = clutches.lockup_capacity_nm
    P[L.P_LU_TON], P[L.P_LU_TOFF] = clutches.lockup_engage_s, clutches.lockup_release_s
    P[L.P_SH_CAP], P[L.P_SH_T] = clutches.shift_capacity_nm, clutches.shift_ramp_s
    P[L.P_W_MAX] = clutches.max_engine_speed_rpm * RPM_TO_RAD_S
    P[L.P_PROTECT] = PROTECTION_LEVELS[protection_rules(protections)]
    P[L.P_W_MIN] = clutches.min_engine_speed_rpm * RPM_TO_RAD_S
    P[L.P_H] = substep_s
    P[L.P_INTEGRATOR] = INTEGRATORS[integrator]
    P[L.P_H_MAX] = max_substep_s
    P[L.P_TOL] = tolerance
    P[L.P_N_GEARS] = gb.n_gears
    T = np.concatenate(tables) if tables else np.zeros(0)
    P.setflags(write=False)
    T.setflags(write=False)
    return P, T
