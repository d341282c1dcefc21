"""The driveline's instantaneous dynamics: node accelerations and link torques for given link states.

Four rotating nodes in a chain, E -LU- T -gear- W -TY- V -HO- ground (see ``tcenv.sim.kernel``). A
slipping link acts on its two nodes with its capacity against its slip direction; stuck links join
nodes into rigid clusters. ``solve`` gives every node's acceleration and every link's torque for the
link states of a sub-step; ``settle`` releases stuck links that cannot hold and solves again.

Link states travel as two bit masks, one bit per link (``1 << L_*``): ``stuck`` (the link is rigid)
and ``dirpos`` (a slipping link's direction is +1; clear: -1). Every value is a local scalar: the
kernel keeps a vehicle's state in registers for a whole control period, and nothing here touches
memory but the parameter and table arrays. Every formula comes from ``tcenv.physics``; the arithmetic
is 0.12.0's operation for operation (``tests/sim/test_golden.py`` checks the bits).
"""

from __future__ import annotations

import math

from tcenv.physics.converter_formulas import converter_torques
from tcenv.physics.engine import engine_torques
from tcenv.physics.gearbox import efficiency_factor
from tcenv.physics.jit import jitable, jitable_flat
from tcenv.physics.vehicle import aero_drag
from tcenv.sim.borrow import borrowed_slice
from tcenv.sim.layout import (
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
    P_E_IDLEBAND,
    P_E_KIND,
    P_E_PMAX,
    P_E_TABMODE,
    P_E_WCUT,
    P_E_WIDLE,
    P_E_WR,
    P_ETA,
    P_ETA0,
    P_I0,
    P_J_E,
    P_J_T,
    P_J_W,
    P_R,
    P_RATIO,
    P_RHO,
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
)

#: the bit of each link in the ``stuck`` and ``dirpos`` masks
B_LU, B_A, B_B, B_TY, B_HO = (1 << L_LU), (1 << L_A), (1 << L_B), (1 << L_TY), (1 << L_HO)
RELEASE_TOLERANCE = 1e-9  # a stuck link is released when its demand exceeds its capacity by more than this


@jitable
def is_set(mask, link):
    """Whether ``link``'s bit is set in ``mask``."""
    return (mask >> link) & 1 == 1


@jitable
def with_bit(mask, link, on):
    """``mask`` with ``link``'s bit set (``on``) or cleared."""
    return mask | (1 << link) if on else mask & ~(1 << link)


@jitable
def direction(dirpos, link):
    """A slipping link's direction as a float: +1.0 or -1.0."""
    return 1.0 if is_set(dirpos, link) else -1.0


@jitable
def pick(k, x0, x1, x2, x3, x4):
    """The ``k``-th of five scalars (one per link): a loop over the links unrolls to registers."""
    if k == 0:
        return x0
    if k == 1:
        return x1
    if k == 2:
        return x2
    if k == 3:
        return x3
    return x4


@jitable
def span(P, k):
    """``(start, stop)`` in ``T`` of the table whose (offset, length) pair starts at ``P[k]``."""
    off = int(P[k])
    return off, off + int(P[k + 1])


# The tables are taken out of T as borrowed views in the function that uses them: a function compiled
# without reference counting may not return a view it made.

@jitable_flat
def engine(w_e, thr, P, T):
    """``(M_net, M_fuelled)`` of the engine (``tcenv.physics.engine.engine_torques``) from the packed parameters."""
    a, b = span(P, P_T_EW)
    ew = borrowed_slice(T, a, b)
    a, b = span(P, P_T_EM)
    em = borrowed_slice(T, a, b)
    a, b = span(P, P_T_ED)
    ed = borrowed_slice(T, a, b)
    a, b = span(P, P_T_FW)
    fw = borrowed_slice(T, a, b)
    a, b = span(P, P_T_FM)
    fm = borrowed_slice(T, a, b)
    return engine_torques(
        w_e, thr, int(P[P_E_KIND]), P[P_E_PMAX], P[P_E_WR], P[P_E_A], P[P_E_B], P[P_E_C], P[P_E_WCUT],
        ew, em, ed, int(P[P_E_TABMODE]), fw, fm, P[P_E_WIDLE], P[P_E_IDLEBAND],
    )


@jitable_flat
def converter(w_e, w_t, P, T):
    """``(M_p, M_t)`` of the converter (``converter_formulas.converter_torques``) from the packed parameters."""
    a, b = span(P, P_T_CKHI)
    khi = borrowed_slice(T, a, b)
    a, b = span(P, P_T_CKH)
    kh = borrowed_slice(T, a, b)
    a, b = span(P, P_T_CKHD)
    khd = borrowed_slice(T, a, b)
    a, b = span(P, P_T_CKI)
    ki = borrowed_slice(T, a, b)
    a, b = span(P, P_T_CINV)
    inv = borrowed_slice(T, a, b)
    a, b = span(P, P_T_CINVD)
    invd = borrowed_slice(T, a, b)
    return converter_torques(
        w_e, w_t, int(P[P_C_KIND]), P[P_C_ETA1], P[P_C_I1], P[P_C_KH0], P[P_C_CCPL], int(P[P_C_ABS]), P[P_C_K0],
        khi, kh, khd, int(P[P_C_KHMODE]), ki, inv, invd, int(P[P_C_KMODE]),
    )


