"""Column layout of the simulator's flat arrays (shared by the kernel and its Python face).

The kernel takes a few flat arrays instead of many arguments so that a call costs about a
microsecond: ``P`` (float parameters), ``T`` (all tables, concatenated), ``X`` (per-vehicle
scenario, N x NX), ``S`` (float state, N x NS), ``I`` (integer state, N x NI), ``U`` (commands).
"""

from __future__ import annotations

# --- P: parameters -------------------------------------------------------------------------
P_E_KIND, P_E_PMAX, P_E_WR, P_E_A, P_E_B, P_E_C, P_E_WCUT, P_E_TABMODE = 0, 1, 2, 3, 4, 5, 6, 7
P_E_WIDLE, P_E_IDLEBAND, P_E_WSTALL, P_E_ETAIND, P_E_LHV = 8, 9, 10, 11, 12
P_C_KIND, P_C_ETA1, P_C_I1, P_C_KH0, P_C_CCPL = 13, 14, 15, 16, 17
P_C_ABS, P_C_K0, P_C_KHMODE, P_C_KMODE = 18, 19, 20, 21
P_J_E, P_J_T, P_J_W = 22, 23, 24  # engine + impeller, turbine + gearbox input, wheels (kg*m^2)
P_R, P_CDA, P_RHO, P_G = 25, 26, 27, 28  # wheel radius, Cd*A, air density, gravity
P_I0, P_ETA0 = 29, 30  # final drive ratio and efficiency
P_RATIO = 31  # 6 gear ratios: 31..36
P_ETA = 37  # 6 gear efficiencies: 37..42
P_LU_CAP, P_LU_TON, P_LU_TOFF = 43, 44, 45  # lock-up capacity (N*m), engage / release ramp (s)
P_SH_CAP, P_SH_T, P_W_MAX = 46, 47, 48  # shift clutch capacity (N*m, input side), ramp (s), over-speed (rad/s)
P_H = 49  # sub-step (s)
P_N_GEARS = 50
# table (offset, length) pairs into T
P_T_EW, P_T_EM, P_T_ED, P_T_FW, P_T_FM = 52, 54, 56, 58, 60
P_T_CKHI, P_T_CKH, P_T_CKHD, P_T_CKI, P_T_CINV, P_T_CINVD = 62, 64, 66, 68, 70, 72
NP = 74

# --- X: per-vehicle scenario ---------------------------------------------------------------
X_MASS, X_ALPHA, X_FROLL, X_PHI, X_VTARGET = 0, 1, 2, 3, 4
NX = 5

# --- S: float state ------------------------------------------------------------------------
S_T, S_WE, S_WT, S_WW, S_WV = 0, 1, 2, 3, 4  # time (s), node speeds (rad/s); v = S_WV * r
S_LUF, S_AF, S_BF = 5, 6, 7  # capacity fractions: lock-up, engaged / offgoing gear clutch, oncoming
S_DIST, S_FUEL = 8, 9  # distance (m), fuel (kg)
# energy accumulators (J)
S_W_ENG, S_L_CONV, S_L_LU, S_L_CLUTCH, S_L_MESH, S_L_TYRE, S_L_ROLL, S_L_AERO = 10, 11, 12, 13, 14, 15, 16, 17
S_T_TARGET = 18  # time the target speed was reached (NaN before)
S_E0 = 19  # kinetic energy at reset (J)
# readouts of the last sub-step
S_M_ENG, S_M_P, S_M_T, S_F_TRACT, S_THROTTLE, S_FUEL_RATE, S_ACC, S_M_LU = 20, 21, 22, 23, 24, 25, 26, 27
NS = 28

# --- I: integer state ----------------------------------------------------------------------
I_GA, I_GB = 0, 1  # engaged (or offgoing) gear 1..6; oncoming gear during a shift, else 0
# links: lock-up, gear clutch A, gear clutch B, tyre, holder (rolling resistance / hill holder)
L_LU, L_A, L_B, L_TY, L_HO = 0, 1, 2, 3, 4
N_LINKS = 5
I_STUCK = 2  # 2..6: 1 if the link is stuck
I_DIR = 7  # 7..11: slip direction of a slipping link (+1 / -1) used while its slip is zero
I_A_RELEASED = 12  # offgoing clutch has slipped during this shift (it does not stick again)
I_PENDING = 13  # target gear waiting for the current shift to end
I_LU_CMD = 14
I_STALLED = 15
I_SHIFTS = 16
I_REJECTED = 17  # gear commands rejected (over-speed)
I_QUEUED = 18  # gear commands that arrived during a shift and were held
NI = 19

# --- U: commands -----------------------------------------------------------------------------
U_GEAR, U_LOCKUP, U_THROTTLE = 0, 1, 2
NU = 3
