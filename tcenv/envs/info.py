"""The ``info`` of a step: one table of readouts in the units people read (km/h, rpm), two extractors.

``InfoReader.arrays`` gives every vehicle's values as arrays (the vector env), ``InfoReader.one`` vehicle
0's as Python scalars (the single env); both read ``INFO`` and do the same operations, so the single
env's info equals the vector env's row (tested). The SI readouts that policies use are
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


_BLOCKS = ("S", "I", "U")


class InfoReader:
    """Reads ``INFO`` for the vehicles of one simulator; the unit factors are resolved once.

    ``arrays(commands)`` gives every vehicle's values as arrays (the vector env), ``one(commands)`` vehicle
    0's as Python scalars (the single env, where a dict of floats costs less than numpy calls).
    """

    def __init__(self, sim: Simulator) -> None:
        self.sim = sim
        r = float(sim.P[L.P_R])
        self._entries = [(e.key, _BLOCKS.index(e.block), e.column, e.kind,
                          r * M_S_TO_KMH if e.factor == "speed_kmh" else float(e.factor)) for e in INFO]
        self._plain = [(k, b, c) for k, b, c, kind, f in self._entries
                       if kind == "int" or (kind == "float" and f == 1.0)]
        self._scaled = [(k, b, c, f) for k, b, c, kind, f in self._entries if kind == "float" and f != 1.0]
        self._flags = [(k, b, c) for k, b, c, kind, _ in self._entries if kind == "flag"]
        self._finite = [(k, b, c) for k, b, c, kind, _ in self._entries if kind == "finite"]

    def arrays(self, commands: np.ndarray) -> dict[str, np.ndarray]:
        """Every vehicle's ``INFO`` values (fresh arrays, in table order) and its energy residual."""
        blocks = (self.sim.S, self.sim.I, commands)
        out: dict[str, np.ndarray] = {}
        for key, b, c, kind, f in self._entries:
            col = blocks[b][:, c]
            if kind == "flag":
                out[key] = col > 0
            elif kind == "finite":
                out[key] = np.isfinite(col)
            elif kind == "int" or f == 1.0:
                out[key] = col.copy()
            else:
                out[key] = col * f
        out["energy_residual"] = self.sim.energy_residual()
        return out

    def one(self, commands: np.ndarray, row: list[float] | None = None) -> dict[str, Any]:
        """Vehicle 0's ``INFO`` values as Python scalars (``row``: ``S[0]`` as a list, if at hand)."""
        blocks = (self.sim.S[0].tolist() if row is None else row, self.sim.I[0].tolist(), commands[0].tolist())
        out: dict[str, Any] = {k: blocks[b][c] for k, b, c in self._plain}
        for k, b, c, f in self._scaled:
            out[k] = blocks[b][c] * f
        for k, b, c in self._flags:
            out[k] = blocks[b][c] > 0
        for k, b, c in self._finite:
            v = blocks[b][c]
            out[k] = v == v  # not NaN (the column is NaN or a finite time)
        if not out["is_success"]:
            out["target_time_s"] = None
        out["energy_residual"] = float(self.sim.energy_residual()[0])
        return out
