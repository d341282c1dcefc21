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
from one recursion along the chain (``tcenv.sim.chain``); a stuck link whose required torque exceeds
its capacity is released (the most overloaded first) and the chain solved again. Each sub-step is
Heun's method (RK2) with the link states fixed; when a slipping link's slip changes sign inside a
sub-step the step is cut at the crossing (linear in the slip) and the link tested for sticking, so
stick/slip transitions are located within a sub-step. No speed jumps.

How it is made fast (0.13.0; the arithmetic is 0.12.0's, operation for operation, so every result is
the same to the bit): a vehicle's whole state is read into local scalars at the start of a control
period and written back at its end, link states are two bit masks, the per-vehicle constants (the
grade force, the adhesion and rolling limits, ``m*r^2``) are computed once per period, and every
helper that takes an array is inlined at numba's IR level, so that the 20 sub-steps of a period run
in registers with no memory traffic but table reads.

Every formula comes from ``tcenv.physics`` (engine, converter, gearbox, vehicle), inlined.
"""

from __future__ import annotations

import math

from numba import njit, prange

from tcenv.physics.driveline import kinetic_energy
from tcenv.physics.engine import fuel_mass_rate
from tcenv.physics.jit import jitable
from tcenv.physics.vehicle import adhesion_limit, aero_drag, grade_force, rolling_resistance
from tcenv.sim.borrow import borrowed
from tcenv.sim.chain import (
    direction,
    is_set,
    pick,
    ratio,
    settle,
    solve,
    with_bit,
)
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
    P_CDA,
    P_E_ETAIND,
    P_E_LHV,
    P_E_WSTALL,
    P_G,
    P_H,
    P_J_E,
    P_J_T,
    P_J_W,
    P_LU_CAP,
    P_LU_TOFF,
    P_LU_TON,
    P_PROTECT,
    P_R,
    P_RHO,
    P_SH_CAP,
    P_SH_T,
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
)

EPS_SLIP = 1e-3  # rad/s: a slip this small counts as zero (a link may stick)
N_NODES = 4  # engine + impeller, turbine + gearbox input, wheels, vehicle
CUT_MIN_S = 1e-6  # a slip crossing closer than this to the sub-step's start is not cut at


# --- link states ---------------------------------------------------------------------------------

@jitable
def masks_of(Irow):
    """``(stuck, dirpos)`` bit masks of the link states in an integer state row (``I_STUCK``, ``I_DIR``)."""
    stuck = 0
    dirpos = 0
    for link in range(N_LINKS):
        if Irow[I_STUCK + link] == 1:
            stuck |= 1 << link
        if Irow[I_DIR + link] > 0:
            dirpos |= 1 << link
    return stuck, dirpos


@jitable
def store_masks(Irow, stuck, dirpos):
    """Write the link states back into ``Irow`` (stuck 0/1, direction +1/-1)."""
    for link in range(N_LINKS):
        Irow[I_STUCK + link] = 1 if is_set(stuck, link) else 0
        Irow[I_DIR + link] = 1 if is_set(dirpos, link) else -1



@jitable
def may_stick(link, luf, af, g_b, a_released, stuck):
    """Whether a slipping ``link`` whose slip reaches zero may stick now.

    The lock-up only with some capacity; the offgoing (or engaged) gear clutch only with capacity and
    if it has not slipped during this shift; the oncoming one only once the offgoing one lets go.
    """
    if link == L_LU:
        return luf > 0.0
    if link == L_A:
        return af > 0.0 and a_released == 0
    if link == L_B:
        return g_b > 0 and not is_set(stuck, L_A)
    return True


@jitable
def slips(w_e, w_t, w_w, w_v, g_a, g_b, P):
    """The five links' slips (rad/s): E-T, T-W in gear A, T-W in gear B (0 ratio without a shift), W-V, V."""
    r_b = ratio(P, g_b) if g_b > 0 else 0.0
    return w_e - w_t, w_t - ratio(P, g_a) * w_w, w_t - r_b * w_w, w_w - w_v, w_v


