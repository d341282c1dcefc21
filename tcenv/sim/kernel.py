"""The compiled time-domain kernel of the driveline (numba).

Four rotating nodes: engine + impeller (E), turbine + gearbox input (T), wheels (W) and the
vehicle mass as an equivalent inertia ``m*r^2`` at wheel speed (V). Links between them, each a
friction coupling that is either stuck (rigid; carries what keeps its speeds equal, up to its
capacity) or slipping (carries its capacity against the slip):

- LU: lock-up clutch E-T (in parallel with the converter torques);
- A, B: the gear clutches T-W at their overall ratios; A is the engaged (during a shift the
  offgoing) gear, B the oncoming gear of a shift; the gear mesh behind each has its efficiency
  by direction of power flow;
- TY: tyre W-V, capacity ``phi*m*g*cos(alpha)*r`` (adhesion);
- HO: V-ground, rolling resistance while moving and a one-sided hill holder at rest: it holds the
  vehicle against rolling back with any force, against moving forward up to the static rolling
  resistance.

Stuck links join nodes into rigid clusters whose accelerations and internal link torques follow
from one linear recursion along the chain (``_solve``); a stuck link whose required torque exceeds
its capacity is released (the most overloaded first) and the chain solved again (``_settle``).
Each sub-step is Heun's method (RK2) with the link states fixed; when a slipping link's slip
changes sign inside a sub-step the step is cut at the crossing (linear in the slip) and the link
tested for sticking, so stick/slip transitions are located within a sub-step. No speed jumps.

Every formula comes from ``tcenv.physics`` (engine, converter, gearbox, vehicle), inlined.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from tcenv.physics.converter_formulas import converter_torques
from tcenv.physics.driveline import kinetic_energy
from tcenv.physics.engine import engine_torques, fuel_mass_rate
from tcenv.physics.gearbox import efficiency_factor
from tcenv.physics.jit import jitable, jitable_inline
from tcenv.physics.vehicle import adhesion_limit, aero_drag, grade_force, rolling_resistance
from tcenv.sim.borrow import borrowed
from tcenv.sim.layout import (
    I_A_RELEASED,
    I_DIR,
    I_FROZEN,
    I_GA,
    I_GB,
    I_LU_CMD,
    I_OVERRIDDEN,
    I_PENDING,
    I_QUEUED,
    I_REJECTED,
    I_SHIFTS,
    I_STALLED,
    I_STUCK,
    L_A,
    L_B,
    L_HO,
    L_LU,
    L_TY,
    N_LINKS,
    P_C_ABS,
    P_C_CCPL,
    P_C_ETA1,
    P_C_I1,
    P_C_K0,
    P_C_KH0,
    P_C_KHMODE,
    P_C_KIND,
    P_C_KMODE,
    P_CDA,
    P_E_A,
    P_E_B,
    P_E_C,
    P_E_ETAIND,
    P_E_IDLEBAND,
    P_E_KIND,
    P_E_LHV,
    P_E_PMAX,
    P_E_TABMODE,
    P_E_WCUT,
    P_E_WIDLE,
    P_E_WR,
    P_E_WSTALL,
    P_ETA,
    P_ETA0,
    P_G,
    P_H,
    P_I0,
    P_J_E,
    P_J_T,
    P_J_W,
    P_LU_CAP,
    P_LU_TOFF,
    P_LU_TON,
    P_PROTECT,
    P_R,
    P_RATIO,
    P_RHO,
    P_SH_CAP,
    P_SH_T,
    P_T_CINV,
    P_T_CINVD,
    P_T_CKH,
    P_T_CKHD,
    P_T_CKHI,
    P_T_CKI,
    P_T_ED,
    P_T_EM,
    P_T_EW,
    P_T_FM,
    P_T_FW,
    P_W_MAX,
    P_W_MIN,
    S_ACC,
    S_AF,
    S_BF,
    S_DIST,
    S_F_TRACT,
    S_FUEL,
    S_FUEL_RATE,
    S_L_AERO,
    S_L_CLUTCH,
    S_L_CONV,
    S_L_LU,
    S_L_MESH,
    S_L_ROLL,
    S_L_TYRE,
    S_LUF,
    S_M_ENG,
    S_M_LU,
    S_M_P,
    S_M_T,
    S_T,
    S_T_TARGET,
    S_THROTTLE,
    S_W_ENG,
    S_WE,
    S_WT,
    S_WV,
    S_WW,
    U_GEAR,
    U_LOCKUP,
    U_THROTTLE,
    X_ALPHA,
    X_FROLL,
    X_MASS,
    X_PHI,
    X_VTARGET,
    columns,
)

EPS_SLIP = 1e-3  # rad/s: a slip this small counts as zero (a link may stick)
# work array layout (per vehicle): node inertia, torque, link ratio, efficiency factor,
# recursion coefficients, kappa, accelerations, link torques
N_NODES = 4  # engine + impeller, turbine + gearbox input, wheels, vehicle
W_FIELDS = (("W_J", N_NODES), ("W_TAU", N_NODES), ("W_RHO", N_NODES), ("W_E", N_NODES), ("W_CA", N_NODES),
            ("W_CB", N_NODES), ("W_KAP", N_NODES), ("W_ACC", N_NODES), ("W_M", N_LINKS))
W_INDEX, NW = columns(W_FIELDS)
W_J, W_TAU, W_RHO, W_E, W_CA, W_CB, W_KAP, W_ACC, W_M = W_INDEX.values()


@jitable
def _tab(T, P, k):
    off = int(P[k])
    return T[off:off + int(P[k + 1])]


@jitable
def _engine(w_e, thr, P, T):
    return engine_torques(
        w_e, thr, int(P[P_E_KIND]), P[P_E_PMAX], P[P_E_WR], P[P_E_A], P[P_E_B], P[P_E_C], P[P_E_WCUT],
        _tab(T, P, P_T_EW), _tab(T, P, P_T_EM), _tab(T, P, P_T_ED), int(P[P_E_TABMODE]),
        _tab(T, P, P_T_FW), _tab(T, P, P_T_FM), P[P_E_WIDLE], P[P_E_IDLEBAND],
    )


@jitable
def _converter(w_e, w_t, P, T):
    return converter_torques(
        w_e, w_t, int(P[P_C_KIND]), P[P_C_ETA1], P[P_C_I1], P[P_C_KH0], P[P_C_CCPL], int(P[P_C_ABS]), P[P_C_K0],
        _tab(T, P, P_T_CKHI), _tab(T, P, P_T_CKH), _tab(T, P, P_T_CKHD), int(P[P_C_KHMODE]),
        _tab(T, P, P_T_CKI), _tab(T, P, P_T_CINV), _tab(T, P, P_T_CINVD), int(P[P_C_KMODE]),
    )


@jitable
def _sgn(x):
    return 1.0 if x >= 0.0 else -1.0


@jitable
def _ratio(P, g):
    return P[P_RATIO + g - 1] * P[P_I0]


@jitable
def _eta(P, g):
    return P[P_ETA + g - 1] * P[P_ETA0]


@jitable
def _solve(w_e, w_t, w_w, w_v, thr, c_lu, c_a, c_b, c_y, c_h, g_a, g_b, Irow, X, P, T, wk):
    """Node accelerations and link torques for fixed link states (stuck flags in ``Irow``).

    Fills ``wk[W_ACC:W_ACC+4]`` (rad/s^2) and ``wk[W_M:W_M+5]`` (link torques, N*m, from the upper
    to the lower node, at the upper node) and returns
    ``(m_eng, m_fuelled, m_p, m_t, e_a, e_b)`` (the gear efficiency factors used).
    """
    r = P[P_R]
    mass = X[X_MASS]
    alpha = X[X_ALPHA]
    g = P[P_G]
    m_eng, m_fuel = _engine(w_e, thr, P, T)
    m_p, m_t = _converter(w_e, w_t, P, T)
    r_a = _ratio(P, g_a)
    eta_a = _eta(P, g_a)
    r_b = _ratio(P, g_b) if g_b > 0 else 0.0
    eta_b = _eta(P, g_b) if g_b > 0 else 1.0

    wk[W_J + 0] = P[P_J_E]
    wk[W_J + 1] = P[P_J_T]
    wk[W_J + 2] = P[P_J_W]
    wk[W_J + 3] = mass * r * r
    tau_e = m_eng - m_p
    tau_t = m_t
    tau_w = 0.0
    v = w_v * r
    tau_v = -(grade_force(mass, g, alpha) + aero_drag(P[P_RHO], P[P_CDA], v)) * r

    st_lu = Irow[I_STUCK + L_LU]
    st_a = Irow[I_STUCK + L_A]
    st_b = Irow[I_STUCK + L_B]
    st_y = Irow[I_STUCK + L_TY]
    st_h = Irow[I_STUCK + L_HO]
    m_lu = 0.0
    m_a = 0.0
    m_b = 0.0
    m_y = 0.0
    m_h = 0.0
    e_a = eta_a
    e_b = eta_b
    # slipping links act as known torques on their two nodes, in the direction their slip had at
    # the start of the sub-step (the predictor of Heun's method must not flip it)
    if st_lu == 0:
        m_lu = c_lu * Irow[I_DIR + L_LU]
        tau_e -= m_lu
        tau_t += m_lu
    if st_a == 0:
        m_a = c_a * Irow[I_DIR + L_A]
        e_a = efficiency_factor(m_a, w_t, eta_a)
        tau_t -= m_a
        tau_w += r_a * e_a * m_a
    if g_b > 0 and st_b == 0:
        m_b = c_b * Irow[I_DIR + L_B]
        e_b = efficiency_factor(m_b, w_t, eta_b)
        tau_t -= m_b
        tau_w += r_b * e_b * m_b
    if st_y == 0:
        m_y = c_y * Irow[I_DIR + L_TY]
        tau_w -= m_y
        tau_v += m_y
    if st_h == 0:
        m_h = c_h * Irow[I_DIR + L_HO]
        tau_v -= m_h
    wk[W_TAU + 0] = tau_e
    wk[W_TAU + 1] = tau_t
    wk[W_TAU + 2] = tau_w
    wk[W_TAU + 3] = tau_v

    # the chain E -0- T -1- W -2- V -ground: link 1 is whichever gear clutch is stuck
    gear_stuck = st_a == 1 or (g_b > 0 and st_b == 1)
    r_g = r_a if st_a == 1 else r_b
    eta_g = eta_a if st_a == 1 else eta_b
    wk[W_RHO + 0] = 1.0
    wk[W_RHO + 1] = r_g
    wk[W_RHO + 2] = 1.0
    s0 = st_lu == 1
    s1 = gear_stuck
    s2 = st_y == 1
    grounded = st_h == 1
    m_g = 0.0
    for attempt in range(2):
        e_g = eta_g if attempt == 0 else 1.0 / eta_g
        if attempt == 1 and not s1:
            break
        wk[W_E + 0] = 1.0
        wk[W_E + 1] = e_g
        wk[W_E + 2] = 1.0
        k = 0
        while k < 4:
            b = k
            while b < 3 and ((b == 0 and s0) or (b == 1 and s1) or (b == 2 and s2)):
                b += 1
            # cluster k..b; kinematic factors to node b
            wk[W_KAP + b] = 1.0
            j = b - 1
            while j >= k:
                wk[W_KAP + j] = wk[W_RHO + j] * wk[W_KAP + j + 1]
                j -= 1
            # link torques M_j = CA_j + CB_j * acc_b for the stuck links j = k..b-1
            ca = 0.0
            cb = 0.0
            for j in range(k, b):
                inc_a = 0.0
                inc_b = 0.0
                if j > k:
                    inc_a = wk[W_RHO + j - 1] * wk[W_E + j - 1] * wk[W_CA + j - 1]
                    inc_b = wk[W_RHO + j - 1] * wk[W_E + j - 1] * wk[W_CB + j - 1]
                ca = wk[W_TAU + j] + inc_a
                cb = inc_b - wk[W_J + j] * wk[W_KAP + j]
                wk[W_CA + j] = ca
                wk[W_CB + j] = cb
            top_a = wk[W_TAU + b]
            top_b = wk[W_J + b]
            if b > k:
                f = wk[W_RHO + b - 1] * wk[W_E + b - 1]
                top_a += f * wk[W_CA + b - 1]
                top_b -= f * wk[W_CB + b - 1]
            if b == 3 and grounded:
                acc_b = 0.0
                m_h = top_a  # what the holder must carry
            else:
                acc_b = top_a / top_b
            for j in range(k, b + 1):
                wk[W_ACC + j] = wk[W_KAP + j] * acc_b
            for j in range(k, b):
                mj = wk[W_CA + j] + wk[W_CB + j] * acc_b
                if j == 0:
                    m_lu = mj
                elif j == 1:
                    m_g = mj
                else:
                    m_y = mj
            k = b + 1
        # the gear efficiency applies by the direction of power flow through the stuck gear
        if not s1 or m_g * w_t >= 0.0 or attempt == 1:
            break
    if s1:
        if st_a == 1:
            m_a = m_g
            e_a = efficiency_factor(m_g, w_t, eta_a)
        else:
            m_b = m_g
            e_b = efficiency_factor(m_g, w_t, eta_b)
    wk[W_M + L_LU] = m_lu
    wk[W_M + L_A] = m_a
    wk[W_M + L_B] = m_b
    wk[W_M + L_TY] = m_y
    wk[W_M + L_HO] = m_h
    return m_eng, m_fuel, m_p, m_t, e_a, e_b


@jitable
def _capacities(luf, af, bf, X, P):
    g = P[P_G]
    r = P[P_R]
    mass = X[X_MASS]
    alpha = X[X_ALPHA]
    c_y = adhesion_limit(X[X_PHI], mass, g, alpha) * r
    c_h = rolling_resistance(X[X_FROLL], mass, g, alpha) * r
    return luf * P[P_LU_CAP], af * P[P_SH_CAP], bf * P[P_SH_CAP], c_y, c_h


@jitable
def _settle(w_e, w_t, w_w, w_v, thr, caps, g_a, g_b, Irow, X, P, T, wk):
    """Solve; release the most overloaded stuck link and solve again until every stuck link holds."""
    c_lu, c_a, c_b, c_y, c_h = caps
    out = _solve(w_e, w_t, w_w, w_v, thr, c_lu, c_a, c_b, c_y, c_h, g_a, g_b, Irow, X, P, T, wk)
    for _ in range(N_LINKS + 1):  # each pass releases one link; one more finds them all holding
        worst = -1
        worst_ratio = 1.0 + 1e-9
        for link in range(N_LINKS):
            if Irow[I_STUCK + link] == 0:
                continue
            m = wk[W_M + link]
            if link == L_HO:
                demand = m if m > 0.0 else 0.0  # the holder never lets the vehicle roll back
            else:
                demand = abs(m)
            cap = caps[link]
            ratio = demand / cap if cap > 0.0 else (math.inf if demand > 1e-9 else 0.0)
            if ratio > worst_ratio:
                worst_ratio = ratio
                worst = link
        if worst < 0:
            break
        Irow[I_STUCK + worst] = 0
        Irow[I_DIR + worst] = 1 if wk[W_M + worst] >= 0.0 else -1
        if worst == L_A and g_b > 0:
            Irow[I_A_RELEASED] = 1
        out = _solve(w_e, w_t, w_w, w_v, thr, c_lu, c_a, c_b, c_y, c_h, g_a, g_b, Irow, X, P, T, wk)
    return out


@jitable
def _slips(w_e, w_t, w_w, w_v, g_a, g_b, P):
    r_b = _ratio(P, g_b) if g_b > 0 else 0.0
    return w_e - w_t, w_t - _ratio(P, g_a) * w_w, w_t - r_b * w_w, w_w - w_v, w_v


@jitable
def _may_stick(link, luf, af, g_b, Irow):
    if link == L_LU:
        return luf > 0.0
    if link == L_A:
        return af > 0.0 and Irow[I_A_RELEASED] == 0
    if link == L_B:
        return g_b > 0 and Irow[I_STUCK + L_A] == 0
    return True


@jitable
def _ramp(luf, af, bf, lu_cmd, g_b, h, P):
    if lu_cmd == 1:
        luf = min(luf + h / P[P_LU_TON], 1.0)
    else:
        luf = max(luf - h / P[P_LU_TOFF], 0.0)
    if g_b > 0:
        af = max(af - h / P[P_SH_T], 0.0)
        bf = min(bf + h / P[P_SH_T], 1.0)
    else:
        af = min(af + h / P[P_SH_T], 1.0)
    return luf, af, bf


@jitable
def _start_shift_if_wanted(Srow, Irow, P):
    """Start the shift to the pending gear, unless a shift is running or the gear is refused.

    A downshift that would over-speed the engine is always refused; with the TCU protections on
    (``P_PROTECT``), so is an upshift that would put the gearbox input below the minimum engine speed.
    """
    g_a = Irow[I_GA]
    if Irow[I_GB] != 0 or Irow[I_PENDING] == g_a:
        return
    target = Irow[I_PENDING]
    w_in = _ratio(P, target) * Srow[S_WW]  # gearbox input speed in the new gear (rad/s)
    over_speed = target < g_a and w_in > P[P_W_MAX]
    under_speed = target > g_a and P[P_PROTECT] != 0.0 and w_in < P[P_W_MIN]
    if over_speed or under_speed:
        Irow[I_REJECTED] += 1
        Irow[I_PENDING] = g_a
        return
    Irow[I_GB] = target
    Srow[S_BF] = 0.0
    Irow[I_STUCK + L_B] = 0
    Irow[I_DIR + L_B] = 1 if target > g_a else -1
    Irow[I_A_RELEASED] = 0


@jitable
def _take_commands(Srow, Irow, Urow):
    """Record one control period's commands; returns ``(lock-up command, throttle)``."""
    target = int(Urow[U_GEAR])
    if Irow[I_GB] != 0 and target != Irow[I_GB] and target != Irow[I_PENDING]:
        Irow[I_QUEUED] += 1
    Irow[I_PENDING] = target
    lu_cmd = int(Urow[U_LOCKUP])
    Irow[I_LU_CMD] = lu_cmd
    thr = Urow[U_THROTTLE]
    Srow[S_THROTTLE] = thr
    return lu_cmd, thr