@jitable
def ratio(P, g):
    """Overall ratio ``ig * i0`` of gear ``g`` (1-based)."""
    return P[P_RATIO + g - 1] * P[P_I0]


@jitable
def efficiency(P, g):
    """Overall efficiency of gear ``g`` (1-based), final drive included."""
    return P[P_ETA + g - 1] * P[P_ETA0]


@jitable
def chain(J0, J1, J2, J3, t0, t1, t2, t3, s0, s1, s2, grounded, f1, k1):
    """Accelerations of the four nodes and torques of the three inner links, for rigid clusters.

    ``J*``: node inertias; ``t*``: the torques on each node that do not come from a stuck link (N*m);
    ``s0, s1, s2``: whether the links E-T, T-W (the gear) and W-V are stuck; ``grounded``: V held at
    rest. Across a stuck link the upper node turns ``rho`` times as fast as the lower one and receives
    ``rho*e`` times the link torque at the upper side: across the gear ``rho = k1`` and ``rho*e = f1``
    (ratio, and ratio times efficiency factor), across the other two links exactly 1.

    Each cluster is solved by one recursion from its first node to its last: a stuck link ``j`` carries
    ``M_j = CA_j + CB_j * A`` and the nodes move with ``acc_j = kappa_j * A``, where ``A`` is the
    acceleration of the cluster's last node and ``kappa_j`` the product of the ratios from node ``j`` to
    it. Returns ``(acc0, acc1, acc2, acc3, M_lu, M_gear, M_tyre, holder)`` in rad/s^2 and N*m (a link's
    torque at its upper node, from upper to lower; 0 for a link that is not stuck); ``holder``: what
    the holder must carry when ``grounded``, else 0.
    """
    # kinematic factors to the cluster's last node: 1 but across the gear (x * 1.0 is x, bit for bit)
    kap1 = k1 if s1 else 1.0
    kap0 = kap1 if s0 else 1.0
    # the recursion down each cluster: what a stuck link hands to the node below it
    ca0 = t0 + 0.0
    cb0 = 0.0 - J0 * kap0
    in1_a = ca0 if s0 else 0.0
    in1_b = cb0 if s0 else 0.0
    ca1 = t1 + in1_a
    cb1 = in1_b - J1 * kap1
    in2_a = f1 * ca1 if s1 else 0.0
    in2_b = f1 * cb1 if s1 else 0.0
    ca2 = t2 + in2_a
    cb2 = in2_b - J2
    in3_a = ca2 if s2 else 0.0
    in3_b = cb2 if s2 else 0.0
    # the acceleration of each node that ends a cluster (its lower link slips, or it is V)
    a0 = 0.0 if s0 else t0 / J0
    a1 = 0.0 if s1 else ((t1 + in1_a) / (J1 - in1_b) if s0 else t1 / J1)
    a2 = 0.0 if s2 else ((t2 + in2_a) / (J2 - in2_b) if s1 else t2 / J2)
    top3 = t3 + in3_a if s2 else t3
    holder = 0.0
    if grounded:
        a3 = 0.0
        holder = top3
    else:
        a3 = top3 / (J3 - in3_b if s2 else J3)
    # the last node's acceleration of the cluster that holds node 2, 1, 0
    end2 = a3 if s2 else a2
    end1 = end2 if s1 else a1
    end0 = end1 if s0 else a0
    m0 = ca0 + cb0 * end0 if s0 else 0.0
    m1 = ca1 + cb1 * end1 if s1 else 0.0
    m2 = ca2 + cb2 * a3 if s2 else 0.0
    return kap0 * end0, kap1 * end1, end2, a3, m0, m1, m2, holder


