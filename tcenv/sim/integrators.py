"""The two integrators of a sub-step: 0.12.0's fixed step, and Heun's method with step control and events.

``heun_step`` (``P_INTEGRATOR = FIXED``, v0's and v1's): Heun's method over the sub-step ``P_H``, cut
at the first slip crossing, placed by linear interpolation; tcenv 0.12.0's numerics, bit for bit.

``adaptive_step`` (``ADAPTIVE``, v2's): Heun's method embedded with Euler's (the difference of the two
estimates the local error), each step as long as the tolerance ``P_TOL`` allows, up to ``P_H_MAX``,
rejected and taken again shorter when its error is too large (Hairer, Norsett & Wanner, Solving
Ordinary Differential Equations I, section II.4). The control period is divided into equal steps, a
step ends where a capacity ramp ends, and inside an accepted step the first event is located and the
step cut there: a slip crossing (a link sticks) or a breakaway (a stuck link reaches its capacity),
placed by linear interpolation and refined by regula falsi. With the fixed step these events are
found within one 5 ms step; with steps of up to 0.1 s they must be located.
"""

from __future__ import annotations

import math

from tcenv.physics.jit import jitable
from tcenv.sim.chain import direction, is_set, pick
from tcenv.sim.layout import (
    L_A,
    L_B,
    L_HO,
    L_LU,
    L_TY,
    N_LINKS,
    P_H_MAX,
    P_LU_TOFF,
    P_LU_TON,
    P_SH_T,
    P_TOL,
)
from tcenv.sim.substep import CUT_MIN_S, N_NODES, capacities, first_crossing, heun, ramp, slips

FIXED, ADAPTIVE = 0, 1  # P_INTEGRATOR: the fixed sub-step of 0.12.0 and earlier, or the error-controlled one
# the adaptive integrator's step control (Hairer, Norsett & Wanner, section II.4)
H_MIN_S = 1e-4  # its shortest sub-step (s): the stiffest mode (the free turbine, a few ms) needs no less
W_FLOOR = 1.0  # rad/s: the error of a node speed is relative to the speed, but not to less than this
SAFETY = 0.9  # the new step aims at this fraction of the tolerance
SHRINK_MIN = 0.2  # a step shrinks at most 5x at a time
GROW_MAX = 3.0  # and grows at most 3x
SLIP_REFINE = 1e-5  # rad/s: a slip crossing is refined until the slip at the cut is this small,
MARGIN_REFINE = 1e-3  # N*m: a breakaway until the link's demand is within this past its capacity,
REFINE_MAX = 4  # in at most this many more Heun steps


# --- the fixed step --------------------------------------------------------------------------------