@jitable
def _protected_lockup(lu_cmd, w_t, P):
    """The lock-up command the clutch gets: with the TCU protections on, none below the minimum speed.

    A lock-up clutch that holds drags the engine to the turbine speed, so it is released (or not
    engaged) while the turbine turns slower than ``P_W_MIN``.
    """
    if lu_cmd == 1 and P[P_PROTECT] != 0.0 and w_t < P[P_W_MIN]:
        return 0
    return lu_cmd


@jitable
def _release_spent_links(luf, af, g_b, Irow):
    """A clutch whose capacity ramp has reached zero slips (the offgoing one is then released for good)."""
    if luf <= 0.0:
        Irow[I_STUCK + L_LU] = 0
    if g_b > 0 and af <= 0.0 and Irow[I_STUCK + L_A] == 1:
        Irow[I_STUCK + L_A] = 0
        Irow[I_A_RELEASED] = 1


@jitable
def _classify_links(sl, luf, af, g_b, w_v, Irow):
    """Slipping links take the direction of their slip; links whose slip is zero are tested for sticking."""
    for link in range(N_LINKS):
        if Irow[I_STUCK + link] == 0:
            if sl[link] > EPS_SLIP:
                Irow[I_DIR + link] = 1
            elif sl[link] < -EPS_SLIP:
                Irow[I_DIR + link] = -1
    for link in range(N_LINKS):
        if Irow[I_STUCK + link] == 0 and abs(sl[link]) <= EPS_SLIP and _may_stick(link, luf, af, g_b, Irow):
            if link == L_B and Irow[I_STUCK + L_A] == 1:
                continue
            if link == L_HO and w_v > EPS_SLIP:
                continue
            Irow[I_STUCK + link] = 1