@jitable
def classify(sl0, sl1, sl2, sl3, sl4, luf, af, g_b, w_v, stuck, dirpos, a_released):
    """Slipping links take the direction of their slip; links whose slip is zero are tested for sticking.

    Returns the new ``(stuck, dirpos)``.
    """
    for link in range(N_LINKS):
        if not is_set(stuck, link):
            s = pick(link, sl0, sl1, sl2, sl3, sl4)
            if s > EPS_SLIP:
                dirpos = with_bit(dirpos, link, True)
            elif s < -EPS_SLIP:
                dirpos = with_bit(dirpos, link, False)
    for link in range(N_LINKS):
        s = pick(link, sl0, sl1, sl2, sl3, sl4)
        if not is_set(stuck, link) and abs(s) <= EPS_SLIP and may_stick(link, luf, af, g_b, a_released, stuck):
            if link == L_B and is_set(stuck, L_A):
                continue
            if link == L_HO and w_v > EPS_SLIP:
                continue
            stuck = with_bit(stuck, link, True)
    return stuck, dirpos


# --- clutch capacities ---------------------------------------------------------------------------

@jitable
def ramp(luf, af, bf, lu_cmd, g_b, h, P):
    """The capacity fractions after ``h`` seconds: lock-up towards its command, the shift clutches handing over."""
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
def capacities(luf, af, bf, c_y, c_h, P):
    """The five links' capacities (N*m): lock-up, gear clutches A and B, tyre and holder (``c_y``, ``c_h``)."""
    return luf * P[P_LU_CAP], af * P[P_SH_CAP], bf * P[P_SH_CAP], c_y, c_h


@jitable
def start_shift(g_a, g_b, pending, w_w, P):
    """Start the shift to the pending gear, unless a shift is running or the gear is refused.

    A downshift that would over-speed the engine is always refused; with the TCU protections on
    (``P_PROTECT``), so is an upshift that would put the gearbox input below the minimum engine speed.
    Returns ``(oncoming gear or 0, pending gear, 1 if refused else 0, whether a shift started)``.
    """
    if g_b != 0 or pending == g_a:
        return g_b, pending, 0, False
    w_in = ratio(P, pending) * w_w  # gearbox input speed in the new gear (rad/s)
    over_speed = pending < g_a and w_in > P[P_W_MAX]
    under_speed = pending > g_a and P[P_PROTECT] != 0.0 and w_in < P[P_W_MIN]
    if over_speed or under_speed:
        return g_b, g_a, 1, False
    return pending, pending, 0, True


@jitable
def protected_lockup(lu_cmd, w_t, P):
    """The lock-up command the clutch gets: with the TCU protections on, none below the minimum speed.

    A lock-up clutch that holds drags the engine to the turbine speed, so it is released (or not
    engaged) while the turbine turns slower than ``P_W_MIN``.
    """
    if lu_cmd == 1 and P[P_PROTECT] != 0.0 and w_t < P[P_W_MIN]:
        return 0
    return lu_cmd


# --- energy --------------------------------------------------------------------------------------

@jitable
def kinetic(w_e, w_t, w_w, w_v, mass, P):
    """Kinetic energy of the four nodes (J), with the driveline's inertias from ``P``."""
    return kinetic_energy(P[P_J_E], P[P_J_T], P[P_J_W], P[P_R], mass, w_e, w_t, w_w, w_v)


@jitable
def sub_step_energy(w, p, n, out1, out2, g_a, g_b, hs, P):
    """One sub-step's engine work, losses, distance and fuel (Heun's weights).

    ``w``, ``p``, ``n``: node speeds at the start, predicted, and new; ``out1``, ``out2``: ``solve``'s
    tuples of the predictor and the corrector. Returns ``(engine work, converter, lock-up, shift
    clutch, mesh, tyre, rolling, aero loss (J), distance (m), fuel (kg), corrector's fuel rate (kg/s),
    v0, v1 (m/s))``.
    """
    r = P[P_R]
    w_e, w_t, w_w, w_v = w
    pe, pt, pw, pv = p
    v0 = w_v * r
    v1 = n[3] * r
    r_a = ratio(P, g_a)
    r_b = ratio(P, g_b) if g_b > 0 else 0.0
    m1 = (out1[10], out1[11], out1[12], out1[13], out1[14])
    m2 = (out2[10], out2[11], out2[12], out2[13], out2[14])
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
    fr1 = fuel_mass_rate(out1[1], w_e, P[P_E_ETAIND], P[P_E_LHV])
    fr2 = fuel_mass_rate(out2[1], pe, P[P_E_ETAIND], P[P_E_LHV])
    return (half * p_eng, half * p_conv, half * p_lu, half * p_cl, half * p_mesh, half * p_ty, half * p_roll,
            half * p_aero, half * (v0 + pv_r), half * (fr1 + fr2), fr2, v0, v1)


# --- one sub-step --------------------------------------------------------------------------------

