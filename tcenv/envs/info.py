"""The ``info`` of a step: one table of readouts in the units people read (km/h, rpm), two extractors.

``InfoReader.arrays`` gives every vehicle's values as arrays (the vector env), ``InfoReader.one`` vehicle
0's as Python scalars (the single env); both read ``INFO`` and do the same operations, so the single
env's info equals the vector env's row (tested). The SI readouts that policies use are
``tcenv.sim.simulator.Readout``.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from tcenv.sim import layout as L
from tcenv.sim.simulator import Simulator
from tcenv.units import M_S_TO_KMH, RPM_TO_RAD_S


class InfoEntry(NamedTuple):
    """``info[key]``: column ``column`` of the state block ``block`` times ``factor``, as ``kind``.

    ``thin``: the entry is also in the thin info (``EnvConfig.info = "thin"``, v1's default).
    """

    key: str
    block: str  # "S" float state, "I" integer state, "U" the commands applied
    column: int
    kind: str = "float"  # "float", "int", "flag" (column > 0), "finite" (column is not NaN), "time" (NaN: not yet)
    factor: str | float = 1.0  # a number, or "speed_kmh" (wheel-speed column to km/h)
    thin: bool = False


INFO: tuple[InfoEntry, ...] = (
    InfoEntry("time_s", "S", L.S_T, thin=True),
    InfoEntry("speed_kmh", "S", L.S_WV, factor="speed_kmh", thin=True),
    InfoEntry("engine_rpm", "S", L.S_WE, factor=1.0 / RPM_TO_RAD_S),
    InfoEntry("turbine_rpm", "S", L.S_WT, factor=1.0 / RPM_TO_RAD_S),
    InfoEntry("gear", "I", L.I_GA, "int", thin=True),
    InfoEntry("shifting", "I", L.I_GB, "flag"),
    InfoEntry("lockup_fraction", "S", L.S_LUF),
    InfoEntry("throttle", "U", L.U_THROTTLE),
    InfoEntry("engine_torque_nm", "S", L.S_M_ENG),
    InfoEntry("turbine_torque_nm", "S", L.S_M_T),
    InfoEntry("tractive_force_n", "S", L.S_F_TRACT),
    InfoEntry("fuel_kg", "S", L.S_FUEL),
    InfoEntry("shifts", "I", L.I_SHIFTS, "int", thin=True),
    InfoEntry("rejected_shifts", "I", L.I_REJECTED, "int", thin=True),  # refused gear commands
    InfoEntry("queued_shifts", "I", L.I_QUEUED, "int", thin=True),
    InfoEntry("overridden_lockup", "I", L.I_OVERRIDDEN, "int", thin=True),  # periods the protections overrode
    InfoEntry("stalled", "I", L.I_STALLED, "flag", thin=True),
    InfoEntry("is_success", "S", L.S_T_TARGET, "finite", thin=True),
    # v1: +inf before the target (not reached yet), a float throughout. v0 gives None there in the single env
    # and NaN in the vector env (``legacy_none``): None changes the type within the episode, which batched
    # readers such as TorchRL's cannot stack, and NaN != NaN makes equal steps look different to Gymnasium's
    # determinism check
    InfoEntry("target_time_s", "S", L.S_T_TARGET, "time", thin=True),
)
#: ``"none"``: an empty info, for batched readers that turn every key into a tensor each step (TorchRL's
#: ``GymWrapper`` spends more there than the simulator; docs/results.md 0.19.0)
INFO_LEVELS = ("full", "thin", "none")


_BLOCKS = ("S", "I", "U")


class InfoReader:
    """Reads ``INFO`` for the vehicles of one simulator; the unit factors are resolved once.

    ``arrays(commands)`` gives every vehicle's values as arrays (the vector env), ``one(commands)`` vehicle
    0's as Python scalars (the single env, where a dict of floats costs less than numpy calls).
    """

    def __init__(self, sim: Simulator, level: str = "full", legacy_none: bool = False) -> None:
        if level not in INFO_LEVELS:
            raise ValueError(f"info level {level!r}: allowed one of {INFO_LEVELS}")
        self.sim = sim
        self.full = level == "full"
        self.empty = level == "none"
        self.legacy_none = legacy_none
        r = float(sim.P[L.P_R])
        self._entries = [(e.key, _BLOCKS.index(e.block), e.column, e.kind,
                          r * M_S_TO_KMH if e.factor == "speed_kmh" else float(e.factor))
                         for e in INFO if self.full or (e.thin and not self.empty)]
        self._plain = [(k, b, c) for k, b, c, kind, f in self._entries
                       if kind == "int" or (kind == "float" and f == 1.0)]
        self._scaled = [(k, b, c, f) for k, b, c, kind, f in self._entries if kind == "float" and f != 1.0]
        self._flags = [(k, b, c) for k, b, c, kind, _ in self._entries if kind == "flag"]
        self._finite = [(k, b, c) for k, b, c, kind, _ in self._entries if kind == "finite"]
        self._times = [(k, b, c) for k, b, c, kind, _ in self._entries if kind == "time"]
        self._not_yet = None if legacy_none else math.inf  # a "time" column's value while it is NaN

    def arrays(self, commands: np.ndarray) -> dict[str, np.ndarray]:
        """Every vehicle's ``INFO`` values (fresh arrays, in table order); the energy residual when full."""
        blocks = (self.sim.S, self.sim.I, commands)
        out: dict[str, np.ndarray] = {}
        for key, b, c, kind, f in self._entries:
            col = blocks[b][:, c]
            if kind == "flag":
                out[key] = col > 0
            elif kind == "finite":
                out[key] = np.isfinite(col)
            elif kind == "time":
                out[key] = col.copy() if self.legacy_none else np.where(np.isnan(col), math.inf, col)
            elif kind == "int" or f == 1.0:
                out[key] = col.copy()
            else:
                out[key] = col * f
        if self.full:
            out["energy_residual"] = self.sim.energy_residual()
        return out

    def one(self, commands: np.ndarray, row: list[float] | None = None, irow: list[int] | None = None
            ) -> dict[str, Any]:
        """Vehicle 0's ``INFO`` values as Python scalars.

        ``row``, ``irow``: ``S[0]`` and ``I[0]`` as lists, where the caller has them.
        """
        blocks = (self.sim.S[0].tolist() if row is None else row, self.sim.I[0].tolist() if irow is None else irow,
                  commands[0].tolist())
        out: dict[str, Any] = {k: blocks[b][c] for k, b, c in self._plain}
        for k, b, c, f in self._scaled:
            out[k] = blocks[b][c] * f
        for k, b, c in self._flags:
            out[k] = blocks[b][c] > 0
        for k, b, c in self._finite:
            v = blocks[b][c]
            out[k] = v == v  # not NaN (the column is NaN or a finite time)
        for k, b, c in self._times:
            v = blocks[b][c]
            out[k] = v if v == v else self._not_yet
        if self.full:
            out["energy_residual"] = float(self.sim.energy_residual()[0])
        return out