@jitable
def solve(w_e, w_t, w_w, w_v, thr, c_lu, c_a, c_b, c_y, c_h, g_a, g_b, stuck, dirpos, j_v, f_grade, P, T):
    """Node accelerations and link torques for the link states ``stuck`` / ``dirpos``.

    ``c_*``: the links' capacities (N*m); ``j_v``: the vehicle mass as an inertia at wheel speed
    (``m*r^2``); ``f_grade``: its grade force (N). Returns ``(m_eng, m_fuelled, m_p, m_t, e_a, e_b,
    acc_e, acc_t, acc_w, acc_v, m_lu, m_a, m_b, m_ty, m_ho)``: engine, fuelled, impeller and turbine
    torques, the gear efficiency factors used, accelerations (rad/s^2) and link torques (N*m, from the
    upper to the lower node, at the upper node).
    """
    r = P[P_R]
    m_eng, m_fuel = engine(w_e, thr, P, T)
    m_p, m_t = converter(w_e, w_t, P, T)
    r_a = ratio(P, g_a)
    eta_a = efficiency(P, g_a)
    r_b = ratio(P, g_b) if g_b > 0 else 0.0
    eta_b = efficiency(P, g_b) if g_b > 0 else 1.0

    tau_e = m_eng - m_p
    tau_t = m_t
    tau_w = 0.0
    v = w_v * r
    tau_v = -(f_grade + aero_drag(P[P_RHO], P[P_CDA], v)) * r

    st_lu = is_set(stuck, L_LU)
    st_a = is_set(stuck, L_A)
    st_b = is_set(stuck, L_B)
    st_y = is_set(stuck, L_TY)
    st_h = is_set(stuck, L_HO)
    m_lu = 0.0
    m_a = 0.0
    m_b = 0.0
    m_y = 0.0
    m_h = 0.0
    e_a = eta_a
    e_b = eta_b
    # slipping links act as known torques on their two nodes, in the direction their slip had at
    # the start of the sub-step (the predictor of Heun's method must not flip it)
    if not st_lu:
        m_lu = c_lu * direction(dirpos, L_LU)
        tau_e -= m_lu
        tau_t += m_lu
    if not st_a:
        m_a = c_a * direction(dirpos, L_A)
        e_a = efficiency_factor(m_a, w_t, eta_a)
        tau_t -= m_a
        tau_w += r_a * e_a * m_a
    if g_b > 0 and not st_b:
        m_b = c_b * direction(dirpos, L_B)
        e_b = efficiency_factor(m_b, w_t, eta_b)
        tau_t -= m_b
        tau_w += r_b * e_b * m_b
    if not st_y:
        m_y = c_y * direction(dirpos, L_TY)
        tau_w -= m_y
        tau_v += m_y
    if not st_h:
        m_h = c_h * direction(dirpos, L_HO)
        tau_v -= m_h

    # the chain E -0- T -1- W -2- V -ground: link 1 is whichever gear clutch is stuck
    s1 = st_a or (g_b > 0 and st_b)
    r_g = r_a if st_a else r_b
    eta_g = eta_a if st_a else eta_b
    J0, J1, J2 = P[P_J_E], P[P_J_T], P[P_J_W]
    acc = chain(J0, J1, J2, j_v, tau_e, tau_t, tau_w, tau_v, st_lu, s1, st_y, st_h, r_g * eta_g, r_g)
    # the gear efficiency applies by the direction of power flow through the stuck gear: power flowing
    # back (engine braking) divides by it instead
    if s1 and not acc[5] * w_t >= 0.0:
        acc = chain(J0, J1, J2, j_v, tau_e, tau_t, tau_w, tau_v, st_lu, s1, st_y, st_h, r_g * (1.0 / eta_g), r_g)
    acc_e, acc_t, acc_w, acc_v, m0, m_g, m2, holder = acc
    if st_lu:
        m_lu = m0
    if st_y:
        m_y = m2
    if st_h:
        m_h = holder
    if s1:
        if st_a:
            m_a = m_g
            e_a = efficiency_factor(m_g, w_t, eta_a)
        else:
            m_b = m_g
            e_b = efficiency_factor(m_g, w_t, eta_b)
    return (m_eng, m_fuel, m_p, m_t, e_a, e_b, acc_e, acc_t, acc_w, acc_v, m_lu, m_a, m_b, m_y, m_h)


@jitable
def settle(w_e, w_t, w_w, w_v, thr, caps, g_a, g_b, stuck, dirpos, a_released, j_v, f_grade, P, T):
    """Solve; release the most overloaded stuck link and solve again until every stuck link holds.

    ``caps``: the five links' capacities (N*m). Returns ``(solve's tuple, stuck, dirpos, a_released)``.
    """
    c_lu, c_a, c_b, c_y, c_h = caps
    out = solve(w_e, w_t, w_w, w_v, thr, c_lu, c_a, c_b, c_y, c_h, g_a, g_b, stuck, dirpos, j_v, f_grade, P, T)
    for _ in range(N_LINKS + 1):  # each pass releases one link; one more finds them all holding
        worst = -1
        worst_ratio = 1.0 + RELEASE_TOLERANCE
        worst_m = 0.0
        for link in range(N_LINKS):
            if not is_set(stuck, link):
                continue
            m = pick(link, out[10], out[11], out[12], out[13], out[14])
            if link == L_HO:
                demand = m if m > 0.0 else 0.0  # the holder never lets the vehicle roll back
            else:
                demand = abs(m)
            cap = pick(link, c_lu, c_a, c_b, c_y, c_h)
            r = demand / cap if cap > 0.0 else (math.inf if demand > 1e-9 else 0.0)
            if r > worst_ratio:
                worst_ratio = r
                worst = link
                worst_m = m
        if worst < 0:
            break
        stuck = with_bit(stuck, worst, False)
        dirpos = with_bit(dirpos, worst, worst_m >= 0.0)
        if worst == L_A and g_b > 0:
            a_released = 1
        out = solve(w_e, w_t, w_w, w_v, thr, c_lu, c_a, c_b, c_y, c_h, g_a, g_b, stuck, dirpos, j_v, f_grade, P, T)
    return out, stuck, dirpos, a_released
