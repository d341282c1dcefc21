"""One sub-step of the driveline kernel: the pieces both integrators share (numba, inlined).

Link states (stuck, slip direction) as bit masks and their tests; the slips, the capacity ramps and
capacities, a shift's start, the TCU's lock-up protection; Heun's method over one step (``heun``), the
first slip crossing inside it, the energy, distance and fuel it books, and the hill holder's catch. Every
value is a local scalar (``tcenv.sim.chain``'s conventions); the arithmetic is 0.12.0's.
"""

from __future__ import annotations

from tcenv.physics.driveline import kinetic_energy
from tcenv.physics.engine import fuel_mass_rate
from tcenv.physics.jit import jitable
from tcenv.physics.vehicle import aero_drag
from tcenv.sim.chain import direction, is_set, pick, ratio, solve, with_bit
from tcenv.sim.layout import (
    I_DIR,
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
    P_E_WR,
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
    PROTECT_GOVERNOR,
)

EPS_SLIP = 1e-3  # rad/s: a slip this small counts as zero (a link may stick)
N_NODES = 4  # engine + impeller, turbine + gearbox input, wheels, vehicle
CUT_MIN_S = 1e-6  # a slip crossing (or a ramp's end) closer than this to the sub-step's start is not cut at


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
def classify(sl0, sl1, sl2, sl3, sl4, luf, af, g_b, w_v, stuck, dirpos, a_released, keep_slipping):
    """Slipping links take the direction of their slip; links whose slip is zero are tested for sticking.

    Links in the mask ``keep_slipping`` (just broken away) are not. Returns the new ``(stuck, dirpos)``.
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
        if is_set(keep_slipping, link):
            continue
        if not is_set(stuck, link) and abs(s) <= EPS_SLIP and may_stick(link, luf, af, g_b, a_released, stuck):
            if link == L_B and is_set(stuck, L_A):
                continue
            if link == L_HO and w_v > EPS_SLIP:
                continue
            stuck = with_bit(stuck, link, True)
    return stuck, dirpos



# --- clutch capacities, shifts, protections -------------------------------------------------------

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
def start_shift(g_a, g_b, pending, w_w, w_t, luf, P):
    """Start the shift to the pending gear, unless a shift is running or the gear is refused.

    A downshift that would over-speed the engine is always refused; with the TCU protections on
    (``P_PROTECT``), so is an upshift that would put the gearbox input below the minimum engine speed,
    except under the "governor" rules (``P_PROTECT == PROTECT_GOVERNOR``) while the lock-up is open
    (``luf == 0``) and the gearbox input ``w_t`` turns at or above the engine's rated speed: the current gear
    is then at its top, the engine (faster still, through the open converter) on its governor line, and the
    converter, not the gearbox input, sets the engine speed after the upshift. The refusal is decided when a
    command arrives (a refused one is dropped until the next), here and in the reference integrator alike.
    Returns ``(oncoming gear or 0, pending gear, 1 if refused else 0, whether a shift started)``.
    """
    if g_b != 0 or pending == g_a:
        return g_b, pending, 0, False
    w_in = ratio(P, pending) * w_w  # gearbox input speed in the new gear (rad/s)
    over_speed = pending < g_a and w_in > P[P_W_MAX]
    under_speed = pending > g_a and P[P_PROTECT] != 0.0 and w_in < P[P_W_MIN]
    if under_speed and P[P_PROTECT] == PROTECT_GOVERNOR and luf <= 0.0 and w_t >= P[P_E_WR]:
        under_speed = False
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



# --- energy and the holder ------------------------------------------------------------------------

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



# --- Heun's step ----------------------------------------------------------------------------------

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
