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
sub-step the step is cut at the crossing and the link tested for sticking, so stick/slip transitions
are located within a sub-step. No speed jumps. Two integrators (``tcenv.sim.integrators``): fixed
5 ms sub-steps (v0, v1), or sub-steps as long as an error tolerance allows, with breakaways located
too (v2).

How it is made fast (0.13.0): a vehicle's whole state is read into local scalars at the start of a
control period and written back at its end, link states are two bit masks, the per-vehicle constants
(the grade force, the adhesion and rolling limits, ``m*r^2``) are computed once per period, and the
helpers are compiled without reference counting and inlined by LLVM (``tcenv.physics.jit``), so that
the sub-steps of a period run in registers with no memory traffic but table reads. With the fixed
integrator the arithmetic is 0.12.0's, operation for operation, and so is every result, to the bit.

Every formula comes from ``tcenv.physics`` (engine, converter, gearbox, vehicle), inlined.
"""

from __future__ import annotations

import math
import sys

from numba import njit, prange

import tcenv.physics.converter_formulas as converter_formulas
import tcenv.physics.driveline as driveline_module
import tcenv.physics.engine as engine_module
import tcenv.physics.gearbox as gearbox_module
import tcenv.physics.interpolation as interpolation
import tcenv.physics.jit as jit_module
import tcenv.physics.vehicle as vehicle_module
import tcenv.sim.borrow as borrow_module
import tcenv.sim.chain as chain_module
import tcenv.sim.integrators as integrators_module
import tcenv.sim.layout as layout_module
import tcenv.sim.substep as substep_module
from tcenv.physics.jit import jitable
from tcenv.physics.vehicle import adhesion_limit, grade_force, rolling_resistance
from tcenv.sim import compile_cache
from tcenv.sim.borrow import borrowed
from tcenv.sim.chain import is_set, pick, settle, solve, with_bit
from tcenv.sim.integrators import ADAPTIVE, H_MIN_S, adaptive_step, heun_step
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
    I_SUBSTEPS,
    L_A,
    L_B,
    L_HO,
    L_LU,
    N_LINKS,
    P_E_WSTALL,
    P_G,
    P_H,
    P_INTEGRATOR,
    P_R,
    S_ACC,
    S_AF,
    S_BF,
    S_DIST,
    S_F_TRACT,
    S_FUEL,
    S_FUEL_RATE,
    S_H,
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
from tcenv.sim.substep import (
    N_NODES,
    capacities,
    catch_by_holder,
    classify,
    masks_of,
    may_stick,
    protected_lockup,
    ramp,
    slips,
    start_shift,
    store_masks,
    sub_step_energy,
)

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
    substeps = Irow[I_SUBSTEPS]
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
    adaptive = P[P_INTEGRATOR] == ADAPTIVE
    h_next = Srow[S_H]
    t_end = t + duration
    max_iter = int(duration / (H_MIN_S if adaptive else h_nom) * 4.0) + 16
    keep_slipping = 0  # links released at the end of the last sub-step (adaptive only)
    for _ in range(max_iter):
        if t >= t_end - 1e-12:
            break
        g_b, pending, refused, started = start_shift(g_a, g_b, pending, w_w, w_t, luf, P)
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
        stuck, dirpos = classify(sl[0], sl[1], sl[2], sl[3], sl[4], luf, af, g_b, w_v, stuck, dirpos, a_released,
                                 keep_slipping)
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
        release = -1
        if adaptive:
            hs, pred, new, out2, crossing, release, h_next = adaptive_step(
                w_e, w_t, w_w, w_v, a1, out1, caps0, luf, af, bf, lu_eff, thr, h_next, t_end - t, sl, g_a, g_b,
                stuck, dirpos, a_released, c_y, c_h, j_v, f_grade, P, T)
        else:
            hs, pred, new, crossing, out2 = heun_step(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_eff, thr,
                                                      min(h_nom, t_end - t), sl, g_a, g_b, stuck, dirpos, a_released,
                                                      c_y, c_h, j_v, f_grade, P, T)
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
        substeps += 1
        # the link that reached zero slip is tested for sticking at the next sub-step
        if crossing >= 0:
            stuck = with_bit(stuck, crossing, True)
        # the link that reached its capacity slips from now on, and does not stick again at once (its slip is 0)
        keep_slipping = 0
        if release >= 0:
            stuck = with_bit(stuck, release, False)
            dirpos = with_bit(dirpos, release, pick(release, out2[10], out2[11], out2[12], out2[13], out2[14]) >= 0.0)
            keep_slipping = 1 << release
            if release == L_A and g_b > 0:
                a_released = 1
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
    Srow[S_H] = h_next
    Irow[I_GA], Irow[I_GB], Irow[I_PENDING], Irow[I_LU_CMD] = g_a, g_b, pending, lu_cmd
    store_masks(Irow, stuck, dirpos)
    Irow[I_A_RELEASED], Irow[I_REJECTED], Irow[I_SHIFTS] = a_released, rejected, shifts
    Irow[I_SUBSTEPS] = substeps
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
    """``start_shift`` for one vehicle's state rows (``S_WW``, ``S_WT``, ``S_LUF`` read; ``I_*``, ``S_BF`` updated)."""
    g_a = Irow[I_GA]
    g_b, pending, refused, started = start_shift(g_a, Irow[I_GB], Irow[I_PENDING], Srow[S_WW], Srow[S_WT],
                                                 Srow[S_LUF], P)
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


# numba caches each entry point keyed on this file alone; these are the sources the code is compiled from
_SOURCES = (sys.modules[__name__], chain_module, substep_module, integrators_module, layout_module, borrow_module,
            jit_module, interpolation, engine_module, converter_formulas, gearbox_module, vehicle_module,
            driveline_module)
compile_cache.guard("kernel", (advance_serial, advance_parallel, solve_row, settle_row, start_shift_row, slips_row),
                    _SOURCES)