@jitable
def _finish_shift_if_done(Srow, Irow, g_b, af, bf):
    """The oncoming clutch has locked and the offgoing one is released: the shift is over (returns True)."""
    if not (g_b > 0 and Irow[I_STUCK + L_B] == 1 and af <= 0.0):
        return False
    Irow[I_GA] = g_b
    Irow[I_GB] = 0
    Irow[I_STUCK + L_A] = 1
    Irow[I_DIR + L_A] = Irow[I_DIR + L_B]
    Irow[I_STUCK + L_B] = 0
    Irow[I_SHIFTS] += 1
    Irow[I_A_RELEASED] = 0
    Srow[S_AF] = bf
    Srow[S_BF] = 0.0
    return True


@jitable
def _catch_by_holder(Srow, Irow, w_e, w_t, w_w, w_v, g_a, g_b, mass, P):
    """The holder has caught the vehicle: remove the residual speed of the crossing from V's rigid cluster.

    A plastic stop against the ground; its tiny energy counts as rolling loss. Returns the new speeds.
    """
    ke0 = _kinetic(w_e, w_t, w_w, w_v, mass, P)
    dv = -w_v
    w_v = 0.0
    if Irow[I_STUCK + L_TY] == 1:
        w_w += dv
        gear_r = 0.0
        if Irow[I_STUCK + L_A] == 1:
            gear_r = _ratio(P, g_a)
        elif g_b > 0 and Irow[I_STUCK + L_B] == 1:
            gear_r = _ratio(P, g_b)
        if gear_r > 0.0:
            w_t += gear_r * dv
            if Irow[I_STUCK + L_LU] == 1:
                w_e += gear_r * dv
    Srow[S_L_ROLL] += ke0 - _kinetic(w_e, w_t, w_w, w_v, mass, P)
    Srow[S_WE], Srow[S_WT], Srow[S_WW], Srow[S_WV] = w_e, w_t, w_w, w_v
    return w_e, w_t, w_w, w_v