@jitable
def heun(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_cmd, thr, hs, g_a, g_b, stuck, dirpos, c_y, c_h, j_v, f_grade,
         P, T):
    """Heun's method over ``hs`` from the accelerations ``a1``.

    Returns ``(predicted speeds, new speeds, the corrector's solve tuple)``.
    """
    luf1, af1, bf1 = ramp(luf, af, bf, lu_cmd, g_b, hs, P)
    c_lu, c_a, c_b, _, _ = capacities(luf1, af1, bf1, c_y, c_h, P)
    pe = w_e + hs * a1[0]
    pt = w_t + hs * a1[1]
    pw = w_w + hs * a1[2]
    pv = w_v + hs * a1[3]
    out2 = solve(pe, pt, pw, pv, thr, c_lu, c_a, c_b, c_y, c_h, g_a, g_b, stuck, dirpos, j_v, f_grade, P, T)
    ne = w_e + 0.5 * hs * (a1[0] + out2[6])
    nt = w_t + 0.5 * hs * (a1[1] + out2[7])
    nw = w_w + 0.5 * hs * (a1[2] + out2[8])
    nv = w_v + 0.5 * hs * (a1[3] + out2[9])
    return (pe, pt, pw, pv), (ne, nt, nw, nv), out2


@jitable
def first_crossing(sl0, sl1, luf, af, g_b, stuck, dirpos, a_released):
    """The slipping link whose slip first passes zero against its direction between ``sl0`` and ``sl1``.

    Returns ``(link or -1, fraction of the step at the crossing, linear in the slip)``.
    """
    best = 1.0
    crossing = -1
    for link in range(N_LINKS):
        if is_set(stuck, link) or not may_stick(link, luf, af, g_b, a_released, stuck):
            continue
        d = direction(dirpos, link)
        s_a = pick(link, sl0[0], sl0[1], sl0[2], sl0[3], sl0[4]) * d
        s_b = pick(link, sl1[0], sl1[1], sl1[2], sl1[3], sl1[4]) * d
        if s_b < 0.0 and s_a > 0.0:
            frac = s_a / (s_a - s_b)
            if frac < best:
                best = frac
                crossing = link
    return crossing, best


@jitable
def heun_step(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_cmd, thr, h, sl0, g_a, g_b, stuck, dirpos, a_released,
              c_y, c_h, j_v, f_grade, P, T):
    """Heun's step over ``h``, cut at the first slip crossing of a slipping link.

    ``a1``: the node accelerations at the start; ``sl0``: the slips at the start. Returns ``(hs,
    predicted speeds, new speeds, crossing link or -1, the corrector's solve tuple)``.
    """
    hs = h * 1.0
    pred, new, out2 = heun(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_cmd, thr, hs, g_a, g_b, stuck, dirpos, c_y, c_h,
                           j_v, f_grade, P, T)
    luf1, af1, _ = ramp(luf, af, bf, lu_cmd, g_b, hs, P)
    sl1 = slips(new[0], new[1], new[2], new[3], g_a, g_b, P)
    crossing, best = first_crossing(sl0, sl1, luf1, af1, g_b, stuck, dirpos, a_released)
    if crossing < 0 or best * hs < CUT_MIN_S:
        return hs, pred, new, -1, out2
    hs = h * best
    pred, new, out2 = heun(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_cmd, thr, hs, g_a, g_b, stuck, dirpos, c_y, c_h,
                           j_v, f_grade, P, T)
    return hs, pred, new, crossing, out2


@jitable
def catch_by_holder(w_e, w_t, w_w, w_v, g_a, g_b, stuck, mass, P):
    """The holder has caught the vehicle: remove the residual speed of the crossing from V's rigid cluster.

    A plastic stop against the ground; its tiny energy counts as rolling loss. Returns the new speeds
    and that energy (J).
    """
    ke0 = kinetic(w_e, w_t, w_w, w_v, mass, P)
    dv = -w_v
    w_v = 0.0
    if is_set(stuck, L_TY):
        w_w += dv
        gear_r = 0.0
        if is_set(stuck, L_A):
            gear_r = ratio(P, g_a)
        elif g_b > 0 and is_set(stuck, L_B):
            gear_r = ratio(P, g_b)
        if gear_r > 0.0:
            w_t += gear_r * dv
            if is_set(stuck, L_LU):
                w_e += gear_r * dv
    return w_e, w_t, w_w, w_v, ke0 - kinetic(w_e, w_t, w_w, w_v, mass, P)


# --- one vehicle, one control period ---------------------------------------------------------------

