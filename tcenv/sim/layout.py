"""Column layout of the simulator's flat arrays (shared by the kernel and its Python face).

The kernel takes a few flat arrays instead of many arguments so that a call costs about a
microsecond: ``P`` (float parameters), ``T`` (all tables, concatenated), ``X`` (per-vehicle
scenario, N x NX), ``S`` (float state, N x NS), ``I`` (integer state, N x NI), ``U`` (commands).

Every block is generated from its tuple of ``(name, width)`` fields by ``columns``: an index is the
sum of the widths before it, never a number written by hand. The names are then bound as module
constants (numba compiles module-level ints as constants, so the kernel indexes as fast as with
literals); ``tests/sim/test_layout.py`` checks each constant against its generated index. Code
outside ``tcenv/sim`` reads named readouts (``Simulator.readout``, ``Simulator.conditions``); the
environment's hot path indexes with these names.
"""

from __future__ import annotations

from collections.abc import Sequence

from tcenv.physics.gearbox import N_GEARS

#: links of the friction-coupling mechanism: lock-up, gear clutch A, gear clutch B, tyre, holder
LINKS = ("L_LU", "L_A", "L_B", "L_TY", "L_HO")
N_LINKS = len(LINKS)
TABLE_SLOT = 2  # a table's (offset, length) pair in P


def columns(fields: Sequence[tuple[str, int]]) -> tuple[dict[str, int], int]:
    """``{name: first column}`` of consecutive fields of the given widths, and the total width."""
    index: dict[str, int] = {}
    at = 0
    for name, width in fields:
        if name in index or width < 1:
            raise ValueError(f"layout field {name!r}: names are unique and widths >= 1")
        index[name] = at
        at += width
    return index, at


def _one(*names: str) -> list[tuple[str, int]]:
    return [(n, 1) for n in names]


# --- P: parameters -------------------------------------------------------------------------
P_FIELDS: tuple[tuple[str, int], ...] = (
    # engine: model kind, Leiderman coefficients, table mode, idle governor, stall, fuel
    *_one("P_E_KIND", "P_E_PMAX", "P_E_WR", "P_E_A", "P_E_B", "P_E_C", "P_E_WCUT", "P_E_TABMODE",
          "P_E_WIDLE", "P_E_IDLEBAND", "P_E_WSTALL", "P_E_ETAIND", "P_E_LHV"),
    # converter: model kind, minimal data, absorption form, table modes
    *_one("P_C_KIND", "P_C_ETA1", "P_C_I1", "P_C_KH0", "P_C_CCPL", "P_C_ABS", "P_C_K0", "P_C_KHMODE", "P_C_KMODE"),
    *_one("P_J_E", "P_J_T", "P_J_W"),  # engine + impeller, turbine + gearbox input, wheels (kg*m^2)
    *_one("P_R", "P_CDA", "P_RHO", "P_G"),  # wheel radius (m), Cd*A (m^2), air density (kg/m^3), gravity (m/s^2)
    *_one("P_I0", "P_ETA0"),  # final drive ratio and efficiency
    ("P_RATIO", N_GEARS), ("P_ETA", N_GEARS),  # gear ratios and efficiencies, 1st gear first
    *_one("P_LU_CAP", "P_LU_TON", "P_LU_TOFF"),  # lock-up capacity (N*m), engage / release ramp (s)
    *_one("P_SH_CAP", "P_SH_T", "P_W_MAX"),  # shift clutch capacity (N*m, input side), ramp (s), over-speed (rad/s)
    # TCU protections off (0), on (1) or on with the governor's upshift (2, ``PROTECT_*``); their minimum
    # engine speed (rad/s): no lock-up, no upshift below it
    *_one("P_PROTECT", "P_W_MIN"),
    *_one("P_H", "P_N_GEARS"),  # sub-step (s; the adaptive integrator's first), gear count
    # integrator: FIXED (0) or ADAPTIVE (1); the adaptive one's largest sub-step (s) and error tolerance
    *_one("P_INTEGRATOR", "P_H_MAX", "P_TOL"),
    # tables: (offset, length) pairs into T
    *((name, TABLE_SLOT) for name in ("P_T_EW", "P_T_EM", "P_T_ED", "P_T_FW", "P_T_FM", "P_T_CKHI", "P_T_CKH",
                                      "P_T_CKHD", "P_T_CKI", "P_T_CINV", "P_T_CINVD")),
)
P_INDEX, NP = columns(P_FIELDS)
#: ``P_PROTECT``'s values (``tcenv.sim.params.PROTECTION_LEVELS`` names them)
PROTECT_OFF, PROTECT_ON, PROTECT_GOVERNOR = 0.0, 1.0, 2.0
(P_E_KIND, P_E_PMAX, P_E_WR, P_E_A, P_E_B, P_E_C, P_E_WCUT, P_E_TABMODE, P_E_WIDLE, P_E_IDLEBAND, P_E_WSTALL,
 P_E_ETAIND, P_E_LHV, P_C_KIND, P_C_ETA1, P_C_I1, P_C_KH0, P_C_CCPL, P_C_ABS, P_C_K0, P_C_KHMODE, P_C_KMODE,
 P_J_E, P_J_T, P_J_W, P_R, P_CDA, P_RHO, P_G, P_I0, P_ETA0, P_RATIO, P_ETA, P_LU_CAP, P_LU_TON, P_LU_TOFF,
 P_SH_CAP, P_SH_T, P_W_MAX, P_PROTECT, P_W_MIN, P_H, P_N_GEARS, P_INTEGRATOR, P_H_MAX, P_TOL, P_T_EW, P_T_EM,
 P_T_ED, P_T_FW, P_T_FM, P_T_CKHI, P_T_CKH, P_T_CKHD, P_T_CKI, P_T_CINV, P_T_CINVD) = P_INDEX.values()