@jitable_inline
def _heun_step(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_cmd, thr, h, slips0, g_a, g_b, Irow, X, P, T, wk):
    """Heun's corrector over ``h``, cut at the first slip crossing of a slipping link.

    ``a1``: the node accelerations at the start. Returns ``(hs, predicted speeds, new speeds, crossing
    link or -1, corrector's solve output)``; the corrector's link torques are left in ``wk``.
    """
    theta = 1.0
    crossing = -1
    hs = h
    pe, pt, pw, pv = w_e, w_t, w_w, w_v
    ne, nt, nw, nv = w_e, w_t, w_w, w_v
    out2 = (0.0, 0.0, 0.0, 0.0, 1.0, 1.0)
    for cut in range(2):
        hs = h * theta
        luf1, af1, bf1 = _ramp(luf, af, bf, lu_cmd, g_b, hs, P)
        caps1 = _capacities(luf1, af1, bf1, X, P)
        pe = w_e + hs * a1[0]
        pt = w_t + hs * a1[1]
        pw = w_w + hs * a1[2]
        pv = w_v + hs * a1[3]
        out2 = _solve(pe, pt, pw, pv, thr, caps1[0], caps1[1], caps1[2], caps1[3], caps1[4], g_a, g_b,
                      Irow, X, P, T, wk)
        ne = w_e + 0.5 * hs * (a1[0] + wk[W_ACC + 0])
        nt = w_t + 0.5 * hs * (a1[1] + wk[W_ACC + 1])
        nw = w_w + 0.5 * hs * (a1[2] + wk[W_ACC + 2])
        nv = w_v + 0.5 * hs * (a1[3] + wk[W_ACC + 3])
        if cut == 1:
            break
        # a slipping link whose slip passed zero (against its direction): cut at the crossing
        sl1 = _slips(ne, nt, nw, nv, g_a, g_b, P)
        best = 1.0
        for link in range(N_LINKS):
            if Irow[I_STUCK + link] == 1 or not _may_stick(link, luf1, af1, g_b, Irow):
                continue
            d = float(Irow[I_DIR + link])
            s_a = slips0[link] * d
            s_b = sl1[link] * d
            if s_b < 0.0 and s_a > 0.0:
                frac = s_a / (s_a - s_b)
                if frac < best:
                    best = frac
                    crossing = link
        if crossing < 0 or best * hs < 1e-6:
            crossing = -1
            break
        theta = best
    return hs, (pe, pt, pw, pv), (ne, nt, nw, nv), crossing, out2