@jitable
def advance_one(Srow, Irow, Urow, X, P, T, duration):
    """Advance one vehicle by ``duration`` seconds under the commands ``Urow``.

    Each sub-step: start a wanted shift, apply the TCU's lock-up protection, release spent clutches,
    classify the links (slipping / stuck), settle the stuck set, end a finished shift, let the
    holder catch the vehicle, take Heun's step (cut at a slip crossing), account energy and fuel,
    update the state and readouts, and test for the target speed and for a stall.
    """
    if Irow[I_STALLED] != 0 or Irow[I_FROZEN] != 0:
        return
    # the commands of this period (a gear command during a shift waits for it to end; the latest wins)
    target = int(Urow[U_GEAR])
    if Irow[I_GB] != 0 and target != Irow[I_GB] and target != Irow[I_PENDING]:
        Irow[I_QUEUED] += 1
    lu_cmd = int(Urow[U_LOCKUP])
    thr = Urow[U_THROTTLE]

    # the vehicle's state, in locals until the period ends
    g_a, g_b, pending = Irow[I_GA], Irow[I_GB], target
    stuck, dirpos = masks_of(Irow)
    a_released, rejected, shifts = Irow[I_A_RELEASED], Irow[I_REJECTED], Irow[I_SHIFTS]
    stalled = 0
    t = Srow[S_T]
    w_e, w_t, w_w, w_v = Srow[S_WE], Srow[S_WT], Srow[S_WW], Srow[S_WV]
    luf, af, bf = Srow[S_LUF], Srow[S_AF], Srow[S_BF]
    dist, fuel, t_target = Srow[S_DIST], Srow[S_FUEL], Srow[S_T_TARGET]
    e_eng, e_conv, e_lu, e_cl = Srow[S_W_ENG], Srow[S_L_CONV], Srow[S_L_LU], Srow[S_L_CLUTCH]
    e_mesh, e_ty, e_roll, e_aero = Srow[S_L_MESH], Srow[S_L_TYRE], Srow[S_L_ROLL], Srow[S_L_AERO]
    ro_eng, ro_p, ro_t, ro_lu = Srow[S_M_ENG], Srow[S_M_P], Srow[S_M_T], Srow[S_M_LU]
    ro_f, ro_fr, ro_acc = Srow[S_F_TRACT], Srow[S_FUEL_RATE], Srow[S_ACC]

    # what the period's scenario fixes: the vehicle's inertia, grade force, adhesion and rolling limits
    r = P[P_R]
    mass = X[X_MASS]
    alpha = X[X_ALPHA]
    j_v = mass * r * r
    f_grade = grade_force(mass, P[P_G], alpha)
    c_y = adhesion_limit(X[X_PHI], mass, P[P_G], alpha) * r
    c_h = rolling_resistance(X[X_FROLL], mass, P[P_G], alpha) * r
    vt = X[X_VTARGET]

    overridden = False
    h_nom = P[P_H]
    t_end = t + duration
    max_iter = int(duration / h_nom * 4.0) + 16
    for _ in range(max_iter):
        if t >= t_end - 1e-12:
            break
        h = min(h_nom, t_end - t)
        g_b, pending, refused, started = start_shift(g_a, g_b, pending, w_w, P)
        rejected += refused
        if started:  # the oncoming clutch starts slipping from zero capacity
            bf = 0.0
            stuck = with_bit(stuck, L_B, False)
            dirpos = with_bit(dirpos, L_B, g_b > g_a)
            a_released = 0
        lu_eff = protected_lockup(lu_cmd, w_t, P)
        overridden = overridden or lu_eff != lu_cmd
        # a clutch whose capacity ramp has reached zero slips (the offgoing one is then released for good)
        if luf <= 0.0:
            stuck = with_bit(stuck, L_LU, False)
        if g_b > 0 and af <= 0.0 and is_set(stuck, L_A):
            stuck = with_bit(stuck, L_A, False)
            a_released = 1
        sl = slips(w_e, w_t, w_w, w_v, g_a, g_b, P)
        stuck, dirpos = classify(sl[0], sl[1], sl[2], sl[3], sl[4], luf, af, g_b, w_v, stuck, dirpos, a_released)
        caps0 = capacities(luf, af, bf, c_y, c_h, P)
        out1, stuck, dirpos, a_released = settle(w_e, w_t, w_w, w_v, thr, caps0, g_a, g_b, stuck, dirpos,
                                                 a_released, j_v, f_grade, P, T)
        # the oncoming clutch has locked and the offgoing one is released: the shift is over
        if g_b > 0 and is_set(stuck, L_B) and af <= 0.0:
            g_a = g_b
            g_b = 0
            stuck = with_bit(stuck, L_A, True)
            dirpos = with_bit(dirpos, L_A, is_set(dirpos, L_B))
            stuck = with_bit(stuck, L_B, False)
            shifts += 1
            a_released = 0
            af = bf
            bf = 0.0
            continue
        if is_set(stuck, L_HO) and w_v != 0.0:
            w_e, w_t, w_w, w_v, caught = catch_by_holder(w_e, w_t, w_w, w_v, g_a, g_b, stuck, mass, P)
            e_roll += caught
            sl = slips(w_e, w_t, w_w, w_v, g_a, g_b, P)
            out1, stuck, dirpos, a_released = settle(w_e, w_t, w_w, w_v, thr, caps0, g_a, g_b, stuck, dirpos,
                                                     a_released, j_v, f_grade, P, T)
        a1 = (out1[6], out1[7], out1[8], out1[9])
        hs, pred, new, crossing, out2 = heun_step(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_eff, thr, h, sl, g_a, g_b,
                                                  stuck, dirpos, a_released, c_y, c_h, j_v, f_grade, P, T)
        de = sub_step_energy((w_e, w_t, w_w, w_v), pred, new, out1, out2, g_a, g_b, hs, P)
        e_eng += de[0]
        e_conv += de[1]
        e_lu += de[2]
        e_cl += de[3]
        e_mesh += de[4]
        e_ty += de[5]
        e_roll += de[6]
        e_aero += de[7]
        dist += de[8]
        fuel += de[9]
        fr2, v0, v1 = de[10], de[11], de[12]
        w_e, w_t, w_w, w_v = new
        luf, af, bf = ramp(luf, af, bf, lu_eff, g_b, hs, P)
        t_prev = t
        t = t + hs
        # the link that reached zero slip is tested for sticking at the next sub-step
        if crossing >= 0:
            stuck = with_bit(stuck, crossing, True)
        # readouts of the last sub-step: torques, tractive force, fuel rate, acceleration
        ro_eng, ro_p, ro_t, ro_lu = out2[0], out2[2], out2[3], out2[10]
        ro_f = out2[13] / r
        ro_fr = fr2
        ro_acc = 0.5 * (a1[3] + out2[9]) * r
        if math.isnan(t_target) and v1 >= vt > v0:
            t_target = t_prev + hs * (vt - v0) / (v1 - v0)
        if w_e < P[P_E_WSTALL]:
            stalled = 1
            break

    Srow[S_T] = t
    Srow[S_WE], Srow[S_WT], Srow[S_WW], Srow[S_WV] = w_e, w_t, w_w, w_v
    Srow[S_LUF], Srow[S_AF], Srow[S_BF] = luf, af, bf
    Srow[S_DIST], Srow[S_FUEL], Srow[S_T_TARGET] = dist, fuel, t_target
    Srow[S_W_ENG], Srow[S_L_CONV], Srow[S_L_LU], Srow[S_L_CLUTCH] = e_eng, e_conv, e_lu, e_cl
    Srow[S_L_MESH], Srow[S_L_TYRE], Srow[S_L_ROLL], Srow[S_L_AERO] = e_mesh, e_ty, e_roll, e_aero
    Srow[S_M_ENG], Srow[S_M_P], Srow[S_M_T], Srow[S_M_LU] = ro_eng, ro_p, ro_t, ro_lu
    Srow[S_F_TRACT], Srow[S_FUEL_RATE], Srow[S_ACC] = ro_f, ro_fr, ro_acc
    Srow[S_THROTTLE] = thr
    Irow[I_GA], Irow[I_GB], Irow[I_PENDING], Irow[I_LU_CMD] = g_a, g_b, pending, lu_cmd
    store_masks(Irow, stuck, dirpos)
    Irow[I_A_RELEASED], Irow[I_REJECTED], Irow[I_SHIFTS] = a_released, rejected, shifts
    if stalled:
        Irow[I_STALLED] = 1
    if overridden:
        Irow[I_OVERRIDDEN] += 1


