"""The ``info`` of a step: one table of readouts in the units people read (km/h, rpm), two extractors.

``info_arrays`` gives every vehicle's values as arrays (the vector env), ``info_one`` vehicle 0's as
Python scalars (the single env); both read ``INFO`` and do the same operations, so the single env's
info equals the vector env's row (tested). The SI readouts that policies use are
``tcenv.sim.simulator.Readout``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from tcenv.sim import layout as L
from tcenv.sim.simulator import Simulator
from tcenv.units import M_S_TO_KMH, RPM_TO_RAD_S


class InfoEntry(NamedTuple):
    """``info[key]``: column ``column`` of the state block ``block`` times ``factor``, as ``kind``."""

    key: str
    block: str  # "S" float state, "I" integer state, "U" the commands applied
    column: int
    kind: str = "float"  # "float", "int", "flag" (column > 0) or "finite" (column is not NaN)
    factor: str | float = 1.0  # a number, or "speed_kmh" (wheel-speed column to km/h)


INFO: tuple[InfoEntry, ...] = (
    InfoEntry("time_s", "S", L.S_T),
    InfoEntry("speed_kmh", "S", L.S_WV, factor="speed_kmh"),
    InfoEntry("engine_rpm", "S", L.S_WE, factor=1.0 / RPM_TO_RAD_S),
    InfoEntry("turbine_rpm", "S", L.S_WT, factor=1.0 / RPM_TO_RAD_S),
    InfoEntry("gear", "I", L.I_GA, "int"),
    InfoEntry("shifting", "I", L.I_GB, "flag"),
    InfoEntry("lockup_fraction", "S", L.S_LUF),
    InfoEntry("throttle", "U", L.U_THROTTLE),
    InfoEntry("engine_torque_nm", "S", L.S_M_ENG),
    InfoEntry("turbine_torque_nm", "S", L.S_M_T),
    InfoEntry("tractive_force_n", "S", L.S_F_TRACT),
    InfoEntry("fuel_kg", "S", L.S_FUEL),
    InfoEntry("shifts", "I", L.I_SHIFTS, "int"),
    InfoEntry("rejected_shifts", "I", L.I_REJECTED, "int"),
    InfoEntry("queued_shifts", "I", L.I_QUEUED, "int"),
    InfoEntry("stalled", "I", L.I_STALLED, "flag"),
    InfoEntry("is_success", "S", L.S_T_TARGET, "finite"),
    # None, not NaN, before the target in the single env (v0): NaN != NaN would make equal steps look different
    InfoEntry("target_time_s", "S", L.S_T_TARGET),
)


def _factors(sim: Simulator) -> list[float]:
    r = float(sim.P[L.P_R])
    return [r * M_S_TO_KMH if e.factor == "speed_kmh" else float(e.factor) for e in INFO]


def info_arrays(sim: Simulator, commands: np.ndarray) -> dict[str, np.ndarray]:
    """Every vehicle's ``INFO`` values (fresh arrays) and its energy residual."""
    blocks = {"S": sim.S, "I": sim.I, "U": commands}
    out: dict[str, np.ndarray] = {}
    for e, f in zip(INFO, _factors(sim), strict=True):
        col = blocks[e.block][:, e.column]
        if e.kind == "flag":
            out[e.key] = col > 0
        elif e.kind == "finite":
            out[e.key] = np.isfinite(col)
        elif e.kind == "int" or f == 1.0:
            out[e.key] = col.copy()
        else:
            out[e.key] = col * f
    out["energy_residual"] = sim.energy_residual()
    return out


def info_one(sim: Simulator, commands: np.ndarray, row: list[float] | None = None) -> dict[str, Any]:
    """Vehicle 0's ``INFO`` values as Python scalars (``row``: ``S[0]`` as a list, if at hand)."""
    blocks = {"S": sim.S[0].tolist() if row is None else row, "I": sim.I[0].tolist(), "U": commands[0].tolist()}
    out: dict[str, Any] = {}
    for e, f in zip(INFO, _factors(sim), strict=True):
        v = blocks[e.block][e.column]
        if e.kind == "flag":
            out[e.key] = v > 0
        elif e.kind == "finite":
            out[e.key] = v == v  # not NaN (the column is NaN or a finite time)
        elif e.kind == "int" or f == 1.0:
            out[e.key] = v
        else:
            out[e.key] = v * f
    if not out["is_success"]:
        out["target_time_s"] = None
    out["energy_residual"] = float(sim.energy_residual()[0])
    return out