@jitable_inline
def _account(Srow, w, p, n, out1, out2, m1, m2, g_a, g_b, hs, P):
    """Add one sub-step's energy terms, distance and fuel (Heun's weights) to ``Srow``; returns the fuel rate.

    ``w``, ``p``, ``n``: node speeds at the start, predicted, and new; ``m1``, ``m2``: link torques
    of the predictor's and the corrector's solve.
    """
    r = P[P_R]
    w_e, w_t, w_w, w_v = w
    pe, pt, pw, pv = p
    v0 = w_v * r
    v1 = n[3] * r
    r_a = _ratio(P, g_a)
    r_b = _ratio(P, g_b) if g_b > 0 else 0.0
    p_eng = out1[0] * w_e + out2[0] * pe
    p_conv = (out1[2] * w_e - out1[3] * w_t) + (out2[2] * pe - out2[3] * pt)
    p_lu = m1[0] * (w_e - w_t) + m2[0] * (pe - pt)
    p_cl = (m1[1] * (w_t - r_a * w_w) + m1[2] * (w_t - r_b * w_w)
            + m2[1] * (pt - r_a * pw) + m2[2] * (pt - r_b * pw))
    p_mesh = ((1.0 - out1[4]) * m1[1] * r_a * w_w + (1.0 - out1[5]) * m1[2] * r_b * w_w
              + (1.0 - out2[4]) * m2[1] * r_a * pw + (1.0 - out2[5]) * m2[2] * r_b * pw)
    p_ty = m1[3] * (w_w - w_v) + m2[3] * (pw - pv)
    p_roll = m1[4] * w_v + m2[4] * pv
    pv_r = pv * r
    p_aero = aero_drag(P[P_RHO], P[P_CDA], v0) * v0 + aero_drag(P[P_RHO], P[P_CDA], pv_r) * pv_r
    half = 0.5 * hs
    Srow[S_W_ENG] += half * p_eng
    Srow[S_L_CONV] += half * p_conv
    Srow[S_L_LU] += half * p_lu
    Srow[S_L_CLUTCH] += half * p_cl
    Srow[S_L_MESH] += half * p_mesh
    Srow[S_L_TYRE] += half * p_ty
    Srow[S_L_ROLL] += half * p_roll
    Srow[S_L_AERO] += half * p_aero
    Srow[S_DIST] += half * (v0 + pv_r)
    fr1 = fuel_mass_rate(out1[1], w_e, P[P_E_ETAIND], P[P_E_LHV])
    fr2 = fuel_mass_rate(out2[1], pe, P[P_E_ETAIND], P[P_E_LHV])
    Srow[S_FUEL] += half * (fr1 + fr2)
    return fr2, v0, v1