# --- entry points ----------------------------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def advance_serial(S, I, U, X, P, T, duration):
    """Advance every vehicle (rows of S, I, U, X) by ``duration`` seconds, one core."""
    # borrowed views: the calls skip numba's atomic reference counting (see tcenv.sim.borrow)
    s, i, u, x, p, tab = borrowed(S), borrowed(I), borrowed(U), borrowed(X), borrowed(P), borrowed(T)
    for k in range(s.shape[0]):
        advance_one(s[k], i[k], u[k], x[k], p, tab, duration)
    return 0


# a separate function (not the same one compiled twice): numba's cache keys on the function
@njit(cache=True, parallel=True, error_model="numpy")
def advance_parallel(S, I, U, X, P, T, duration):
    """As ``advance_serial``, the vehicles spread over all cores (results are identical)."""
    for k in prange(S.shape[0]):
        # a prange body receives its arrays without reference counts already
        advance_one(S[k], I[k], U[k], X[k], P, T, duration)
    return 0


# --- single-row entry points for the reference integrator (tcenv.sim.reference) --------------------

@njit(cache=True, error_model="numpy")
def solve_row(w_e, w_t, w_w, w_v, luf, af, bf, thr, Irow, X, P, T, out):
    """Accelerations (out[0:4], rad/s^2), link torques (out[4:9], N*m) and capacities (out[9:14]) of one vehicle.

    For its link states in ``Irow``: the dynamics the reference integrator hands to scipy.
    """
    stuck, dirpos = masks_of(Irow)
    r = P[P_R]
    mass, alpha = X[X_MASS], X[X_ALPHA]
    c_y = adhesion_limit(X[X_PHI], mass, P[P_G], alpha) * r
    c_h = rolling_resistance(X[X_FROLL], mass, P[P_G], alpha) * r
    caps = capacities(luf, af, bf, c_y, c_h, P)
    o = solve(w_e, w_t, w_w, w_v, thr, caps[0], caps[1], caps[2], caps[3], caps[4], Irow[I_GA], Irow[I_GB], stuck,
              dirpos, mass * r * r, grade_force(mass, P[P_G], alpha), P, T)
    for j in range(N_NODES):
        out[j] = o[6 + j]
    for j in range(N_LINKS):
        out[N_NODES + j] = o[10 + j]
        out[N_NODES + N_LINKS + j] = caps[j]