# --- X: per-vehicle scenario ---------------------------------------------------------------
# mass (kg), slope angle (rad), rolling-resistance coefficient, adhesion coefficient, target speed (m/s)
X_FIELDS = tuple(_one("X_MASS", "X_ALPHA", "X_FROLL", "X_PHI", "X_VTARGET"))
X_INDEX, NX = columns(X_FIELDS)
X_MASS, X_ALPHA, X_FROLL, X_PHI, X_VTARGET = X_INDEX.values()

# --- S: float state ------------------------------------------------------------------------
S_FIELDS = tuple(_one(
    "S_T", "S_WE", "S_WT", "S_WW", "S_WV",  # time (s), node speeds (rad/s); v = S_WV * r
    "S_LUF", "S_AF", "S_BF",  # capacity fractions: lock-up, engaged / offgoing gear clutch, oncoming
    "S_DIST", "S_FUEL",  # distance (m), fuel (kg)
    # energy accumulators (J)
    "S_W_ENG", "S_L_CONV", "S_L_LU", "S_L_CLUTCH", "S_L_MESH", "S_L_TYRE", "S_L_ROLL", "S_L_AERO",
    "S_T_TARGET",  # time the target speed was reached (NaN before)
    "S_E0",  # kinetic energy at reset (J)
    # readouts of the last sub-step
    "S_M_ENG", "S_M_P", "S_M_T", "S_F_TRACT", "S_THROTTLE", "S_FUEL_RATE", "S_ACC", "S_M_LU",
    "S_H",  # the adaptive integrator's next sub-step (s)
))
S_INDEX, NS = columns(S_FIELDS)
(S_T, S_WE, S_WT, S_WW, S_WV, S_LUF, S_AF, S_BF, S_DIST, S_FUEL, S_W_ENG, S_L_CONV, S_L_LU, S_L_CLUTCH, S_L_MESH,
 S_L_TYRE, S_L_ROLL, S_L_AERO, S_T_TARGET, S_E0, S_M_ENG, S_M_P, S_M_T, S_F_TRACT, S_THROTTLE, S_FUEL_RATE, S_ACC,
 S_M_LU, S_H) = S_INDEX.values()

# --- I: integer state ----------------------------------------------------------------------
L_LU, L_A, L_B, L_TY, L_HO = range(N_LINKS)
I_FIELDS: tuple[tuple[str, int], ...] = (
    ("I_GA", 1), ("I_GB", 1),  # engaged (or offgoing) gear 1..N_GEARS; oncoming gear during a shift, else 0
    ("I_STUCK", N_LINKS),  # per link: 1 if the link is stuck
    ("I_DIR", N_LINKS),  # per link: slip direction of a slipping link (+1 / -1) used while its slip is zero
    ("I_A_RELEASED", 1),  # offgoing clutch has slipped during this shift (it does not stick again)
    ("I_PENDING", 1),  # target gear waiting for the current shift to end
    ("I_LU_CMD", 1), ("I_STALLED", 1), ("I_SHIFTS", 1),
    ("I_REJECTED", 1),  # gear commands rejected (a downshift's over-speed; with protections an upshift's under-speed)
    ("I_QUEUED", 1),  # gear commands that arrived during a shift and were held
    ("I_OVERRIDDEN", 1),  # control periods in which the TCU protections released or withheld the lock-up
    ("I_FROZEN", 1),  # 1: not advanced any more (its run has ended; set by tcenv.sim.run.accelerate)
    ("I_SUBSTEPS", 1),  # sub-steps taken since reset (the integrator's work; rejected adaptive steps not counted)
)
I_INDEX, NI = columns(I_FIELDS)
(I_GA, I_GB, I_STUCK, I_DIR, I_A_RELEASED, I_PENDING, I_LU_CMD, I_STALLED, I_SHIFTS, I_REJECTED,
 I_QUEUED, I_OVERRIDDEN, I_FROZEN, I_SUBSTEPS) = I_INDEX.values()

# --- U: commands -----------------------------------------------------------------------------
U_FIELDS = tuple(_one("U_GEAR", "U_LOCKUP", "U_THROTTLE"))  # gear 1..N_GEARS, lock-up 0/1, throttle 0..1
U_INDEX, NU = columns(U_FIELDS)
U_GEAR, U_LOCKUP, U_THROTTLE = U_INDEX.values()