@jitable
def _write_readouts(Srow, out2, m2, a1v, a2v, fr2, P):
    """The last sub-step's torques, tractive force, fuel rate and acceleration (readouts in ``Srow``)."""
    r = P[P_R]
    Srow[S_M_ENG] = out2[0]
    Srow[S_M_P] = out2[2]
    Srow[S_M_T] = out2[3]
    Srow[S_M_LU] = m2[0]
    Srow[S_F_TRACT] = m2[3] / r
    Srow[S_FUEL_RATE] = fr2
    Srow[S_ACC] = 0.5 * (a1v + a2v) * r


@jitable
def _link_torques(wk):
    return wk[W_M + 0], wk[W_M + 1], wk[W_M + 2], wk[W_M + 3], wk[W_M + 4]


@jitable
def _advance_one(Srow, Irow, Urow, X, P, T, duration, wk):
    """Advance one vehicle by ``duration`` seconds under the commands ``Urow``.

    Each sub-step: start a wanted shift, apply the TCU's lock-up protection, release spent clutches,
    classify the links (slipping / stuck), settle the stuck set, end a finished shift, let the
    holder catch the vehicle, take Heun's step (cut at a slip crossing), account energy and fuel,
    update the state and readouts, and test for the target speed and for a stall.
    """
    if Irow[I_STALLED] != 0 or Irow[I_FROZEN] != 0:
        return
    lu_cmd, thr = _take_commands(Srow, Irow, Urow)
    overridden = False
    h_nom = P[P_H]
    mass = X[X_MASS]
    t_end = Srow[S_T] + duration
    max_iter = int(duration / h_nom * 4.0) + 16
    for _ in range(max_iter):
        t = Srow[S_T]
        if t >= t_end - 1e-12:
            break
        h = min(h_nom, t_end - t)
        _start_shift_if_wanted(Srow, Irow, P)
        g_a = Irow[I_GA]
        g_b = Irow[I_GB]
        w_e, w_t, w_w, w_v = Srow[S_WE], Srow[S_WT], Srow[S_WW], Srow[S_WV]
        luf, af, bf = Srow[S_LUF], Srow[S_AF], Srow[S_BF]
        lu_eff = _protected_lockup(lu_cmd, w_t, P)
        overridden = overridden or lu_eff != lu_cmd
        _release_spent_links(luf, af, g_b, Irow)
        sl = _slips(w_e, w_t, w_w, w_v, g_a, g_b, P)
        _classify_links(sl, luf, af, g_b, w_v, Irow)
        caps0 = _capacities(luf, af, bf, X, P)
        out1 = _settle(w_e, w_t, w_w, w_v, thr, caps0, g_a, g_b, Irow, X, P, T, wk)
        if _finish_shift_if_done(Srow, Irow, g_b, af, bf):
            continue
        if Irow[I_STUCK + L_HO] == 1 and w_v != 0.0:
            w_e, w_t, w_w, w_v = _catch_by_holder(Srow, Irow, w_e, w_t, w_w, w_v, g_a, g_b, mass, P)
            sl = _slips(w_e, w_t, w_w, w_v, g_a, g_b, P)
            out1 = _settle(w_e, w_t, w_w, w_v, thr, caps0, g_a, g_b, Irow, X, P, T, wk)
        a1 = (wk[W_ACC + 0], wk[W_ACC + 1], wk[W_ACC + 2], wk[W_ACC + 3])
        m1 = _link_torques(wk)
        hs, pred, new, crossing, out2 = _heun_step(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_eff, thr, h, sl, g_a,
                                                   g_b, Irow, X, P, T, wk)
        m2 = _link_torques(wk)
        fr2, v0, v1 = _account(Srow, (w_e, w_t, w_w, w_v), pred, new, out1, out2, m1, m2, g_a, g_b, hs, P)
        ne, nt, nw, nv = new
        Srow[S_WE], Srow[S_WT], Srow[S_WW], Srow[S_WV] = ne, nt, nw, nv
        luf1, af1, bf1 = _ramp(luf, af, bf, lu_eff, g_b, hs, P)
        Srow[S_LUF], Srow[S_AF], Srow[S_BF] = luf1, af1, bf1
        Srow[S_T] = t + hs
        # the link that reached zero slip is tested for sticking at the next sub-step
        if crossing >= 0:
            Irow[I_STUCK + crossing] = 1
        _write_readouts(Srow, out2, m2, a1[3], wk[W_ACC + 3], fr2, P)
        vt = X[X_VTARGET]
        if math.isnan(Srow[S_T_TARGET]) and v1 >= vt > v0:
            Srow[S_T_TARGET] = t + hs * (vt - v0) / (v1 - v0)
        if ne < P[P_E_WSTALL]:
            Irow[I_STALLED] = 1
            break
    if overridden:
        Irow[I_OVERRIDDEN] += 1