@jitable
def heun_step(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_cmd, thr, h, sl0, g_a, g_b, stuck, dirpos, a_released,
              c_y, c_h, j_v, f_grade, P, T):
    """The fixed integrator's sub-step: Heun's step over ``h``, cut at the first slip crossing of a slipping link.

    ``a1``: the node accelerations at the start; ``sl0``: the slips at the start. The crossing is placed
    by linear interpolation of the slip. Returns ``(hs, predicted speeds, new speeds, crossing link or
    -1, the corrector's solve tuple)``.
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


# --- the adaptive step -----------------------------------------------------------------------------

@jitable
def ramp_time_left(luf, af, bf, lu_cmd, g_b, P):
    """Seconds until the first running capacity ramp reaches its end (inf if none runs)."""
    left = math.inf
    if lu_cmd == 1 and luf < 1.0:
        left = min(left, (1.0 - luf) * P[P_LU_TON])
    elif lu_cmd != 1 and luf > 0.0:
        left = min(left, luf * P[P_LU_TOFF])
    if g_b > 0:
        if af > 0.0:
            left = min(left, af * P[P_SH_T])
        if bf < 1.0:
            left = min(left, (1.0 - bf) * P[P_SH_T])
    elif af < 1.0:
        left = min(left, (1.0 - af) * P[P_SH_T])
    return left


@jitable
def step_error(w, new, pred, tol):
    """The local error of Heun's step against Euler's, relative to the tolerance: ``max |new - pred| / (tol*scale)``.

    ``new - pred = h/2 * (a2 - a1)`` estimates the error of the first-order step; each node's speed is
    scaled by its magnitude, with a floor of ``W_FLOOR`` (a node near rest).
    """
    err = 0.0
    for k in range(N_NODES):
        scale = tol * (max(abs(w[k]), abs(new[k])) + W_FLOOR)
        err = max(err, abs(new[k] - pred[k]) / scale)
    return err


@jitable
def margins(out, c_lu, c_a, c_b, c_y, c_h, stuck):
    """How far each stuck link is from its capacity (N*m): ``capacity - demand``; +inf for a slipping link.

    ``out``: a ``solve`` tuple; the holder's demand is its forward load only (it never lets the vehicle roll back).
    """
    m_lu = c_lu - abs(out[10]) if is_set(stuck, L_LU) else math.inf
    m_a = c_a - abs(out[11]) if is_set(stuck, L_A) else math.inf
    m_b = c_b - abs(out[12]) if is_set(stuck, L_B) else math.inf
    m_y = c_y - abs(out[13]) if is_set(stuck, L_TY) else math.inf
    m_h = c_h - max(out[14], 0.0) if is_set(stuck, L_HO) else math.inf
    return m_lu, m_a, m_b, m_y, m_h


@jitable
def mg1_of(out, c_lu, c_a, c_b, c_y, c_h, stuck, link):
    """The capacity margin of ``link`` alone (``margins``)."""
    mg = margins(out, c_lu, c_a, c_b, c_y, c_h, stuck)
    return pick(link, mg[0], mg[1], mg[2], mg[3], mg[4])


@jitable
def first_breakaway(mg0, mg1):
    """The stuck link that first reaches its capacity between the margins ``mg0`` and ``mg1`` (linear).

    Returns ``(link or -1, fraction of the step)``.
    """
    best = 1.0
    link_b = -1
    for link in range(N_LINKS):
        a = max(pick(link, mg0[0], mg0[1], mg0[2], mg0[3], mg0[4]), 0.0)
        b = pick(link, mg1[0], mg1[1], mg1[2], mg1[3], mg1[4])
        if b < 0.0:
            frac = a / (a - b)
            if frac < best:
                best = frac
                link_b = link
    return link_b, best


@jitable
def locate_event(h, pred, new, out2, out1, caps0, w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_cmd, thr, sl0, g_a, g_b,
                 stuck, dirpos, a_released, c_y, c_h, j_v, f_grade, P, T):
    """The adaptive integrator's events inside an accepted step: a slip crossing or a breakaway, located.

    A slipping link whose slip passes zero against its direction may stick there; a stuck link whose
    demand passes its capacity breaks away there. The step is cut at the first of them, placed by linear
    interpolation and then moved by regula falsi until the slip (or the capacity margin) at the cut is
    within ``SLIP_REFINE`` (``MARGIN_REFINE``), at most ``REFINE_MAX`` more steps: a link sticks with the
    slip it has, and keeps it. Returns ``(hs, predicted speeds, new speeds, the corrector's solve tuple,
    link to stick or -1, link to release or -1)``.
    """
    luf1, af1, bf1 = ramp(luf, af, bf, lu_cmd, g_b, h, P)
    c_lu1, c_a1, c_b1, _, _ = capacities(luf1, af1, bf1, c_y, c_h, P)
    sl1 = slips(new[0], new[1], new[2], new[3], g_a, g_b, P)
    crossing, f_c = first_crossing(sl0, sl1, luf1, af1, g_b, stuck, dirpos, a_released)
    mg0 = margins(out1, caps0[0], caps0[1], caps0[2], c_y, c_h, stuck)
    breakaway, f_b = first_breakaway(mg0, margins(out2, c_lu1, c_a1, c_b1, c_y, c_h, stuck))
    if crossing < 0 and breakaway < 0:
        return h, pred, new, out2, -1, -1
    if breakaway >= 0 and (crossing < 0 or f_b <= f_c):
        crossing = -1
        link = breakaway
        f = max(f_b, CUT_MIN_S / h)
        lo_f, lo_v = 0.0, max(pick(link, mg0[0], mg0[1], mg0[2], mg0[3], mg0[4]), 0.0)
        hi_f, hi_v = 1.0, mg1_of(out2, c_lu1, c_a1, c_b1, c_y, c_h, stuck, link)  # < 0: past the capacity
        tol = MARGIN_REFINE
    else:
        breakaway = -1
        link = crossing
        f = f_c
        if f * h < CUT_MIN_S:
            return h, pred, new, out2, -1, -1
        d = direction(dirpos, link)
        lo_f, lo_v = 0.0, pick(link, sl0[0], sl0[1], sl0[2], sl0[3], sl0[4]) * d  # > 0: before the crossing
        hi_f, hi_v = 1.0, pick(link, sl1[0], sl1[1], sl1[2], sl1[3], sl1[4]) * d  # < 0: after it
        tol = SLIP_REFINE
    hs = h * f
    pred, new, out2 = heun(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_cmd, thr, hs, g_a, g_b, stuck, dirpos, c_y, c_h,
                           j_v, f_grade, P, T)
    for _ in range(REFINE_MAX):
        if breakaway >= 0:
            lufc, afc, bfc = ramp(luf, af, bf, lu_cmd, g_b, hs, P)
            c_luc, c_ac, c_bc, _, _ = capacities(lufc, afc, bfc, c_y, c_h, P)
            v = mg1_of(out2, c_luc, c_ac, c_bc, c_y, c_h, stuck, link)
            if -tol <= v <= 0.0:  # at or just past the capacity: released at the cut
                break
        else:
            sc = slips(new[0], new[1], new[2], new[3], g_a, g_b, P)
            v = pick(link, sc[0], sc[1], sc[2], sc[3], sc[4]) * direction(dirpos, link)
            if abs(v) <= tol:
                break
        if v > 0.0:
            lo_f, lo_v = f, v
        else:
            hi_f, hi_v = f, v
        f = lo_f + (hi_f - lo_f) * lo_v / (lo_v - hi_v)
        if f * h < CUT_MIN_S:
            f = CUT_MIN_S / h
        hs = h * f
        pred, new, out2 = heun(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_cmd, thr, hs, g_a, g_b, stuck, dirpos,
                               c_y, c_h, j_v, f_grade, P, T)
    return hs, pred, new, out2, crossing, breakaway


@jitable
def adaptive_step(w_e, w_t, w_w, w_v, a1, out1, caps0, luf, af, bf, lu_cmd, thr, h_next, left, sl0, g_a, g_b,
                  stuck, dirpos, a_released, c_y, c_h, j_v, f_grade, P, T):
    """The adaptive integrator's sub-step: Heun's step with its error held below ``P_TOL``, events located.

    The step is the proposed ``h_next`` (at most ``P_H_MAX``), shortened so that the ``left`` seconds of
    the control period divide into equal steps and so that it ends where a capacity ramp ends; a step
    whose error estimate exceeds the tolerance is rejected and taken again, shorter. Then it is cut at
    its first event (``locate_event``). Returns ``(hs, predicted speeds, new speeds, the corrector's solve
    tuple, link to stick or -1, link to release or -1, next proposal)``.
    """
    h_max = P[P_H_MAX]
    tol = P[P_TOL]
    proposal = min(h_next, h_max)
    h = left / math.ceil(left / proposal - 1e-9)
    to_ramp_end = ramp_time_left(luf, af, bf, lu_cmd, g_b, P)
    if CUT_MIN_S < to_ramp_end < h:
        h = to_ramp_end
    w = (w_e, w_t, w_w, w_v)
    first = True
    pred, new, out2 = heun(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_cmd, thr, h, g_a, g_b, stuck, dirpos, c_y, c_h,
                           j_v, f_grade, P, T)
    err = step_error(w, new, pred, tol)
    while err > 1.0 and h > H_MIN_S:
        h = max(h * max(SHRINK_MIN, SAFETY / math.sqrt(err)), H_MIN_S)
        first = False
        pred, new, out2 = heun(w_e, w_t, w_w, w_v, a1, luf, af, bf, lu_cmd, thr, h, g_a, g_b, stuck, dirpos, c_y,
                               c_h, j_v, f_grade, P, T)
        err = step_error(w, new, pred, tol)
    grow = GROW_MAX if err == 0.0 else min(GROW_MAX, max(SHRINK_MIN, SAFETY / math.sqrt(err)))
    # a step shortened by the period's or a ramp's end and accepted at once keeps the proposal
    h_next = min(h_max, max(h * grow, proposal if first else 0.0))
    hs, pred, new, out2, stick, release = locate_event(h, pred, new, out2, out1, caps0, w_e, w_t, w_w, w_v, a1, luf,
                                                       af, bf, lu_cmd, thr, sl0, g_a, g_b, stuck, dirpos, a_released,
                                                       c_y, c_h, j_v, f_grade, P, T)
    return hs, pred, new, out2, stick, release, h_next