@njit(cache=True, error_model="numpy")
def settle_row(w_e, w_t, w_w, w_v, luf, af, bf, thr, Irow, X, P, T):
    """``settle`` for one vehicle: the stuck links of ``Irow`` that cannot hold are released in ``Irow``."""
    stuck, dirpos = masks_of(Irow)
    r = P[P_R]
    mass, alpha = X[X_MASS], X[X_ALPHA]
    c_y = adhesion_limit(X[X_PHI], mass, P[P_G], alpha) * r
    c_h = rolling_resistance(X[X_FROLL], mass, P[P_G], alpha) * r
    caps = capacities(luf, af, bf, c_y, c_h, P)
    _, stuck, dirpos, a_released = settle(w_e, w_t, w_w, w_v, thr, caps, Irow[I_GA], Irow[I_GB], stuck, dirpos,
                                          Irow[I_A_RELEASED], mass * r * r, grade_force(mass, P[P_G], alpha), P, T)
    store_masks(Irow, stuck, dirpos)
    Irow[I_A_RELEASED] = a_released


@njit(cache=True, error_model="numpy")
def start_shift_row(Srow, Irow, P):
    """``start_shift`` for one vehicle's state rows (``S_WW`` read; ``I_*`` and ``S_BF`` updated)."""
    g_a = Irow[I_GA]
    g_b, pending, refused, started = start_shift(g_a, Irow[I_GB], Irow[I_PENDING], Srow[S_WW], P)
    Irow[I_GB], Irow[I_PENDING] = g_b, pending
    Irow[I_REJECTED] += refused
    if started:
        Srow[S_BF] = 0.0
        Irow[I_STUCK + L_B] = 0
        Irow[I_DIR + L_B] = 1 if g_b > g_a else -1
        Irow[I_A_RELEASED] = 0


@njit(cache=True, error_model="numpy")
def slips_row(w_e, w_t, w_w, w_v, g_a, g_b, P):
    """The five links' slips (rad/s) of one vehicle (``slips``)."""
    return slips(w_e, w_t, w_w, w_v, g_a, g_b, P)


def may_stick_row(link, luf, af, Irow):
    """``may_stick`` for one vehicle's integer state row."""
    stuck, _ = masks_of(Irow)
    return may_stick(link, luf, af, Irow[I_GB], Irow[I_A_RELEASED], stuck)


__all__ = ["advance_parallel", "advance_serial", "may_stick_row", "settle_row", "slips_row", "solve_row",
           "start_shift_row"]