@jitable
def _kinetic(w_e, w_t, w_w, w_v, mass, P):
    """Kinetic energy of the four nodes (J), with the driveline's inertias from ``P``."""
    return kinetic_energy(P[P_J_E], P[P_J_T], P[P_J_W], P[P_R], mass, w_e, w_t, w_w, w_v)


@njit(cache=True)
def advance_serial(S, I, U, X, P, T, duration):
    """Advance every vehicle (rows of S, I, U, X) by ``duration`` seconds, one core."""
    work = np.zeros(NW)
    # borrowed views: the helpers' calls skip numba's atomic reference counting (see tcenv.sim.borrow)
    s, i, u, x, p, tab, wk = borrowed(S), borrowed(I), borrowed(U), borrowed(X), borrowed(P), borrowed(T), \
        borrowed(work)
    for k in range(s.shape[0]):
        _advance_one(s[k], i[k], u[k], x[k], p, tab, duration, wk)
    return 0


# a separate function (not the same one compiled twice): numba's cache keys on the function
@njit(cache=True, parallel=True)
def advance_parallel(S, I, U, X, P, T, duration):
    """As ``advance_serial``, the vehicles spread over all cores (results are identical)."""
    for k in prange(S.shape[0]):
        # a prange body receives its arrays without reference counts already; the work array is its own
        work = np.zeros(NW)
        _advance_one(S[k], I[k], U[k], X[k], P, T, duration, borrowed(work))
    return 0


@njit(cache=True)
def solve_row(w_e, w_t, w_w, w_v, luf, af, bf, thr, Irow, X, P, T, out):
    """Accelerations (out[0:4], rad/s^2) and link torques (out[4:9], N*m) of one vehicle.

    For its link states in ``Irow``: the dynamics the reference integrator hands to scipy.
    """
    wk = np.zeros(NW)
    caps = _capacities(luf, af, bf, X, P)
    _solve(w_e, w_t, w_w, w_v, thr, caps[0], caps[1], caps[2], caps[3], caps[4], Irow[I_GA], Irow[I_GB], Irow, X,
           P, T, wk)
    for j in range(N_NODES):
        out[j] = wk[W_ACC + j]
    for j in range(N_LINKS):
        out[N_NODES + j] = wk[W_M + j]
    for j in range(N_LINKS):
        out[N_NODES + N_LINKS + j] = caps[j]
